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

/// Yaw references for nodes 0..=N from planned horizontal positions (north, east) `plan_ne_m`
/// spaced `dt_s` apart: ψ_j = atan2(Δeast, Δnorth) of successive nodes as a travel axis —
/// held while the planned speed is below `hold_speed_mps`, the half turn nearer the previous
/// node's reference chosen, continuous from `current_yaw_rad` — and ψ_N = ψ_{N−1}.
pub fn travel_axis(
    plan_ne_m: &[[f64; 2]],
    dt_s: f64,
    hold_speed_mps: f64,
    current_yaw_rad: f64,
    out: &mut [f64],
) {
    let mut prev = current_yaw_rad;
    for (j, o) in out.iter_mut().enumerate() {
        if let (Some(a), Some(b)) = (plan_ne_m.get(j), plan_ne_m.get(j + 1)) {
            let (dn, de) = (b[0] - a[0], b[1] - a[1]);
            if dn.hypot(de) > hold_speed_mps * dt_s {
                prev = axis_near(de.atan2(dn), prev);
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
        travel_axis(&plan, 0.1, 0.05, 3.1, &mut out);
        for w in out.windows(2) {
            assert!((w[1] - w[0]).abs() < 0.5, "{out:?}");
        }
        assert!(out.iter().all(|y| (y.abs() - PI).abs() < 0.5), "{out:?}");
    }

    #[test]
    fn holds_on_tiny_steps_and_takes_the_nearer_half_turn() {
        // GIVEN a plan moving south at 0.2 m/s while the vehicle faces north
        let plan: Vec<[f64; 2]> = (0..4).map(|k| [-0.02 * k as f64, 0.0]).collect();
        let mut out = [9.0; 4];
        travel_axis(&plan, 0.1, 0.05, 0.1, &mut out);
        // THEN the axis is north (0), not south (π): no half turn
        assert!(out.iter().all(|y| y.abs() < 1e-12), "{out:?}");
        // GIVEN a hovering plan THEN the current yaw is held
        let still = [[0.0, 0.0]; 4];
        travel_axis(&still, 0.1, 0.05, 0.7, &mut out);
        assert_eq!(out, [0.7; 4]);
    }

    #[test]
    fn along_path_unwraps() {
        let mut out = [0.0; 3];
        along_path(&[3.1, -3.1, -3.0], 3.0, &mut out);
        assert!((out[1] - (TAU - 3.1)).abs() < 1e-12 && (out[2] - (TAU - 3.0)).abs() < 1e-12);
    }
}
