//! The whole of Algorithm 1 (DESIGN.md §5) with buffers allocated once: filter, body →
//! world, DBSCAN, break points, TLS fits, merging, then the nearest-first cap.

use super::cluster::{Dbscan, Labels};
use super::filter::{valid_points, RangeGate, ScanPoint};
use super::frames::{BodyToWorld, ScanPose};
use super::segments::{SplitParams, Splitter};
use super::smooth::{smooth_ranges, SmoothParams};
use super::types::{Scan, Segment};
use crate::config::{LidarConfig, PerceptionConfig};
use crate::geom::point_segment_distance;

/// Scan → world-frame obstacle segments, reusing its workspace from scan to scan.
#[derive(Debug, Clone)]
pub struct SegmentExtractor {
    gate: RangeGate,
    mount_offset_m: [f64; 3],
    smooth: SmoothParams,
    eps_m: f64,
    min_points: usize,
    split: SplitParams,
    max_segments: usize,
    points: Vec<ScanPoint>,
    /// Scratch of the range smoother.
    ranges: Vec<f64>,
    window: Vec<f64>,
    xy: Vec<[f64; 2]>,
    labels: Labels,
    dbscan: Dbscan,
    /// Point indices grouped by cluster, each group in scan order.
    order: Vec<u32>,
    /// Start of each cluster's group in `order` (one extra entry at the end).
    group_start: Vec<usize>,
    /// Write cursor per cluster while grouping.
    group_fill: Vec<usize>,
    splitter: Splitter,
    segments: Vec<Segment>,
    ranked: Vec<(f64, Segment)>,
}

impl SegmentExtractor {
    /// All thresholds from `[perception]`; the range limits and mount offset from `[lidar]`.
    pub fn new(perception: &PerceptionConfig, lidar: &LidarConfig) -> Self {
        let p = perception;
        Self {
            gate: RangeGate::new(p, lidar),
            mount_offset_m: lidar.mount_offset_m,
            smooth: SmoothParams {
                arc_m: p.smooth_arc_m,
                jump_m: p.smooth_jump_m,
            },
            eps_m: p.dbscan_eps_m,
            min_points: p.dbscan_min_points,
            split: SplitParams {
                jump_m: p.break_range_jump_factor * p.dbscan_eps_m,
                break_angle_rad: p.break_angle_deg.to_radians(),
                window_points: p.break_window_points,
                deviation_m: p.break_deviation_m,
                baseline_m: p.break_baseline_m,
                merge_angle_rad: p.merge_angle_rad,
                merge_distance_m: p.merge_distance_m,
            },
            max_segments: p.max_segments,
            points: Vec::new(),
            ranges: Vec::new(),
            window: Vec::new(),
            xy: Vec::new(),
            labels: Vec::new(),
            dbscan: Dbscan::default(),
            order: Vec::new(),
            group_start: Vec::new(),
            group_fill: Vec::new(),
            splitter: Splitter::default(),
            segments: Vec::new(),
            ranked: Vec::new(),
        }
    }

    /// Segments in the world frame (north, east, m) for a scan taken at `pose`, nearest to
    /// the vehicle first, at most `max_segments`. Never fails: invalid returns are dropped,
    /// and an empty or all-invalid scan gives no segments.
    pub fn extract(&mut self, scan: &Scan, pose: &ScanPose) -> &[Segment] {
        valid_points(scan, pose, self.mount_offset_m, self.gate, &mut self.points);
        let tf = BodyToWorld::new(pose, self.mount_offset_m);
        smooth_ranges(
            &mut self.points,
            &tf,
            self.smooth,
            &mut self.ranges,
            &mut self.window,
        );
        self.xy.clear();
        self.xy.extend(self.points.iter().map(|p| p.p_ne_m));
        let clusters = self
            .dbscan
            .run(&self.xy, self.eps_m, self.min_points, &mut self.labels);
        self.group_by_cluster(clusters);
        self.segments.clear();
        for c in 0..clusters {
            let group = &mut self.order[self.group_start[c]..self.group_start[c + 1]];
            start_after_widest_gap(group, &self.points);
            let group = &self.order[self.group_start[c]..self.group_start[c + 1]];
            self.splitter
                .cluster_segments(&self.xy, group, c, &self.split, &mut self.segments);
        }
        self.cap_nearest_first([pose.p_ned_m[0], pose.p_ned_m[1]]);
        &self.segments
    }

    /// The valid returns of the last scan in the world frame (north, east, m), scan order.
    pub fn points_ne_m(&self) -> &[[f64; 2]] {
        &self.xy
    }

