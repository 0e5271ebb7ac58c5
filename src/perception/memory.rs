//! A short memory of obstacle segments: what a scan does not show is not free space.
//!
//! A 2D LiDAR on a multirotor scans the plane of its own attitude. Tilted by 0.2 rad to
//! brake or swerve, its beams rise 0.2 m per metre and pass over the top of a pillar a metre
//! away; a dropout or range noise breaks a small obstacle's cluster below DBSCAN's core
//! count. The obstacle is then missing from one or two scans, and a planner that trusts
//! each scan alone plans through it. Measured on cluttered_pillars with 3 cm range noise:
//! mid-swerve the segment count fell from 12 to 2 in four scans, and three seeds in seven
//! flew 0.11–0.16 m into a pillar; remembering the last 0.3 s of segments, none touched.
//!
//! A remembered segment is dropped when
//! - it is older than `keep_s` (the world is static, but the pose the segment was placed
//!   with drifts, and a stale map must not outlive its use);
//! - a fresh segment lies on it (its midpoint within `match_m` of one): the fresh one
//!   replaces it;
//! - the scan saw through it: a beam crossed it and returned more than `match_m` beyond.
//!
//! A beam with no return says nothing (it may have passed over the obstacle), so it never
//! removes a remembered segment. Pure: the caller passes the time.

use super::extractor::SegmentExtractor;
use super::frames::{BodyToWorld, ScanPose};
use super::types::{Scan, Segment};
use crate::config::{LidarConfig, PerceptionConfig};
use crate::geom::point_segment_distance;

/// What the planner is given each cycle: the scan's segments ([`SegmentExtractor`]) and the
/// recent ones it misses ([`SegmentMemory`]).
#[derive(Debug, Clone)]
pub struct Perception {
    extractor: SegmentExtractor,
    memory: SegmentMemory,
    mount_offset_m: [f64; 3],
}

impl Perception {
    /// Settings from `[perception]` and `[lidar]`.
    pub fn new(perception: &PerceptionConfig, lidar: &LidarConfig) -> Self {
        Self {
            extractor: SegmentExtractor::new(perception, lidar),
            // Within half DBSCAN's radius two returns are one surface (nearer ones merge).
            memory: SegmentMemory::new(perception.memory_s, 0.5 * perception.dbscan_eps_m),
            mount_offset_m: lidar.mount_offset_m,
        }
    }

    /// Forgets the remembered segments (a new session).
    pub fn clear(&mut self) {
        self.memory.clear();
    }

    /// The world-frame segments to plan with for `scan`, taken at `pose` at time `t_s`.
    pub fn segments(&mut self, scan: &Scan, pose: &ScanPose, t_s: f64) -> Vec<Segment> {
        let fresh = self.extractor.extract(scan, pose).to_vec();
        let o = BodyToWorld::new(pose, self.mount_offset_m).origin_ned_m();
        let mut out = Vec::with_capacity(fresh.len());
        let returns = self.extractor.points_ne_m();
        self.memory
            .update(t_s, &fresh, [o[0], o[1]], returns, &mut out);
        out
    }
}

/// One remembered segment and when it was last seen.
#[derive(Debug, Clone, Copy)]
struct Entry {
    segment: Segment,
    seen_s: f64,
    /// The cycle the segment was extracted in: with its cluster, the obstacle it belongs to.
    cycle: u64,
}

/// The memory's settings and contents.
#[derive(Debug, Clone)]
pub struct SegmentMemory {
    keep_s: f64,
    match_m: f64,
    entries: Vec<Entry>,
    cycle: u64,
    last_s: Option<f64>,
    /// (cycle, cluster) → output cluster id, rebuilt each update.
    ids: Vec<((u64, usize), usize)>,
}

impl SegmentMemory {
    /// Keeps segments `keep_s` after they were last seen (0: no memory); `match_m` is how
    /// close a fresh segment or a return beyond must be to count as the same surface.
    pub fn new(keep_s: f64, match_m: f64) -> Self {
        Self {
            keep_s,
            match_m,
            entries: Vec::new(),
            cycle: 0,
            last_s: None,
            ids: Vec::new(),
        }
    }

