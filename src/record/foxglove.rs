//! Foxglove's well-known message schemas, JSON-encoded (schema encoding `jsonschema`, message
//! encoding `json`), as the Foxglove app reads them from an MCAP file or a live connection:
//! `foxglove.LaserScan`, `foxglove.FrameTransform`, `foxglove.PosesInFrame` and
//! `foxglove.SceneUpdate`. Field names and meanings follow Foxglove's published schema
//! reference; the JSON Schema texts that describe them are in [`super::foxglove_schema`].
//!
//! Frames (docs/ARCHITECTURE.md §3): `map` is the z-up display root (x east, y north,
//! z up, as ROS's REP 103 map frame), `ned` the world frame (x north, y east, z down), `body`
//! the vehicle's configuration frame (FRD) and `lidar` the sensor in ROS convention (x
//! forward, y left, z up: bearings counter-clockwise), so the same scan is right in Foxglove
//! and in ROS tools.

use serde::{Deserialize, Serialize};

/// A time (`sec`, `nsec`) since the record's epoch (the monotonic start of the run).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    /// `t_s` in seconds, clamped to the representable range [0, 2³² s).
    pub fn from_s(t_s: f64) -> Self {
        let t = if t_s.is_finite() {
            t_s.clamp(0.0, f64::from(u32::MAX))
        } else {
            0.0
        };
        let sec = t.floor();
        let nsec = ((t - sec) * 1e9).round().min(999_999_999.0);
        Self {
            sec: sec as u32,
            nsec: nsec as u32,
        }
    }

    pub fn to_s(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nsec) * 1e-9
    }
}

/// A duration (`lifetime` of a scene entity; zero: until replaced).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Duration {
    pub sec: i32,
    pub nsec: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<[f64; 3]> for Vector3 {
    fn from(v: [f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// A unit quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// The rotation R = Rz(ψ)·Ry(θ)·Rx(φ) of the ZYX Euler angles roll φ, pitch θ, yaw ψ
    /// (rad): body → world for the model's attitude.
    pub fn from_euler(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Self {
        let (sr, cr) = (0.5 * roll_rad).sin_cos();
        let (sp, cp) = (0.5 * pitch_rad).sin_cos();
        let (sy, cy) = (0.5 * yaw_rad).sin_cos();
        Self {
            w: cr * cp * cy + sr * sp * sy,
            x: sr * cp * cy - cr * sp * sy,
            y: cr * sp * cy + sr * cp * sy,
            z: cr * cp * sy - sr * sp * cy,
        }
    }

    /// The rotation by `angle_rad` about the unit axis `axis`.
    pub fn about(axis: [f64; 3], angle_rad: f64) -> Self {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        Self {
            x: axis[0] * s,
            y: axis[1] * s,
            z: axis[2] * s,
            w: c,
        }
    }

    /// The Hamilton product `self · q`: the rotation `q` first, then `self`.
    pub fn then_after(self, q: Self) -> Self {
        let p = self;
        Self {
            w: p.w * q.w - p.x * q.x - p.y * q.y - p.z * q.z,
            x: p.w * q.x + p.x * q.w + p.y * q.z - p.z * q.y,
            y: p.w * q.y - p.x * q.z + p.y * q.w + p.z * q.x,
            z: p.w * q.z + p.x * q.y - p.y * q.x + p.z * q.w,
        }
    }

    /// `v` rotated by this quaternion.
    pub fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        let p = Self {
            x: v[0],
            y: v[1],
            z: v[2],
            w: 0.0,
        };
        let conj = Self {
            x: -self.x,
            y: -self.y,
            z: -self.z,
            w: self.w,
        };
        let r = self.then_after(p).then_after(conj);
        [r.x, r.y, r.z]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

/// RGBA, each in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

/// `foxglove.LaserScan`: ranges at equally spaced bearings from `start_angle` to `end_angle`,
/// counter-clockwise about the frame's z. An invalid return is `null` (a NaN range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    pub timestamp: Time,
    pub frame_id: String,
    #[serde(default)]
    pub pose: Pose,
    pub start_angle: f64,
    pub end_angle: f64,
    pub ranges: Vec<Option<f64>>,
    #[serde(default)]
    pub intensities: Vec<f64>,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `foxglove.PosesInFrame`: a timestamped array of poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosesInFrame {
    pub timestamp: Time,
    pub frame_id: String,
    pub poses: Vec<Pose>,
}

/// `foxglove.SceneUpdate`: entities to add or replace (same `id` replaces).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneUpdate {
    pub deletions: Vec<Deletion>,
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.SceneEntityDeletion` (never sent: entities are replaced by id).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Deletion {
    pub timestamp: Time,
    /// 0: the entity with `id`, 1: all.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

/// Primitive kinds this crate never sends, serialized as empty arrays.
type None0 = [(); 0];

/// `foxglove.SceneEntity`: lines and cylinders in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub arrows: None0,
    pub cubes: None0,
    pub spheres: None0,
    pub cylinders: Vec<CylinderPrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub triangles: None0,
    pub texts: None0,
    pub models: None0,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id` at `t_s`, shown until replaced.
    pub fn new(t_s: f64, frame_id: &str, id: &str) -> Self {
        Self {
            timestamp: Time::from_s(t_s),
            frame_id: frame_id.into(),
            id: id.into(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: [],
            cubes: [],
            spheres: [],
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

/// `foxglove.CylinderPrimitive`: `size` is the bounding box (x, y diameters, z height).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// `foxglove.LinePrimitive`; `kind` 0 strip, 1 loop, 2 list (pairs of points).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: u8,
    pub pose: Pose,
    /// World units (m) unless `scale_invariant` (then px).
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// Line kinds of [`LinePrimitive::kind`].
pub const LINE_STRIP: u8 = 0;
pub const LINE_LIST: u8 = 2;

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn euler_quaternion_turns_the_nose_like_the_model() {
        // Yaw ψ = 90° turns the body x (nose) from north to east in NED.
        let q = Quaternion::from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(close(q.rotate([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        // Pitch θ = 90° (nose up) sends body x to −z (up in NED).
        let q = Quaternion::from_euler(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!(close(q.rotate([1.0, 0.0, 0.0]), [0.0, 0.0, -1.0]));
        // ZYX order: yaw after roll — roll 90° sends body y to +z (down), yaw leaves z.
        let q = Quaternion::from_euler(std::f64::consts::FRAC_PI_2, 0.0, 1.0);
        assert!(close(q.rotate([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]));
    }

    #[test]
    fn times_split_into_sec_and_nsec_and_clamp() {
        assert_eq!(
            Time::from_s(12.25),
            Time {
                sec: 12,
                nsec: 250_000_000
            }
        );
        assert_eq!(Time::from_s(-1.0), Time::default());
        assert_eq!(Time::from_s(f64::NAN), Time::default());
        assert_eq!(Time::from_s(3.999_999_999_9).sec, 3);
        assert!((Time::from_s(7.5).to_s() - 7.5).abs() < 1e-12);
    }

    #[test]
    fn scene_entities_serialize_every_primitive_array() {
        let e = SceneEntity::new(1.0, "ned", "x");
        let v = serde_json::to_value(&e).unwrap();
        for k in [
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
            "metadata",
        ] {
            assert_eq!(v[k], serde_json::json!([]), "{k}");
        }
        assert_eq!(v["lifetime"], serde_json::json!({"sec": 0, "nsec": 0}));
    }
}
