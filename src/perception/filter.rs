//! Step 1–2 of the pipeline: drop invalid returns and place the valid ones in the world.

use super::frames::{BodyToWorld, ScanPose};
use super::types::Scan;
use crate::config::{LidarConfig, PerceptionConfig};
use std::f64::consts::TAU;

/// A valid return placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    /// Body bearing wrapped into [0, 2π), rad; the scan order.
    pub bearing_rad: f64,
    /// Measured range, m.
    pub range_m: f64,
    /// Horizontal world position (north, east), m.
    pub p_ne_m: [f64; 2],
}

/// The accepted range interval, m: the sensor's limits and the perception crop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeGate {
    /// Shortest range kept, m.
    pub min_m: f64,
    /// Longest range kept, m.
    pub max_m: f64,
}

impl RangeGate {
    /// The sensor's valid interval, cut at `perception.range_crop_m`.
    pub fn new(perception: &PerceptionConfig, lidar: &LidarConfig) -> Self {
        Self {
            min_m: lidar.range_min_m,
            max_m: lidar.range_max_m.min(perception.range_crop_m),
        }
    }

    /// Valid: finite, > 0 and inside [min_m, max_m]; NaN, ±∞ and 0 are invalid returns.
    pub fn accepts(&self, range_m: f64) -> bool {
        range_m.is_finite() && range_m > 0.0 && range_m >= self.min_m && range_m <= self.max_m
    }
}

/// Fills `out` with the scan's valid returns in the world frame, sorted by wrapped bearing
/// (ties by range), so the result does not depend on where the revolution
/// started. A return is dropped when its bearing is not finite, its range fails the gate,
/// its quality is 0 (the RPLIDAR's "no measurement"), or its world point is not finite.
/// Mismatched array lengths use the common prefix.
pub fn valid_points(
    scan: &Scan,
    pose: &ScanPose,
    mount_offset_m: [f64; 3],
    gate: RangeGate,
    out: &mut Vec<ScanPoint>,
) {
    out.clear();
    let tf = BodyToWorld::new(pose, mount_offset_m);
    let quality = scan.quality.as_deref();
    for (i, (&a, &r)) in scan.angles_rad.iter().zip(&scan.ranges_m).enumerate() {
        let q_ok = quality.is_none_or(|q| q.get(i).is_none_or(|&q| q > 0));
        if !(a.is_finite() && gate.accepts(r) && q_ok) {
            continue;
        }
        let p = tf.point_ne_m(a, r);
        if p[0].is_finite() && p[1].is_finite() {
            out.push(ScanPoint {
                bearing_rad: a.rem_euclid(TAU),
                range_m: r,
                p_ne_m: p,
            });
        }
    }
    // Unstable (allocation-free) sort; ties broken by range so the order stays
    // independent of where the revolution started.
    out.sort_unstable_by(|a, b| {
        a.bearing_rad
            .total_cmp(&b.bearing_rad)
            .then(a.range_m.total_cmp(&b.range_m))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_returns_are_dropped_not_errors() {
        let scan = Scan {
            stamp_s: 0.0,
            angles_rad: vec![0.0, 0.1, 0.2, 0.3, 0.4, f64::NAN, 0.6, 0.7],
            ranges_m: vec![1.0, f64::NAN, f64::INFINITY, 0.0, 0.01, 1.0, 5.0, -1.0],
            quality: None,
        };
        let gate = RangeGate::new(&PerceptionConfig::default(), &LidarConfig::default());
        let mut out = Vec::new();
        valid_points(&scan, &ScanPose::default(), [0.0; 3], gate, &mut out);
        // Only the first survives: NaN, inf, 0, below 0.02 m, NaN bearing, beyond the 3.75 m
        // crop and negative are all invalid.
        assert_eq!(out.len(), 1);
        assert!((out[0].p_ne_m[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn zero_quality_is_invalid_and_bearings_wrap_and_sort() {
        let scan = Scan {
            stamp_s: 0.0,
            angles_rad: vec![6.0, -0.5, 0.5],
            ranges_m: vec![1.0, 1.0, 1.0],
            quality: Some(vec![10, 10, 0]),
        };
        let gate = RangeGate::new(&PerceptionConfig::default(), &LidarConfig::default());
        let mut out = Vec::new();
        valid_points(&scan, &ScanPose::default(), [0.0; 3], gate, &mut out);
        let b: Vec<f64> = out.iter().map(|p| p.bearing_rad).collect();
        assert_eq!(b.len(), 2);
        // −0.5 wraps to 2π − 0.5 = 5.78, which sorts before 6.0; the 0-quality one is gone.
        assert!((b[0] - (TAU - 0.5)).abs() < 1e-12);
        assert!((b[1] - 6.0).abs() < 1e-12);
    }
}
