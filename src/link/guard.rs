//! The setpoint guard: a setpoint never asks the vehicle to move deeper into the clearance
//! margin of a seen obstacle it is already inside.
//!
//! The plans keep the margin, but the setpoint is a plan sampled `setpoint_lead_s` ahead: when
//! the vehicle is cornered inside the margin and the plans back away and then return, the
//! sample already carries the return's acceleration towards the obstacle while its position
//! is still behind the vehicle, and the follower's net command points at the obstacle
//! (docs/ARCHITECTURE.md, "setpoint lead"). Replanned every cycle, the vehicle creeps in.
//!
//! For every disc–segment pair of the measured footprint inside the margin (most violated
//! first), the guard removes the component towards the segment from the position offset
//! (setpoint − vehicle), the velocity and the acceleration feed-forward, as a projection on
//! the free half-plane. A pair whose normal opposes one already kept (a squeeze between two
//! faces more than 120° apart) is left out, so the vehicle may still move towards the roomier
//! side. Outside the margin the setpoint passes unchanged.

use super::Setpoint;
use crate::geom::dot;
use crate::model::{ix, State, VehicleParams};
use crate::mpc::clearance::{Clearance, ClearanceParams, Row};
use crate::perception::Segment;

/// Normals kept per setpoint (the most violated pairs).
const MAX_NORMALS: usize = 4;

/// The guard and the segments it guards against.
#[derive(Debug, Clone)]
pub struct SetpointGuard {
    clearance: Clearance,
    rows: Vec<Option<Row>>,
}

impl SetpointGuard {
    /// Guards `prm`'s prop discs (and arms, with `params.arms`) against `params.margin_m`.
    pub fn new(params: ClearanceParams, prm: &VehicleParams) -> Self {
        let clearance = Clearance::new(params, prm);
        let rows = vec![None; clearance.rows_per_stage()];
        Self { clearance, rows }
    }

    /// Replaces the segments (world frame), seen from `vehicle_ne_m`.
    pub fn set_segments(&mut self, segments: &[Segment], vehicle_ne_m: [f64; 2]) {
        self.clearance.set_segments(segments, vehicle_ne_m);
    }

    /// Shapes `sp` for the measured state `x`; returns whether it changed anything.
    pub fn apply(&mut self, x: &State, sp: &mut Setpoint) -> bool {
        if ![x[ix::PN], x[ix::PE], x[ix::YAW], x[ix::ALPHA]]
            .iter()
            .all(|v| v.is_finite())
        {
            return false;
        }
        self.clearance.stage_rows(x, &mut self.rows);
        let mut inside: Vec<(f64, [f64; 2])> = self
            .rows
            .iter()
            .flatten()
            .filter(|r| r.value < 0.0)
            .filter_map(|r| {
                let g = [r.grad[0], r.grad[1]];
                let len = g[0].hypot(g[1]);
                (len > 1e-9).then(|| (r.value, [g[0] / len, g[1] / len]))
            })
            .collect();
        if inside.is_empty() {
            return false;
        }
        inside.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut kept: Vec<[f64; 2]> = Vec::with_capacity(MAX_NORMALS);
        for (_, n) in inside {
            if kept.len() == MAX_NORMALS {
                break;
            }
            // The same face seen by another disc (nothing new), or a squeeze between two
            // faces more than 120° apart (the more violated one wins).
            if kept.iter().any(|k| dot(*k, n) > 0.999 || dot(*k, n) < -0.5) {
                continue;
            }
            kept.push(n);
        }
        let p = [x[ix::PN], x[ix::PE]];
        let mut offset = [sp.p_ned_m[0] - p[0], sp.p_ned_m[1] - p[1]];
        let mut v = [sp.v_ned_mps[0], sp.v_ned_mps[1]];
        let mut a = [sp.a_ned_mps2[0], sp.a_ned_mps2[1]];
        let mut changed = false;
        for d in [&mut offset, &mut v, &mut a] {
            changed |= project(d, &kept);
        }
        if changed {
            sp.p_ned_m[0] = p[0] + offset[0];
            sp.p_ned_m[1] = p[1] + offset[1];
            sp.v_ned_mps[..2].copy_from_slice(&v);
            sp.a_ned_mps2[..2].copy_from_slice(&a);
        }
        changed
    }

