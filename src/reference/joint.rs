//! The joint-angle reference from the body-y clearance (paper Eq. 13–14).

use crate::model::VehicleParams;
use crate::perception::Segment;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Rays cast per side, spread along body x over the whole vehicle.
const RAY_ORIGINS: usize = 5;

/// α_ref for a half-width clearance `d_by_m` (paper): w = max(d*_by − d_min, p_l/2);
/// α_ref = 0 if w > l cos(π/4) + p_l/2, else π/2 − 2 asin((w − p_l/2)/l).
pub fn alpha_for_clearance(prm: &VehicleParams, d_by_m: f64, d_min_m: f64) -> f64 {
    let r = prm.prop_radius_m;
    let l = prm.arm_length_m;
    let w = (d_by_m - d_min_m).max(r);
    if !w.is_finite() || w > l * FRAC_PI_4.cos() + r {
        return 0.0;
    }
    let ratio = ((w - r) / l).clamp(0.0, 1.0);
    (FRAC_PI_2 - 2.0 * ratio.asin()).clamp(0.0, prm.joint_max_rad)
}

/// Distance along the ray o + t·dir (dir unit, t ∈ [0, max]) to the first segment, or ∞.
pub fn ray_distance(o: [f64; 2], dir: [f64; 2], max_m: f64, segments: &[Segment]) -> f64 {
    let mut best = f64::INFINITY;
    for s in segments {
        let e = [s.end_m[0] - s.start_m[0], s.end_m[1] - s.start_m[1]];
        let den = dir[0] * e[1] - dir[1] * e[0];
        if den.abs() < 1e-12 {
            continue; // parallel: a grazing ray meets the wall's ends elsewhere
        }
        let w = [s.start_m[0] - o[0], s.start_m[1] - o[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let u = (w[0] * dir[1] - w[1] * dir[0]) / den;
        if (0.0..=max_m).contains(&t) && (0.0..=1.0).contains(&u) && t < best {
            best = t;
        }
    }
    best
}

/// The smallest ±body-y clearance of a vehicle at (north, east) with yaw ψ: rays cast from
/// points spanning the whole vehicle along body x, from −(l + p_l/2) to +(l + p_l/2) — casting
/// from the centre alone folds too late (docs/ARCHITECTURE.md §4).
pub fn body_y_clearance(
    prm: &VehicleParams,
    p_ne_m: [f64; 2],
    yaw_rad: f64,
    ray_m: f64,
    segments: &[Segment],
) -> f64 {
    let (s, c) = yaw_rad.sin_cos();
    let (bx, by) = ([c, s], [-s, c]);
    let half = prm.arm_length_m + prm.prop_radius_m;
    let mut best = f64::INFINITY;
    for k in 0..RAY_ORIGINS {
        let t = -half + 2.0 * half * k as f64 / (RAY_ORIGINS - 1) as f64;
        let o = [p_ne_m[0] + t * bx[0], p_ne_m[1] + t * bx[1]];
        for sign in [1.0, -1.0] {
            let d = ray_distance(o, [sign * by[0], sign * by[1]], ray_m, segments);
            best = best.min(d);
        }
    }
    best
}

/// Replaces each `α_ref[k]` by the maximum over nodes k − lookbehind ..= k + lookahead: the
/// look-ahead starts folding early enough for the servo; the look-behind keeps
/// the vehicle folded a little after the rays clear, because the tracking cost on the unfolded
/// nodes ahead otherwise makes the plan start unfolding while the rear props are still in the
/// slot (measured on narrow_window: the smallest clearance, 0.020 m, was at the exit).
pub fn max_over_window(alpha: &mut [f64], lookbehind: usize, lookahead: usize) {
    let src = alpha.to_vec();
    let n = src.len();
    for k in 0..n {
        let (lo, hi) = (k.saturating_sub(lookbehind), (k + lookahead + 1).min(n));
        alpha[k] = src[lo..hi].iter().copied().fold(0.0, f64::max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prm() -> VehicleParams {
        VehicleParams::default()
    }

    #[test]
    fn open_space_does_not_fold_and_tight_space_folds_fully() {
        assert_eq!(alpha_for_clearance(&prm(), f64::INFINITY, 0.16), 0.0);
        assert_eq!(alpha_for_clearance(&prm(), 1.0, 0.16), 0.0);
        assert!((alpha_for_clearance(&prm(), 0.2, 0.16) - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn in_between_follows_the_paper_formula() {
        // GIVEN d = 0.35: w = 0.19, α = π/2 − 2 asin(0.11 / 0.228)
        let expect = FRAC_PI_2 - 2.0 * (0.11f64 / 0.228).asin();
        assert!((alpha_for_clearance(&prm(), 0.35, 0.16) - expect).abs() < 1e-12);
        // and the folded half-width l sin(π/4 − α/2) + r equals w
        let half = crate::model::footprint::half_width_m(&prm(), expect);
        assert!((half - 0.19).abs() < 1e-12);
    }

    #[test]
    fn rays_from_the_nose_see_a_wall_the_centre_misses() {
        // GIVEN a wall on the right (east = 0.25) that starts 0.2 m ahead of the centre
        let wall = [Segment {
            start_m: [0.2, 0.25],
            end_m: [2.0, 0.25],
            cluster: 0,
        }];
        assert!(ray_distance([0.0, 0.0], [0.0, 1.0], 0.5, &wall).is_infinite());
        let d = body_y_clearance(&prm(), [0.0, 0.0], 0.0, 0.5, &wall);
        assert!((d - 0.25).abs() < 1e-12, "{d}");
    }

    #[test]
    fn window_takes_the_maximum_ahead_and_behind() {
        let mut a = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        max_over_window(&mut a, 0, 2);
        assert_eq!(a, [0.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
        let mut a = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        max_over_window(&mut a, 1, 2);
        assert_eq!(a, [0.0, 1.0, 1.0, 1.0, 1.0, 0.0]);
    }
}
