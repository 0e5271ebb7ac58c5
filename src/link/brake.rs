//! A hold's braking: a straight, constant-deceleration trajectory from the state where the
//! hold began to its stopping point, streamed with the deceleration as acceleration
//! feed-forward, then the stopping point at rest.
//!
//! A hold that only sends its stopping point leaves the braking to the autopilot's position
//! and velocity feedback, which decelerates at about its velocity gain × speed (≈ 2 m/s² at
//! 0.9 m/s for PX4's and the simulator's follower's gains) whatever the distance left: a
//! vehicle that must stop within 0.1 m runs 0.3 m. The trajectory is anchored once, where the
//! hold began, and never re-anchored at the moving vehicle (a braking plan renewed every cycle
//! starts braking afresh each time and never stops).
//!
//! The deceleration is `safety.brake_decel_mps2`, raised ×1.5 a step up to
//! `safety.brake_decel_max_mps2` while the way to the stopping point would take the footprint
//! deeper into the clearance margin of the seen segments than it is (the guard's
//! [`SetpointGuard::clear_fraction`]). A stopping point still inside the margin is held moved
//! out of it, the shortest way.

use super::{Setpoint, SetpointGuard};
use crate::model::{ix, State};

/// How far a resting point is moved out of the clearance margin at most, m (the planner's
/// braking plan moves its nodes as far).
const PUSH_OUT_MAX_M: f64 = 0.3;

/// A braking trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brake {
    t0_s: f64,
    p0: [f64; 3],
    /// Unit direction of the initial velocity (zero at rest).
    dir: [f64; 3],
    speed_mps: f64,
    decel_mps2: f64,
    /// Braking time, s: speed / deceleration (0 at rest).
    stop_s: f64,
    /// Where it rests after braking: the stopping point, moved out of the margin.
    rest_ned_m: [f64; 3],
    yaw_rad: f64,
    joint_rad: f64,
}

impl Brake {
    /// Braking from the measured state `x` at `t_s`, the joint held at `joint_rad`.
    /// `decel_mps2` ≤ `decel_max_mps2` (both > 0); `guard`: the seen segments, if any.
    pub fn new(
        x: &State,
        t_s: f64,
        joint_rad: f64,
        decel_mps2: f64,
        decel_max_mps2: f64,
        guard: Option<&SetpointGuard>,
    ) -> Self {
        let v = [x[ix::VN], x[ix::VE], x[ix::VD]];
        let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        let speed = if speed.is_finite() { speed } else { 0.0 };
        let dir = if speed > 1e-9 {
            v.map(|c| c / speed)
        } else {
            [0.0; 3]
        };
        let max = decel_max_mps2.max(decel_mps2);
        let mut decel = decel_mps2;
        if let Some(g) = guard {
            // ×1.5 from any positive start reaches any maximum within the step cap; the cap
            // only bounds the loop.
            for _ in 0..32 {
                let stop_m = speed * speed / (2.0 * decel);
                // Clear, or the hardest braking allowed still runs deeper: it is the best there
                // is (a shorter stop would ask for more than the autopilot is allowed).
                if decel >= max || g.clear_fraction(x, [dir[0] * stop_m, dir[1] * stop_m]) >= 1.0 {
                    break;
                }
                decel = (decel * 1.5).min(max);
            }
        }
        let stop_s = if speed > 1e-9 { speed / decel } else { 0.0 };
        let stop_m = speed * stop_s - 0.5 * decel * stop_s * stop_s;
        let p0 = [x[ix::PN], x[ix::PE], x[ix::PD]];
        let mut rest = *x;
        for i in 0..3 {
            rest[ix::PN + i] = p0[i] + dir[i] * stop_m;
        }
        // A stopping point inside the margin (a slot, a face met at speed) is held where the
        // margin is kept instead, as the planner's braking plan does: between two faces, the
        // middle.
        if let Some(g) = guard {
            g.push_out(&mut rest, PUSH_OUT_MAX_M);
        }
        Self {
            t0_s: t_s,
            p0,
            rest_ned_m: [rest[ix::PN], rest[ix::PE], rest[ix::PD]],
            dir,
            speed_mps: speed,
            decel_mps2: decel,
            stop_s,
            yaw_rad: x[ix::YAW],
            joint_rad,
        }
    }

    /// The deceleration chosen, m/s².
    pub fn decel_mps2(&self) -> f64 {
        self.decel_mps2
    }

    /// Where the vehicle rests after braking (north, east, down), m.
    pub fn stop_ned_m(&self) -> [f64; 3] {
        self.rest_ned_m
    }