    /// Forgets everything (a new session, or time that went backwards).
    pub fn clear(&mut self) {
        self.entries.clear();
        self.last_s = None;
    }

    /// The segments to plan with at `t_s`: `fresh` (this scan's, cluster ids unchanged) and
    /// then the remembered ones not contradicted by this scan, each remembered obstacle
    /// under a cluster id of its own above the fresh ones (so the cost's same-obstacle rule
    /// still holds). `sensor_ne_m` is the scan's origin and `returns_ne_m` its valid returns
    /// in the world frame. Then `fresh` is remembered.
    pub fn update(
        &mut self,
        t_s: f64,
        fresh: &[Segment],
        sensor_ne_m: [f64; 2],
        returns_ne_m: &[[f64; 2]],
        out: &mut Vec<Segment>,
    ) {
        out.clear();
        out.extend_from_slice(fresh);
        if self.keep_s <= 0.0 || !t_s.is_finite() {
            return;
        }
        if self.last_s.is_some_and(|t| t_s < t) {
            self.clear();
        }
        self.last_s = Some(t_s);
        let (keep_s, match_m) = (self.keep_s, self.match_m);
        self.entries.retain(|e| {
            let s = &e.segment;
            let mid = [
                0.5 * (s.start_m[0] + s.end_m[0]),
                0.5 * (s.start_m[1] + s.end_m[1]),
            ];
            t_s - e.seen_s <= keep_s
                && !fresh
                    .iter()
                    .any(|f| point_segment_distance(mid, f.start_m, f.end_m) <= match_m)
                && !seen_through(s, sensor_ne_m, returns_ne_m, match_m)
        });
        let base = fresh.iter().map(|s| s.cluster + 1).max().unwrap_or(0);
        self.ids.clear();
        for e in &self.entries {
            let key = (e.cycle, e.segment.cluster);
            let id = match self.ids.iter().find(|(k, _)| *k == key) {
                Some(&(_, id)) => id,
                None => {
                    let id = base + self.ids.len();
                    self.ids.push((key, id));
                    id
                }
            };
            out.push(Segment {
                cluster: id,
                ..e.segment
            });
        }
        self.cycle += 1;
        let cycle = self.cycle;
        self.entries.extend(fresh.iter().map(|&segment| Entry {
            segment,
            seen_s: t_s,
            cycle,
        }));
    }
}

/// Whether a beam from `sensor` to one of `returns` crosses `s` and ends more than
/// `beyond_m` past the crossing: the scan saw free space where `s` was.
fn seen_through(s: &Segment, sensor: [f64; 2], returns: &[[f64; 2]], beyond_m: f64) -> bool {
    returns.iter().any(|&p| {
        let beam = [p[0] - sensor[0], p[1] - sensor[1]];
        let len = beam[0].hypot(beam[1]);
        match crossing(sensor, beam, s.start_m, s.end_m) {
            Some(t) => (1.0 - t) * len > beyond_m,
            None => false,
        }
    })
}

