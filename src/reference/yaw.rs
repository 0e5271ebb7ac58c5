//! The yaw reference: the travel axis of the previous plan (paper Eq. yaw reference, made
//! robust as DESIGN.md §7 measured).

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
/// Deviation from the paper and DESIGN.md §7 ("successive positions"): the direction at node j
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
    fn along_path_unwraps() {
        let mut out = [0.0; 3];
        along_path(&[3.1, -3.1, -3.0], 3.0, &mut out);
        assert!((out[1] - (TAU - 3.1)).abs() < 1e-12 && (out[2] - (TAU - 3.0)).abs() < 1e-12);
    }
}