    /// Moves the position of `x` the shortest way out of the segments' clearance margin, by
    /// at most `max_shift_m` ([`Clearance::push_out`]); returns the violation left.
    pub fn push_out(&self, x: &mut State, max_shift_m: f64) -> f64 {
        self.clearance.push_out(x, max_shift_m)
    }

    /// The largest fraction f ∈ [0, 1] of the horizontal displacement `d_ne_m` such that the
    /// footprint of `x`, moved along it as far as f·d, never goes deeper into the clearance
    /// margin of the segments than it is at `x` (checked every 2 cm of the way, so a thin
    /// pillar is not jumped over). A hold's braking ([`super::Brake`]) is chosen by it.
    pub fn clear_fraction(&self, x: &State, d_ne_m: [f64; 2]) -> f64 {
        let len = d_ne_m[0].hypot(d_ne_m[1]);
        if !(len.is_finite() && len > 0.0) {
            return if len == 0.0 { 1.0 } else { 0.0 };
        }
        let start = self.clearance.violation(x);
        if !start.is_finite() {
            return 0.0;
        }
        let steps = (len / STOP_CHECK_M).ceil().clamp(1.0, 500.0) as usize;
        let mut moved = *x;
        for j in 1..=steps {
            let f = j as f64 / steps as f64;
            moved[ix::PN] = x[ix::PN] + f * d_ne_m[0];
            moved[ix::PE] = x[ix::PE] + f * d_ne_m[1];
            if self.clearance.violation(&moved) > start + 1e-9 {
                return (j - 1) as f64 / steps as f64;
            }
        }
        1.0
    }
}

/// Spacing of the footprint checks along a hold's way to its stopping point, m.
const STOP_CHECK_M: f64 = 0.02;