/// Where the ray `o + t·d` (t ∈ [0, 1]) crosses the segment a–b strictly inside both: t.
fn crossing(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    if den.abs() < 1e-12 {
        return None;
    }
    let w = [a[0] - o[0], a[1] - o[1]];
    let t = (w[0] * e[1] - w[1] * e[0]) / den;
    let u = (w[0] * d[1] - w[1] * d[0]) / den;
    (t > 0.0 && t < 1.0 && u > 0.0 && u < 1.0).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(a: [f64; 2], b: [f64; 2], cluster: usize) -> Segment {
        Segment {
            start_m: a,
            end_m: b,
            cluster,
        }
    }

    /// A pillar's face 1 m north of the sensor at the origin, 0.2 m wide.
    fn face() -> Segment {
        seg([1.0, -0.1], [1.0, 0.1], 0)
    }

    #[test]
    fn a_segment_missing_from_a_scan_is_kept_for_keep_s_then_forgotten() {
        let mut m = SegmentMemory::new(0.3, 0.1);
        let mut out = Vec::new();
        m.update(0.0, &[face()], [0.0, 0.0], &[], &mut out);
        assert_eq!(out.len(), 1);
        // GIVEN scans that show nothing at all (beams passed over the pillar)
        for t in [0.1, 0.2, 0.3] {
            m.update(t, &[], [0.0, 0.0], &[], &mut out);
            // THEN the face is still planned with, under a cluster id of its own
            assert_eq!(out.len(), 1, "at {t} s");
            assert_eq!(out[0].start_m, face().start_m);
        }
        // AND once it is older than keep_s it is gone
        m.update(0.31, &[], [0.0, 0.0], &[], &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn a_fresh_segment_on_the_same_surface_replaces_the_remembered_one() {
        let mut m = SegmentMemory::new(0.3, 0.1);
        let mut out = Vec::new();
        m.update(0.0, &[face()], [0.0, 0.0], &[], &mut out);
        // GIVEN the same face seen again 2 cm nearer (noise)
        let again = seg([0.98, -0.1], [0.98, 0.1], 0);
        m.update(0.1, &[again], [0.0, 0.0], &[], &mut out);
        // THEN only the fresh one is planned with
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].start_m, again.start_m);
    }

    #[test]
    fn a_scan_that_sees_through_a_remembered_segment_removes_it() {
        let mut m = SegmentMemory::new(0.3, 0.1);
        let mut out = Vec::new();
        m.update(0.0, &[face()], [0.0, 0.0], &[], &mut out);
        // GIVEN a return 2 m north straight through the face (the face was a phantom)
        m.update(0.1, &[], [0.0, 0.0], &[[2.0, 0.0]], &mut out);
        assert!(out.is_empty(), "{out:?}");
        // AND a return just behind the face (within match_m) does not remove it
        let mut m = SegmentMemory::new(0.3, 0.1);
        m.update(0.0, &[face()], [0.0, 0.0], &[], &mut out);
        m.update(0.1, &[], [0.0, 0.0], &[[1.05, 0.0]], &mut out);
        assert_eq!(out.len(), 1);
        // AND a return beside it, its beam passing by the face, does not either
        m.update(0.2, &[], [0.0, 0.0], &[[2.0, 1.0]], &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn remembered_obstacles_get_cluster_ids_apart_from_fresh_ones() {
        let mut m = SegmentMemory::new(0.3, 0.1);
        let mut out = Vec::new();
        // GIVEN two faces of one pillar (cluster 0) and another pillar (cluster 1)
        let a = face();
        let b = seg([1.0, 0.1], [1.2, 0.1], 0);
        let c = seg([3.0, 2.0], [3.0, 2.2], 1);
        m.update(0.0, &[a, b, c], [0.0, 0.0], &[], &mut out);
        // WHEN the next scan shows only a new obstacle, as cluster 0
        let d = seg([-2.0, 0.0], [-2.0, 0.3], 0);
        m.update(0.1, &[d], [0.0, 0.0], &[], &mut out);
        // THEN the fresh one keeps id 0, the remembered pillar's faces share one id, the
        // other pillar another, both above the fresh ids
        assert_eq!(out.len(), 4);
        assert_eq!(out[0].cluster, 0);
        assert_eq!(out[1].cluster, out[2].cluster);
        assert_ne!(out[1].cluster, out[3].cluster);
        assert!(out[1..].iter().all(|s| s.cluster >= 1));
    }

    #[test]
    fn zero_keep_time_or_time_going_back_keeps_nothing_old() {
        let mut out = Vec::new();
        let mut off = SegmentMemory::new(0.0, 0.1);
        off.update(0.0, &[face()], [0.0, 0.0], &[], &mut out);
        off.update(0.1, &[], [0.0, 0.0], &[], &mut out);
        assert!(out.is_empty());
        let mut m = SegmentMemory::new(0.3, 0.1);
        m.update(5.0, &[face()], [0.0, 0.0], &[], &mut out);
        m.update(1.0, &[], [0.0, 0.0], &[], &mut out);
        assert!(out.is_empty(), "a replay that seeks back starts afresh");
    }
}
