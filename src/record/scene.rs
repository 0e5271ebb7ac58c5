//! The Foxglove views of one cycle's records: frames, the scan, segments, the plan and the
//! vehicle footprint (prop discs and arms, at the state and along the plan).

use super::cdr::LaserScanInfo;
use super::foxglove::{
    Color, CylinderPrimitive, FrameTransform, LaserScan, LinePrimitive, Pose, PosesInFrame,
    Quaternion, SceneEntity, SceneUpdate, Time, Vector3, LINE_LIST,
};
use super::types::{PlanRecord, SegmentsRecord, StateRecord};
use crate::model::footprint::Footprint;
use crate::model::VehicleParams;
use crate::perception::Scan;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Frame names (see [`super::foxglove`]).
pub mod frame {
    /// The z-up display root: x east, y north, z up.
    pub const MAP: &str = "map";
    /// The world frame: x north, y east, z down.
    pub const NED: &str = "ned";
    /// The vehicle's configuration frame (FRD), at the state.
    pub const BODY: &str = "body";
    /// The sensor, ROS convention: x forward, y left, z up.
    pub const LIDAR: &str = "lidar";
}

/// Every n-th plan node gets a footprint (N = 25 → nodes 0, 5, …, 25).
const PLAN_FOOTPRINT_EVERY: usize = 5;
/// Height of a prop disc, m.
const DISC_HEIGHT_M: f64 = 0.02;

const SEGMENT: Color = rgba(1.0, 0.45, 0.0, 1.0);
const PROPS: Color = rgba(0.14, 0.35, 0.85, 0.7);
const PLAN_PROPS: Color = rgba(0.55, 0.55, 0.6, 0.3);
const ARMS: Color = rgba(0.15, 0.15, 0.15, 1.0);

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn transform(t_s: f64, parent: &str, child: &str, p: [f64; 3], q: Quaternion) -> FrameTransform {
    FrameTransform {
        timestamp: Time::from_s(t_s),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: p.into(),
        rotation: q,
    }
}

/// map (ENU) → ned: swap x and y and negate z, the half turn about (1, 1, 0)/√2.
pub fn map_to_ned(t_s: f64) -> FrameTransform {
    let q = Quaternion::about([FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0], PI);
    transform(t_s, frame::MAP, frame::NED, [0.0; 3], q)
}

/// ned → body at the recorded state (position, ZYX Euler attitude).
pub fn ned_to_body(s: &StateRecord) -> FrameTransform {
    let [r, p, y] = s.euler_rad;
    let q = Quaternion::from_euler(r, p, y);
    transform(s.t_s, frame::NED, frame::BODY, s.position_ned_m, q)
}

/// body (FRD) → lidar (REP 103: x forward, y left, z up) at the mount offset: the half turn
/// about x. The recorded scans carry body-frame bearings (mount yaw and flip applied).
pub fn body_to_lidar(t_s: f64, mount_offset_m: [f64; 3]) -> FrameTransform {
    let q = Quaternion::about([1.0, 0.0, 0.0], PI);
    transform(t_s, frame::BODY, frame::LIDAR, mount_offset_m, q)
}

/// The scan as `foxglove.LaserScan` in `lidar`: clockwise body bearings negated and reversed
/// into counter-clockwise order, spread evenly from the first to the last (exact for the
/// simulator's even scans; the exact scan is `/morphoplan/scan`). Invalid returns (0, ∞,
/// outside the configured limits) are `null`.
pub fn laser_scan(scan: &Scan, info: &LaserScanInfo) -> LaserScan {
    let valid = |r: f64| r.is_finite() && r >= info.range_min_m && r <= info.range_max_m;
    let first = scan.angles_rad.last().map_or(0.0, |a| -a);
    let last = scan.angles_rad.first().map_or(0.0, |a| -a);
    LaserScan {
        timestamp: Time::from_s(scan.stamp_s),
        frame_id: frame::LIDAR.into(),
        pose: Pose::default(),
        start_angle: first,
        end_angle: last,
        ranges: scan
            .ranges_m
            .iter()
            .rev()
            .map(|r| valid(*r).then_some(*r))
            .collect(),
        intensities: scan
            .quality
            .as_deref()
            .map(|q| q.iter().rev().map(|v| f64::from(*v)).collect())
            .unwrap_or_default(),
    }
}

