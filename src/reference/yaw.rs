//! The yaw reference: the travel axis of the previous plan (paper Eq. 12, made
//! robust as measured in closed loop; docs/ARCHITECTURE.md §4).

use std::f64::consts::{PI, TAU};

/// The angle equal to `a` modulo 2π that lies nearest `near`.
pub fn unwrap_near(a: f64, near: f64) -> f64 {
    a - TAU * ((a - near) / TAU).round()
}

/// Of ψ and ψ + π (the footprint is the same under a half turn), the one nearest `near`,
/// unwrapped to be continuous with it.
pub fn axis_near(psi: f64, near: f64) -> f64 {
    let a = unwrap_near(psi, near);
    let b = unwrap_near(psi + PI, near);
    if (a - near).abs() <= (b - near).abs() {
        a
    } else {
        b
    }
}

/// Yaw references for nodes 0..=N from planned horizontal positions (north, east) `plan_ne_m`:
/// the paper's ψ_j = atan2(Δeast, Δnorth) along the previous plan, made a travel axis — the
/// half turn nearer the previous node's reference, continuous from `current_yaw_rad` — and
/// held where the plan does not move.
///
/// Deviation from the paper's Eq. 12 ("successive positions"): the direction at node j
/// is measured to the first later node at least `baseline_m` away, and held when no node of the
/// rest of the horizon is that far. At 0.2 m/s successive nodes are 2 cm apart, so 2 mm of
/// lateral wiggle in a plan's tail is a 0.1 rad reference; yawing while pitched moves the plan
/// sideways, which feeds the next reference. Measured in closed loop on narrow_window: the
/// successive-node reference wound up to ±3.5 rad within 0.3 s and the flight diverged.
pub fn travel_axis(plan_ne_m: &[[f64; 2]], baseline_m: f64, current_yaw_rad: f64, out: &mut [f64]) {
    let mut prev = current_yaw_rad;
    for (j, o) in out.iter_mut().enumerate() {
        if let Some(a) = plan_ne_m.get(j) {
            let far = plan_ne_m[j + 1..]
                .iter()
                .find(|b| (b[0] - a[0]).hypot(b[1] - a[1]) >= baseline_m);
            if let Some(b) = far {
                prev = axis_near((b[1] - a[1]).atan2(b[0] - a[0]), prev);
            }
        }
        *o = prev;
    }
}

/// Near obstacles only: node j keeps the travel axis `travel[j]` when an obstacle segment lies
/// within `radius_m / 2` of the planned position, the reference path's axis `path_dir[j]` when
/// none lies within `radius_m`, and a linear blend between.
///
/// Deviation from a plain travel axis, measured in closed loop on open_field: the rotors are
/// tilted (δ = 25°), so a yaw manoeuvre needs differential thrust that also rolls and pitches the
/// vehicle and curves its path; the travel axis of that curved plan exaggerates the curve the
/// next cycle, and with the lateral weight nearly free (w_h = 0.026) the loop gain exceeded one:
/// plans swung 0.4 m sideways and the yaw reference wound past ±3 rad in 2 s. In open space
/// nothing needs the travel axis; near obstacles it aligns the footprint with a diagonal gap.
pub fn blend_near_obstacles(
    travel: &mut [f64],
    path_dir: &[f64],
    obstacle_dist_m: &[f64],
    radius_m: f64,
) {
    for ((t, &d), &dist) in travel.iter_mut().zip(path_dir).zip(obstacle_dist_m) {
        let w = ((radius_m - dist) / (0.5 * radius_m)).clamp(0.0, 1.0);
        let base = axis_near(d, *t);
        *t = base + w * (*t - base);
    }
}

/// Limits how far each node's yaw reference may move from the previous cycle's reference for
/// the same node (`prev`, already shifted to this cycle's stages) to `max_step_rad`: a damper
/// on the loop plan → reference → plan.
pub fn rate_limit(refs: &mut [f64], prev: &[f64], max_step_rad: f64) {
    for (r, &p) in refs.iter_mut().zip(prev) {
        let v = unwrap_near(*r, p);
        *r = p + (v - p).clamp(-max_step_rad, max_step_rad);
    }
}

