//! Range smoothing at close range, before clustering: an edge-preserving median along the scan.
//!
//! Range noise is a fixed few centimetres per return, while the beams' spacing on a surface
//! grows with range (r·Δθ: 2 mm at 0.16 m, 13 mm at 1 m for a 502-beam turn). Close to a slot
//! wall the noise is then many times the beam spacing and breaks the wall into zig-zag pieces
//! (with 3 cm noise a folded vehicle's 8 cm each side is lost to phantom segments). Each range
//! is replaced by the median of the returns whose beams fall within an arc of `arc_m` centred
//! on it, on the same surface (range within `jump_m` of its own), as many from each side. The
//! window holds many returns near the sensor and none beyond ~0.6 m (a 3 cm arc over 502
//! beams), where the fits already average many points; the symmetric median keeps a linear
//! ramp (an oblique wall) unbiased and a step sharp. On a curved face it shifts the nearest
//! point back by the sagitta of the window: (arc/2)²/(2R), 1 mm for a 0.1 m pillar.

use super::filter::ScanPoint;
use super::frames::BodyToWorld;
use std::f64::consts::TAU;

/// Returns each side a window needs: where the arc holds fewer (far from the sensor, where
/// one beam spans much of it), a median would only trade a return for its neighbour's at
/// corners and box ends, and the fits average many points anyway.
const MIN_PER_SIDE: usize = 2;

/// The smoothing window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothParams {
    /// Arc length of the window on the surface, m (0: off).
    pub arc_m: f64,
    /// Neighbours whose range differs more than this are another surface, m.
    pub jump_m: f64,
}

/// Smooths the ranges of `points` (sorted by bearing, as [`super::filter::valid_points`] leaves
/// them) in place and moves each point to its new range along its beam. `ranges` is scratch.
pub fn smooth_ranges(
    points: &mut [ScanPoint],
    tf: &BodyToWorld,
    p: SmoothParams,
    ranges: &mut Vec<f64>,
    window: &mut Vec<f64>,
) {
    let n = points.len();
    if p.arc_m <= 0.0 || n < 3 {
        return;
    }
    ranges.clear();
    ranges.extend(points.iter().map(|q| q.range_m));
    for i in 0..n {
        let (b0, r0) = (points[i].bearing_rad, ranges[i]);
        let half_rad = 0.5 * p.arc_m / r0;
        // The same surface's returns within the arc on each side, nearest first; the window
        // takes as many from each side, so a ramp's median is its centre (a run's end stays).
        let side = |dir: isize, out: &mut Vec<f64>| {
            out.clear();
            for step in 1..n {
                let j = (i as isize + dir * step as isize).rem_euclid(n as isize) as usize;
                let gap = (points[j].bearing_rad - b0).abs();
                if j == i || gap.min(TAU - gap) > half_rad {
                    break;
                }
                // Another surface (or an outlier): skipped, the walk goes on.
                if (ranges[j] - r0).abs() <= p.jump_m {
                    out.push(ranges[j]);
                }
            }
        };
        side(1, window);
        let right = window.len();
        window.push(r0);
        let mut left = std::mem::take(window);
        let mut lside = Vec::new();
        side(-1, &mut lside);
        let m = right.min(lside.len());
        if m < MIN_PER_SIDE {
            *window = left;
            continue;
        }
        left.truncate(m);
        left.push(r0);
        left.extend_from_slice(&lside[..m]);
        let mid = left.len() / 2;
        left.select_nth_unstable_by(mid, f64::total_cmp);
        let r = left[mid];
        points[i].range_m = r;
        points[i].p_ne_m = tf.point_ne_m(points[i].bearing_rad, r);
        *window = left;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::frames::ScanPose;

    fn ring(ranges: &[f64]) -> Vec<ScanPoint> {
        let tf = BodyToWorld::new(&ScanPose::default(), [0.0; 3]);
        let n = ranges.len();
        ranges
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let b = TAU * i as f64 / n as f64;
                ScanPoint {
                    bearing_rad: b,
                    range_m: r,
                    p_ne_m: tf.point_ne_m(b, r),
                }
            })
            .collect()
    }

    #[test]
    fn close_noise_is_removed_far_points_are_kept_and_jumps_survive() {
        // GIVEN 502 beams: a surface at 0.2 m with uniform ±3 cm noise (std 1.7 cm) on one
        // half, and a step to 3 m on the other half with a single spike
        let n = 502;
        let mut seed = 11u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.06
        };
        let mut r: Vec<f64> = (0..n)
            .map(|i| if i < n / 2 { 0.2 + noise() } else { 3.0 })
            .collect();
        r[400] = 3.05;
        let rms =
            |v: &[f64]| (v.iter().map(|x| (x - 0.2).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        let before = rms(&r[5..n / 2 - 5]);
        let mut pts = ring(&r);
        let tf = BodyToWorld::new(&ScanPose::default(), [0.0; 3]);
        let p = SmoothParams {
            arc_m: 0.04,
            jump_m: 0.1,
        };
        smooth_ranges(&mut pts, &tf, p, &mut Vec::new(), &mut Vec::new());
        // THEN near the sensor each window holds ~16 returns (±0.1 rad at 12.5 mrad): the
        // error falls to under half (measured 0.0174 m -> 0.0074 m)
        let near: Vec<f64> = pts[5..n / 2 - 5].iter().map(|q| q.range_m).collect();
        let after = rms(&near);
        assert!(after < 0.5 * before, "rms {before:.4} -> {after:.4}");
        // AND far away the window is one beam (a 4 cm arc < 3 m × 12.5 mrad): the spike stays
        assert_eq!(pts[400].range_m, 3.05);
        // AND the 0.2 m / 3 m edge is not smeared: no point lands between the surfaces
        assert!(pts.iter().all(|q| q.range_m < 0.3 || q.range_m > 2.9));
        // AND every point moved along its own beam
        for q in &pts {
            assert!((q.p_ne_m[0].hypot(q.p_ne_m[1]) - q.range_m).abs() < 1e-12);
        }
    }
}