/// The segments as one line list in `ned` at the scan's altitude `z_m` (NED down, m).
pub fn segments(rec: &SegmentsRecord, z_m: f64) -> SceneUpdate {
    let mut e = SceneEntity::new(rec.t_s, frame::NED, "segments");
    let points = rec
        .segments
        .iter()
        .flat_map(|s| [s.start_m, s.end_m])
        .map(|p| Vector3::from([p[0], p[1], z_m]))
        .collect();
    e.lines.push(lines(points, 0.03, SEGMENT));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

fn lines(points: Vec<Vector3>, thickness_m: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind: LINE_LIST,
        pose: Pose::default(),
        thickness: thickness_m,
        scale_invariant: false,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// Adds footprints (prop discs and arm bars at height `z_m`) to `e`.
fn add_footprints(e: &mut SceneEntity, fps: &[(Footprint, f64)], discs: Color) {
    let mut arm_points = Vec::new();
    for (fp, z) in fps {
        let d = 2.0 * fp.prop_radius_m;
        for r in fp.rotors_m {
            e.cylinders.push(CylinderPrimitive {
                pose: Pose {
                    position: [r[0], r[1], *z].into(),
                    orientation: Quaternion::IDENTITY,
                },
                size: [d, d, DISC_HEIGHT_M].into(),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: discs,
            });
        }
        for [a, b] in fp.arms_m {
            arm_points.extend([[a[0], a[1], *z], [b[0], b[1], *z]].map(Vector3::from));
        }
    }
    e.lines.push(lines(arm_points, 0.015, ARMS));
}

/// The footprint at the recorded state.
pub fn footprint(prm: &VehicleParams, s: &StateRecord) -> SceneUpdate {
    let p = s.position_ned_m;
    let fp = Footprint::at(prm, [p[0], p[1]], s.euler_rad[2], s.joint_rad);
    let mut e = SceneEntity::new(s.t_s, frame::NED, "footprint");
    add_footprints(&mut e, &[(fp, p[2])], PROPS);
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// Footprints along the plan, every few nodes.
pub fn plan_footprints(prm: &VehicleParams, plan: &PlanRecord) -> SceneUpdate {
    let fps: Vec<(Footprint, f64)> = plan
        .position_ned_m
        .iter()
        .zip(plan.yaw_rad.iter().zip(&plan.joint_rad))
        .step_by(PLAN_FOOTPRINT_EVERY)
        .map(|(p, (yaw, alpha))| (Footprint::at(prm, [p[0], p[1]], *yaw, *alpha), p[2]))
        .collect();
    let mut e = SceneEntity::new(plan.t_s, frame::NED, "plan_footprint");
    add_footprints(&mut e, &fps, PLAN_PROPS);
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The plan's nodes as poses in `ned` (heading ψ about the down axis).
pub fn plan_poses(plan: &PlanRecord) -> PosesInFrame {
    PosesInFrame {
        timestamp: Time::from_s(plan.t_s),
        frame_id: frame::NED.into(),
        poses: plan
            .position_ned_m
            .iter()
            .zip(&plan.yaw_rad)
            .map(|(p, yaw)| Pose {
                position: (*p).into(),
                orientation: Quaternion::from_euler(0.0, 0.0, *yaw),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn map_frame_is_east_north_up() {
        // A point 1 m north, 2 m east, 3 m down in NED is x = 2 (east), y = 1, z = −3 in map.
        let q = map_to_ned(0.0).rotation;
        assert!(close(q.rotate([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]));
    }

    #[test]
    fn a_clockwise_bearing_lands_on_the_right_in_the_lidar_frame() {
        // A return at body bearing +90° (clockwise: to the right, FRD +y) is at
        // counter-clockwise angle −90° in `lidar`, i.e. lidar −y, which body_to_lidar maps
        // back to body +y.
        let scan = Scan {
            stamp_s: 0.0,
            angles_rad: vec![0.0, std::f64::consts::FRAC_PI_2],
            ranges_m: vec![1.0, 2.0],
            quality: None,
        };
        let info = LaserScanInfo {
            range_min_m: 0.02,
            range_max_m: 12.0,
            scan_time_s: 0.1,
        };
        let ls = laser_scan(&scan, &info);
        assert_eq!(ls.start_angle, -std::f64::consts::FRAC_PI_2);
        assert_eq!(ls.ranges, vec![Some(2.0), Some(1.0)]);
        let a = ls.start_angle;
        let p_lidar = [2.0 * a.cos(), 2.0 * a.sin(), 0.0];
        let q = body_to_lidar(0.0, [0.0; 3]).rotation;
        assert!(close(q.rotate(p_lidar), [0.0, 2.0, 0.0]));
    }

    #[test]
    fn invalid_returns_are_null() {
        let scan = Scan {
            stamp_s: 0.0,
            angles_rad: vec![0.0, 0.1, 0.2, 0.3],
            ranges_m: vec![0.0, f64::INFINITY, 20.0, 1.5],
            quality: None,
        };
        let info = LaserScanInfo {
            range_min_m: 0.02,
            range_max_m: 12.0,
            scan_time_s: 0.1,
        };
        let json = serde_json::to_string(&laser_scan(&scan, &info)).unwrap();
        assert!(json.contains(r#""ranges":[1.5,null,null,null]"#), "{json}");
    }
}