    /// The setpoint at `t_s`: on the trajectory while braking, the resting point after (and
    /// before the start, the start).
    pub fn setpoint(&self, t_s: f64) -> Setpoint {
        let tau = (t_s - self.t0_s).clamp(0.0, self.stop_s);
        let s = self.speed_mps * tau - 0.5 * self.decel_mps2 * tau * tau;
        let braking = tau < self.stop_s;
        let v = self.speed_mps - self.decel_mps2 * tau;
        Setpoint {
            p_ned_m: if braking {
                std::array::from_fn(|i| self.p0[i] + self.dir[i] * s)
            } else {
                self.rest_ned_m
            },
            v_ned_mps: if braking {
                self.dir.map(|d| d * v)
            } else {
                [0.0; 3]
            },
            a_ned_mps2: if braking {
                self.dir.map(|d| -d * self.decel_mps2)
            } else {
                [0.0; 3]
            },
            yaw_rad: self.yaw_rad,
            joint_rad: self.joint_rad,
            yaw_rate_radps: 0.0,
            joint_rate_radps: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::footprint::Footprint;
    use crate::model::{hover_state, VehicleParams};
    use crate::mpc::clearance::ClearanceParams;
    use crate::perception::Segment;

    fn moving(v: [f64; 3]) -> State {
        let mut x = hover_state([1.0, 2.0, -1.5], 0.3);
        x[ix::VN..=ix::VD].copy_from_slice(&v);
        x
    }

    #[test]
    fn brakes_at_the_set_deceleration_along_the_velocity_then_rests_at_the_stop() {
        let x = moving([0.6, 0.8, 0.0]); // 1 m/s
        let b = Brake::new(&x, 10.0, 0.7, 1.0, 4.0, None);
        assert_eq!(b.decel_mps2(), 1.0);
        // Half-way in time: 0.5 m/s, 0.375 m along (1·0.5 − ½·1·0.25).
        let s = b.setpoint(10.5);
        assert!((s.p_ned_m[0] - (1.0 + 0.6 * 0.375)).abs() < 1e-12, "{s:?}");
        assert!((s.p_ned_m[1] - (2.0 + 0.8 * 0.375)).abs() < 1e-12, "{s:?}");
        assert!((s.v_ned_mps[0] - 0.3).abs() < 1e-12 && (s.v_ned_mps[1] - 0.4).abs() < 1e-12);
        assert!((s.a_ned_mps2[0] + 0.6).abs() < 1e-12 && (s.a_ned_mps2[1] + 0.8).abs() < 1e-12);
        assert!((s.yaw_rad - 0.3).abs() < 1e-12 && s.joint_rad == 0.7);
        // Stopped after 1 s, 0.5 m along, at rest, for good.
        for t in [11.0, 12.0, 100.0] {
            let s = b.setpoint(t);
            assert!((s.p_ned_m[0] - 1.3).abs() < 1e-12 && (s.p_ned_m[1] - 2.4).abs() < 1e-12);
            assert_eq!((s.v_ned_mps, s.a_ned_mps2), ([0.0; 3], [0.0; 3]));
        }
        // At rest already: the point where it is.
        let b = Brake::new(&moving([0.0; 3]), 0.0, 0.0, 1.0, 4.0, None);
        assert_eq!(b.setpoint(0.0).p_ned_m, [1.0, 2.0, -1.5]);
        assert_eq!(b.setpoint(0.0).a_ned_mps2, [0.0; 3]);
    }

    #[test]
    fn brakes_harder_for_a_wall_in_the_way_and_rests_out_of_its_margin() {
        let cfg = Config::default();
        let prm = VehicleParams::from(&cfg.vehicle);
        let margin = cfg.safety.clearance_margin_m;
        let mut g = SetpointGuard::new(ClearanceParams::new(&cfg.mpc, margin), &prm);
        let x = moving([1.0, 0.0, 0.0]);
        let f = Footprint::at(&prm, [1.0, 2.0], 0.3, x[ix::ALPHA]);
        let front = f.rotors_m.iter().map(|r| r[0]).fold(f64::MIN, f64::max);
        let wall_at = |room: f64| Segment {
            start_m: [front + prm.prop_radius_m + margin + room, -2.0],
            end_m: [front + prm.prop_radius_m + margin + room, 6.0],
            cluster: 0,
        };
        // 0.3 m of room: 1 m/s² would take 0.5 m, 1.5 m/s² 0.33, 2.25 m/s² 0.22 m.
        g.set_segments(&[wall_at(0.3)], [1.0, 2.0]);
        let b = Brake::new(&x, 0.0, 0.0, 1.0, 4.0, Some(&g));
        assert!((b.decel_mps2() - 2.25).abs() < 1e-12, "{}", b.decel_mps2());
        assert!(b.stop_ned_m()[0] - 1.0 <= 0.3, "{:?}", b.stop_ned_m());
        // 0.05 m of room: even 4 m/s² takes 0.125 m; it brakes at 4, the most allowed, and
        // then rests moved back out of the margin, 0.05 m ahead of where it began.
        g.set_segments(&[wall_at(0.05)], [1.0, 2.0]);
        let b = Brake::new(&x, 0.0, 0.0, 1.0, 4.0, Some(&g));
        assert_eq!(b.decel_mps2(), 4.0);
        let braking = b.setpoint(0.2);
        assert!((braking.p_ned_m[0] - (1.0 + 0.2 - 0.5 * 4.0 * 0.04)).abs() < 1e-12);
        let rest = b.stop_ned_m();
        assert!((rest[0] - 1.05).abs() < 1e-3 && rest[1] == 2.0, "{rest:?}");
        assert_eq!(b.setpoint(1.0).p_ned_m, rest);
        // Without segments in the way, the set deceleration.
        g.set_segments(&[], [1.0, 2.0]);
        assert_eq!(
            Brake::new(&x, 0.0, 0.0, 1.0, 4.0, Some(&g)).decel_mps2(),
            1.0
        );
    }
}
