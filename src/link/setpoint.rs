//! Setpoint shaping: the latest plan sampled at the follower's time (position, velocity,
//! acceleration feed-forward, yaw, joint angle). Shared by the simulator and the PX4 link.

use crate::model::ix;
use crate::mpc::Plan;

/// One setpoint in the configuration frame (NED world).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Setpoint {
    /// Position (north, east, down), m.
    pub p_ned_m: [f64; 3],
    /// Velocity feed-forward (north, east, down), m/s.
    pub v_ned_mps: [f64; 3],
    /// Feed-forward acceleration: the plan's velocity slope over the current stage plus the
    /// plan's disturbance feed-forward ([`Plan::feedforward_ned_mps2`]).
    pub a_ned_mps2: [f64; 3],
    /// Yaw ψ of the configuration frame, rad (the autopilot gets ψ + factor·α).
    pub yaw_rad: f64,
    /// Joint angle α, rad.
    pub joint_rad: f64,
    /// Yaw-rate feed-forward dψ/dt, rad/s: the plan's yaw slope over the current stage, as
    /// the acceleration is its velocity slope (0 at rest).
    pub yaw_rate_radps: f64,
    /// The joint's rate dα/dt over the current stage, rad/s: with it the autopilot's yaw
    /// rate is dψ/dt + factor·dα/dt.
    pub joint_rate_radps: f64,
}

impl Setpoint {
    /// At rest at state `x`: its position, yaw ψ and joint angle α, no velocity.
    pub fn at_rest(x: &crate::model::State) -> Self {
        Self {
            p_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
            v_ned_mps: [0.0; 3],
            a_ned_mps2: [0.0; 3],
            yaw_rad: x[ix::YAW],
            joint_rad: x[ix::ALPHA],
            yaw_rate_radps: 0.0,
            joint_rate_radps: 0.0,
        }
    }
}

/// The plan at `t_s`, interpolated linearly between nodes; before the plan its first node,
/// past its end its last node at rest.
pub fn sample(plan: &Plan, t_s: f64) -> Setpoint {
    let n = plan.x.len();
    if n == 0 || plan.t_s.len() != n {
        return Setpoint::default();
    }
    // Finite by construction in the planner; a plan read from elsewhere is checked here.
    let ff = if plan.feedforward_ned_mps2.iter().all(|v| v.is_finite()) {
        plan.feedforward_ned_mps2
    } else {
        [0.0; 3]
    };
    if n == 1 || t_s >= plan.t_s[n - 1] {
        let x = plan.x[n - 1];
        let mut s = from_state(&x, ff);
        if n > 1 && t_s >= plan.t_s[n - 1] {
            s.v_ned_mps = [0.0; 3];
        }
        return s;
    }
    let k = plan.t_s.partition_point(|&t| t <= t_s).clamp(1, n - 1) - 1;
    let (t0, t1) = (plan.t_s[k], plan.t_s[k + 1]);
    let dt = (t1 - t0).max(1e-9);
    let f = ((t_s - t0) / dt).clamp(0.0, 1.0);
    let (a, b) = (plan.x[k], plan.x[k + 1]);
    let lerp = |i: usize| a[i] + f * (b[i] - a[i]);
    Setpoint {
        p_ned_m: [lerp(ix::PN), lerp(ix::PE), lerp(ix::PD)],
        v_ned_mps: [lerp(ix::VN), lerp(ix::VE), lerp(ix::VD)],
        a_ned_mps2: std::array::from_fn(|i| (b[ix::VN + i] - a[ix::VN + i]) / dt + ff[i]),
        yaw_rad: lerp(ix::YAW),
        joint_rad: lerp(ix::ALPHA),
        yaw_rate_radps: (b[ix::YAW] - a[ix::YAW]) / dt,
        joint_rate_radps: (b[ix::ALPHA] - a[ix::ALPHA]) / dt,
    }
}

fn from_state(x: &crate::model::State, a: [f64; 3]) -> Setpoint {
    Setpoint {
        p_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
        v_ned_mps: [x[ix::VN], x[ix::VE], x[ix::VD]],
        a_ned_mps2: a,
        yaw_rad: x[ix::YAW],
        joint_rad: x[ix::ALPHA],
        yaw_rate_radps: 0.0,
        joint_rate_radps: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;

    fn plan() -> Plan {
        let mut a = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut b = hover_state([0.1, 0.0, -1.0], 0.2);
        a[ix::VN] = 0.0;
        b[ix::VN] = 2.0;
        b[ix::ALPHA] = 1.0;
        Plan {
            t_s: vec![5.0, 5.1],
            x: vec![a, b],
            u: vec![[0.0; 5]],
            feedforward_ned_mps2: [0.0; 3],
        }
    }

    #[test]
    fn interpolates_between_nodes_with_the_stage_acceleration() {
        let s = sample(&plan(), 5.05);
        assert!((s.p_ned_m[0] - 0.05).abs() < 1e-12 && (s.v_ned_mps[0] - 1.0).abs() < 1e-12);
        assert!((s.a_ned_mps2[0] - 20.0).abs() < 1e-9);
        assert!((s.yaw_rad - 0.1).abs() < 1e-12 && (s.joint_rad - 0.5).abs() < 1e-12);
        // The yaw and joint slopes over the stage: 0.2 rad and 1 rad in 0.1 s.
        assert!(
            (s.yaw_rate_radps - 2.0).abs() < 1e-9,
            "{}",
            s.yaw_rate_radps
        );
        assert!(
            (s.joint_rate_radps - 10.0).abs() < 1e-9,
            "{}",
            s.joint_rate_radps
        );
    }

    #[test]
    fn past_the_end_holds_the_last_node_at_rest() {
        let s = sample(&plan(), 9.0);
        assert_eq!(s.p_ned_m, [0.1, 0.0, -1.0]);
        assert_eq!(s.v_ned_mps, [0.0; 3]);
        assert_eq!(s.joint_rad, 1.0);
        assert_eq!((s.yaw_rate_radps, s.joint_rate_radps), (0.0, 0.0));
    }

    #[test]
    fn empty_plan_is_harmless() {
        let p = Plan {
            t_s: vec![],
            x: vec![],
            u: vec![],
            feedforward_ned_mps2: [0.0; 3],
        };
        assert_eq!(sample(&p, 1.0), Setpoint::default());
    }
}