    /// The DBSCAN cluster of each point of [`Self::points_ne_m`] (`None` = noise).
    pub fn labels(&self) -> &[Option<usize>] {
        &self.labels
    }

    /// Counting sort of point indices by cluster id, keeping scan order inside a cluster.
    fn group_by_cluster(&mut self, clusters: usize) {
        self.group_start.clear();
        self.group_start.resize(clusters + 1, 0);
        for c in self.labels.iter().flatten() {
            self.group_start[c + 1] += 1;
        }
        for c in 0..clusters {
            self.group_start[c + 1] += self.group_start[c];
        }
        self.order.clear();
        self.order.resize(self.group_start[clusters], 0);
        self.group_fill.clear();
        self.group_fill.extend_from_slice(&self.group_start);
        for (i, l) in self.labels.iter().enumerate() {
            if let Some(c) = *l {
                self.order[self.group_fill[c]] = i as u32;
                self.group_fill[c] += 1;
            }
        }
    }

    /// Keeps the `max_segments` segments nearest to `p_ne_m`, ordered nearest first.
    fn cap_nearest_first(&mut self, p_ne_m: [f64; 2]) {
        self.ranked.clear();
        self.ranked.extend(
            self.segments
                .iter()
                .map(|s| (point_segment_distance(p_ne_m, s.start_m, s.end_m), *s)),
        );
        let by_distance = |a: &(f64, Segment), b: &(f64, Segment)| a.0.total_cmp(&b.0);
        if self.ranked.len() > self.max_segments {
            self.ranked
                .select_nth_unstable_by(self.max_segments, by_distance);
            self.ranked.truncate(self.max_segments);
        }
        self.ranked.sort_by(by_distance);
        self.segments.clear();
        self.segments.extend(self.ranked.iter().map(|r| r.1));
    }
}

/// A cluster's points in bearing order may wrap through bearing 0: rotate the group so it
/// starts just after the widest bearing gap between consecutive members (circularly), so
/// the sequence runs along the obstacle without a seam.
fn start_after_widest_gap(group: &mut [u32], points: &[ScanPoint]) {
    let n = group.len();
    if n < 2 {
        return;
    }
    let bearing = |k: usize| points[group[k] as usize].bearing_rad;
    let mut widest = (bearing(0) + std::f64::consts::TAU - bearing(n - 1), 0);
    for k in 1..n {
        let gap = bearing(k) - bearing(k - 1);
        if gap > widest.0 {
            widest = (gap, k);
        }
    }
    group.rotate_left(widest.1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A straight wall at north 1 seen from the origin, bearings in [−0.6, 0.6] rad written
    /// in [0, 2π), so the cluster straddles bearing 0.
    fn wall_scan() -> Scan {
        let angles: Vec<f64> = (0..97)
            .map(|k| (-0.6 + 0.0125 * k as f64).rem_euclid(TAU))
            .collect();
        let ranges = angles.iter().map(|a| 1.0 / a.cos()).collect();
        Scan {
            stamp_s: 0.0,
            angles_rad: angles,
            ranges_m: ranges,
            quality: None,
        }
    }

    #[test]
    fn a_cluster_straddling_bearing_zero_is_one_segment() {
        let mut ex = SegmentExtractor::new(&PerceptionConfig::default(), &LidarConfig::default());
        let segs = ex.extract(&wall_scan(), &ScanPose::default());
        assert_eq!(segs.len(), 1, "{segs:?}");
        // Ends at east ±tan 0.6 = ±0.684 m.
        let (a, b) = (segs[0].start_m, segs[0].end_m);
        assert!((a[0] - 1.0).abs() < 1e-9 && (b[0] - 1.0).abs() < 1e-9);
        assert!((a[1].abs() - 0.6f64.tan()).abs() < 1e-9 && (a[1] + b[1]).abs() < 1e-9);
    }

    #[test]
    fn cap_keeps_a_segment_placed_by_the_pose() {
        let mut ex = SegmentExtractor::new(
            &PerceptionConfig {
                max_segments: 1,
                ..PerceptionConfig::default()
            },
            &LidarConfig::default(),
        );
        // The same wall seen from 0.5 m south is 1.5 m away; still one segment, kept.
        let segs = ex.extract(&wall_scan(), &ScanPose::planar(-0.5, 0.0, 0.0));
        assert_eq!(segs.len(), 1);
        assert!((segs[0].start_m[0] - 0.5).abs() < 1e-9);
    }
}