/// Projects `d` on the cone {d · n ≥ 0 for every n}: a few passes of half-plane projections
/// (two normals at most 90° apart converge in one), then zero if a pass still left `d`
/// pointing into one of them.
fn project(d: &mut [f64; 2], normals: &[[f64; 2]]) -> bool {
    let mut changed = false;
    for _ in 0..3 {
        let mut moved = false;
        for n in normals {
            let s = dot(*d, *n);
            if s < 0.0 {
                d[0] -= s * n[0];
                d[1] -= s * n[1];
                moved = true;
            }
        }
        changed |= moved;
        if !moved {
            return changed;
        }
    }
    if normals.iter().any(|n| dot(*d, *n) < -1e-12) {
        *d = [0.0; 2];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::footprint::Footprint;
    use crate::model::hover_state;

    const MARGIN: f64 = 0.05;

    fn guard() -> (SetpointGuard, VehicleParams) {
        let cfg = Config::default();
        let prm = VehicleParams::from(&cfg.vehicle);
        let g = SetpointGuard::new(ClearanceParams::new(&cfg.mpc, MARGIN), &prm);
        (g, prm)
    }

    /// A wall through `at` along `dir`, long enough to face the whole vehicle.
    fn wall(at: [f64; 2], dir: [f64; 2], cluster: usize) -> Segment {
        Segment {
            start_m: [at[0] - 3.0 * dir[0], at[1] - 3.0 * dir[1]],
            end_m: [at[0] + 3.0 * dir[0], at[1] + 3.0 * dir[1]],
            cluster,
        }
    }

    /// The vehicle at the origin, heading north, unfolded; and how far its props reach north
    /// and east (the prop discs' outer edges).
    fn vehicle(prm: &VehicleParams) -> (State, [f64; 2]) {
        let x = hover_state([0.0, 0.0, -1.0], 0.0);
        let f = Footprint::at(prm, [0.0, 0.0], 0.0, x[ix::ALPHA]);
        let reach =
            |i: usize| f.rotors_m.iter().map(|r| r[i]).fold(f64::MIN, f64::max) + f.prop_radius_m;
        (x, [reach(0), reach(1)])
    }

    fn moving(p: [f64; 2], v: [f64; 2], a: [f64; 2]) -> Setpoint {
        Setpoint {
            p_ned_m: [p[0], p[1], -1.0],
            v_ned_mps: [v[0], v[1], 0.2],
            a_ned_mps2: [a[0], a[1], -0.3],
            ..Default::default()
        }
    }

    #[test]
    fn outside_the_margin_the_setpoint_passes_unchanged() {
        let (mut g, prm) = guard();
        let (x, reach) = vehicle(&prm);
        // A wall just beyond the margin ahead; the setpoint heads straight for it.
        g.set_segments(
            &[wall([reach[0] + MARGIN + 0.002, 0.0], [0.0, 1.0], 0)],
            [0.0; 2],
        );
        let mut sp = moving([0.3, 0.1], [1.0, 0.2], [2.0, 0.5]);
        let before = sp;
        assert!(!g.apply(&x, &mut sp));
        assert_eq!(sp, before);
    }

    #[test]
    fn inside_the_margin_the_push_towards_the_face_is_removed_and_the_rest_kept() {
        let (mut g, prm) = guard();
        let (x, reach) = vehicle(&prm);
        // Half-way into the margin of a wall ahead (normal: south, towards the vehicle).
        g.set_segments(
            &[wall([reach[0] + 0.5 * MARGIN, 0.0], [0.0, 1.0], 0)],
            [0.0; 2],
        );
        let mut sp = moving([0.3, 0.1], [1.0, 0.2], [2.0, -0.5]);
        assert!(g.apply(&x, &mut sp));
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // North (towards the wall) removed from offset, velocity and acceleration; east and
        // down untouched.
        assert!(
            close(sp.p_ned_m[0], 0.0) && close(sp.p_ned_m[1], 0.1),
            "{sp:?}"
        );
        assert!(
            close(sp.v_ned_mps[0], 0.0) && close(sp.v_ned_mps[1], 0.2),
            "{sp:?}"
        );
        assert!(
            close(sp.a_ned_mps2[0], 0.0) && close(sp.a_ned_mps2[1], -0.5),
            "{sp:?}"
        );
        assert!(close(sp.p_ned_m[2], -1.0) && close(sp.v_ned_mps[2], 0.2));
        assert!(close(sp.a_ned_mps2[2], -0.3));
        // Away from the wall, everything passes.
        let mut away = moving([-0.3, 0.1], [-1.0, 0.2], [-2.0, -0.5]);
        let before = away;
        assert!(!g.apply(&x, &mut away));
        assert_eq!(away, before);
    }

    #[test]
    fn in_an_inside_corner_both_faces_are_kept_out_of() {
        let (mut g, prm) = guard();
        let (x, reach) = vehicle(&prm);
        // Walls ahead (north) and to the right (east), both half-way into the margin.
        g.set_segments(
            &[
                wall([reach[0] + 0.5 * MARGIN, 0.0], [0.0, 1.0], 0),
                wall([0.0, reach[1] + 0.5 * MARGIN], [1.0, 0.0], 1),
            ],
            [0.0; 2],
        );
        let mut sp = moving([0.3, 0.3], [1.0, -0.4], [2.0, 1.0]);
        assert!(g.apply(&x, &mut sp));
        assert!(
            sp.p_ned_m[0].abs() < 1e-9 && sp.p_ned_m[1].abs() < 1e-9,
            "{sp:?}"
        );
        // The velocity's west part leads out of the corner: kept.
        assert!(sp.v_ned_mps[0].abs() < 1e-9 && (sp.v_ned_mps[1] + 0.4).abs() < 1e-9);
        assert!(sp.a_ned_mps2[0].abs() < 1e-9 && sp.a_ned_mps2[1].abs() < 1e-9);
    }

    #[test]
    fn in_a_squeeze_the_more_violated_face_wins() {
        let (mut g, prm) = guard();
        let (x, reach) = vehicle(&prm);
        // Inside the margin of a wall ahead and of one behind, deeper into the one ahead: the
        // vehicle may still move back, towards the roomier side, but not on.
        let back = -reach[0] - 0.8 * MARGIN;
        g.set_segments(
            &[
                wall([reach[0] + 0.2 * MARGIN, 0.0], [0.0, 1.0], 0),
                wall([back, 0.0], [0.0, 1.0], 1),
            ],
            [0.0; 2],
        );
        let mut on = moving([0.3, 0.0], [1.0, 0.0], [2.0, 0.0]);
        assert!(g.apply(&x, &mut on));
        assert!(
            on.p_ned_m[0].abs() < 1e-9 && on.v_ned_mps[0].abs() < 1e-9,
            "{on:?}"
        );
        let mut back_sp = moving([-0.3, 0.0], [-1.0, 0.0], [-2.0, 0.0]);
        let before = back_sp;
        assert!(!g.apply(&x, &mut back_sp));
        assert_eq!(back_sp, before);
    }

    #[test]
    fn the_cone_projection_never_leaves_a_push_into_a_kept_face() {
        // Normals 120° apart: a pass of half-plane projections can leave the second
        // violated; the result still points into neither.
        let s3 = 3f64.sqrt() / 2.0;
        let normals = [[1.0, 0.0], [-0.5, s3]];
        for k in 0..360 {
            let t = (k as f64).to_radians();
            let mut d = [t.cos(), t.sin()];
            project(&mut d, &normals);
            for n in &normals {
                assert!(dot(d, *n) >= -1e-9, "angle {k}: {d:?}");
            }
        }
    }

    #[test]
    fn a_stopping_point_is_cut_short_of_the_margin_and_never_jumps_a_pillar() {
        let (mut g, prm) = guard();
        let (x, reach) = vehicle(&prm);
        // A wall 0.3 m beyond the margin ahead: 1 m north is cut to about 0.3 m.
        let room = 0.3;
        g.set_segments(
            &[wall([reach[0] + MARGIN + room, 0.0], [0.0, 1.0], 0)],
            [0.0; 2],
        );
        let f = g.clear_fraction(&x, [1.0, 0.0]);
        assert!((room - 0.02..=room).contains(&f), "{f}");
        // Sideways along the wall, nothing is in the way.
        assert_eq!(g.clear_fraction(&x, [0.0, 1.0]), 1.0);
        // A stopping point beyond a thin post in front of a prop: its end is clear, the way
        // is not.
        let e = Footprint::at(&prm, [0.0, 0.0], 0.0, x[ix::ALPHA]).rotors_m[0][1];
        let post = Segment {
            start_m: [reach[0] + MARGIN + room, e - 0.02],
            end_m: [reach[0] + MARGIN + room, e + 0.02],
            cluster: 0,
        };
        g.set_segments(&[post], [0.0; 2]);
        let f = g.clear_fraction(&x, [2.0, 0.0]);
        assert!(f * 2.0 <= room + 0.02, "{f}");
        // Already inside the margin, moving no deeper is allowed, deeper is not.
        g.set_segments(
            &[wall([reach[0] + 0.5 * MARGIN, 0.0], [0.0, 1.0], 0)],
            [0.0; 2],
        );
        assert_eq!(g.clear_fraction(&x, [0.5, 0.0]), 0.0);
        assert_eq!(g.clear_fraction(&x, [-0.5, 0.0]), 1.0);
        // No displacement, or one that is not finite.
        assert_eq!(g.clear_fraction(&x, [0.0, 0.0]), 1.0);
        assert_eq!(g.clear_fraction(&x, [f64::NAN, 0.0]), 0.0);
    }

    #[test]
    fn a_state_that_is_not_finite_is_left_alone() {
        let (mut g, prm) = guard();
        let (mut x, reach) = vehicle(&prm);
        g.set_segments(
            &[wall([reach[0] + 0.5 * MARGIN, 0.0], [0.0, 1.0], 0)],
            [0.0; 2],
        );
        x[ix::PN] = f64::NAN;
        let mut sp = moving([0.3, 0.1], [1.0, 0.2], [2.0, -0.5]);
        let before = sp;
        assert!(!g.apply(&x, &mut sp));
        assert_eq!(sp, before);
    }
}