/// Yaw references along the reference path's direction (a cold start, no previous plan),
/// continuous from the current yaw and as travel axes.
pub fn along_path(dirs_rad: &[f64], current_yaw_rad: f64, out: &mut [f64]) {
    let mut prev = current_yaw_rad;
    for (o, &d) in out.iter_mut().zip(dirs_rad) {
        prev = axis_near(d, prev);
        *o = prev;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stays_continuous_across_plus_minus_pi() {
        // GIVEN a plan heading south-west-ish, crossing the ±π line, from yaw 3.1
        let plan: Vec<[f64; 2]> = (0..6)
            .map(|k| [-0.05 * k as f64, 0.002 * (k as f64 - 2.5).powi(3)])
            .collect();
        let mut out = [0.0; 6];
        travel_axis(&plan, 0.1, 3.1, &mut out);
        for w in out.windows(2) {
            assert!((w[1] - w[0]).abs() < 0.5, "{out:?}");
        }
        assert!(out.iter().all(|y| (y.abs() - PI).abs() < 0.5), "{out:?}");
    }

    #[test]
    fn holds_on_tiny_steps_and_takes_the_nearer_half_turn() {
        // GIVEN a plan moving south at 0.2 m/s while the vehicle faces north
        let plan: Vec<[f64; 2]> = (0..12).map(|k| [-0.02 * k as f64, 0.0]).collect();
        let mut out = [9.0; 4];
        travel_axis(&plan, 0.15, 0.1, &mut out);
        // THEN the axis is north (0), not south (π): no half turn
        assert!(out.iter().all(|y| y.abs() < 1e-12), "{out:?}");
        // GIVEN a hovering plan THEN the current yaw is held
        let still = [[0.0, 0.0]; 4];
        travel_axis(&still, 0.15, 0.7, &mut out);
        assert_eq!(out, [0.7; 4]);
    }

    #[test]
    fn millimetre_wiggles_do_not_steer_the_axis() {
        // GIVEN a plan north at 2 cm per node with ±2 mm lateral wiggle
        let plan: Vec<[f64; 2]> = (0..26)
            .map(|k| [0.02 * k as f64, if k % 2 == 0 { 0.002 } else { -0.002 }])
            .collect();
        let mut out = [0.0; 26];
        travel_axis(&plan, 0.15, 0.0, &mut out);
        // THEN every node's axis is within 0.03 rad of north (atan2(0.004, 0.15))
        assert!(out.iter().all(|y| y.abs() < 0.03), "{out:?}");
    }

    #[test]
    fn blend_takes_the_path_axis_in_open_space_and_the_travel_axis_near_obstacles() {
        let mut t = [1.0, 1.0, 1.0];
        blend_near_obstacles(&mut t, &[0.0, 0.0, 0.0], &[5.0, 0.75, 0.2], 1.0);
        assert!(
            t[0].abs() < 1e-12 && (t[1] - 0.5).abs() < 1e-12 && (t[2] - 1.0).abs() < 1e-12,
            "{t:?}"
        );
    }

    #[test]
    fn rate_limit_bounds_the_change_per_cycle() {
        let mut r = [1.0, -0.5, TAU + 0.02];
        rate_limit(&mut r, &[0.0, 0.0, 0.0], 0.1);
        assert!(
            (r[0] - 0.1).abs() < 1e-12 && (r[1] + 0.1).abs() < 1e-12 && (r[2] - 0.02).abs() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn along_path_unwraps() {
        let mut out = [0.0; 3];
        along_path(&[3.1, -3.1, -3.0], 3.0, &mut out);
        assert!((out[1] - (TAU - 3.1)).abs() < 1e-12 && (out[2] - (TAU - 3.0)).abs() < 1e-12);
    }
}
