//! Foxglove's well-known message schemas, JSON-encoded (schema encoding `jsonschema`, message
//! encoding `json`), as the Foxglove app reads them from an MCAP file or a live connection:
//! `foxglove.LaserScan`, `foxglove.FrameTransform`, `foxglove.PosesInFrame` and
//! `foxglove.SceneUpdate`. Field names and meanings follow Foxglove's published schema
//! reference; the JSON Schema texts that describe them are in `foxglove_schema`.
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
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds past `sec`, < 10⁹.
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

    /// The time in seconds.
    pub fn to_s(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nsec) * 1e-9
    }
}

/// A duration (`lifetime` of a scene entity; zero: until replaced).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, < 10⁹.
    pub nsec: u32,
}

/// A point or a vector in the message's frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Vector3 {
    /// x in the frame, m.
    pub x: f64,
    /// y in the frame, m.
    pub y: f64,
    /// z in the frame, m.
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
    /// Vector part, x.
    pub x: f64,
    /// Vector part, y.
    pub y: f64,
    /// Vector part, z.
    pub z: f64,
    /// Scalar part.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    /// No rotation.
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

/// A position and an orientation in the message's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose {
    /// Origin of the pose in the frame, m.
    pub position: Vector3,
    /// Rotation from the pose's axes to the frame's.
    pub orientation: Quaternion,
}

/// RGBA, each in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity (1: opaque).
    pub a: f64,
}

/// `foxglove.LaserScan`: ranges at equally spaced bearings from `start_angle` to `end_angle`,
/// counter-clockwise about the frame's z. An invalid return is `null` (a NaN range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Time of the scan.
    pub timestamp: Time,
    /// The frame the scan is in (`lidar`).
    pub frame_id: String,
    /// Origin and orientation of the scan in `frame_id` (identity: the frame's own).
    #[serde(default)]
    pub pose: Pose,
    /// Bearing of the first range, rad, counter-clockwise about z.
    pub start_angle: f64,
    /// Bearing of the last range, rad.
    pub end_angle: f64,
    /// One range per bearing, m; `None` (JSON `null`) for an invalid return.
    pub ranges: Vec<Option<f64>>,
    /// One intensity per range (the device's quality), or empty.
    #[serde(default)]
    pub intensities: Vec<f64>,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    /// Time the transform holds from.
    pub timestamp: Time,
    /// The frame the child is posed in.
    pub parent_frame_id: String,
    /// The frame being posed.
    pub child_frame_id: String,
    /// Origin of the child in the parent, m.
    pub translation: Vector3,
    /// Rotation from the child's axes to the parent's.
    pub rotation: Quaternion,
}

/// `foxglove.PosesInFrame`: a timestamped array of poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosesInFrame {
    /// Time of the poses.
    pub timestamp: Time,
    /// The frame the poses are in.
    pub frame_id: String,
    /// The poses, in order (the plan's nodes).
    pub poses: Vec<Pose>,
}

/// `foxglove.SceneUpdate`: entities to add or replace (same `id` replaces).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneUpdate {
    /// Entities to delete first (always empty here).
    pub deletions: Vec<Deletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.SceneEntityDeletion` (never sent: entities are replaced by id).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Deletion {
    /// Time of the deletion.
    pub timestamp: Time,
    /// 0: the entity with `id`, 1: all.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Id of the entity to delete (with `kind` 0).
    pub id: String,
}

/// Primitive kinds this crate never sends, serialized as empty arrays.
type None0 = [(); 0];

/// `foxglove.SceneEntity`: lines and cylinders in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    /// Time the entity is shown from.
    pub timestamp: Time,
    /// The frame its primitives are in.
    pub frame_id: String,
    /// Its id: an entity with the same id replaces it.
    pub id: String,
    /// How long it is shown; zero: until replaced.
    pub lifetime: Duration,
    /// Whether it moves with its frame afterwards (false: fixed where first drawn).
    pub frame_locked: bool,
    /// Free key–value annotations (none sent).
    pub metadata: Vec<KeyValuePair>,
    /// Arrows (never sent).
    pub arrows: None0,
    /// Cubes (never sent).
    pub cubes: None0,
    /// Spheres (never sent).
    pub spheres: None0,
    /// Cylinders: the prop discs.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines: segments and arms.
    pub lines: Vec<LinePrimitive>,
    /// Triangles (never sent).
    pub triangles: None0,
    /// Texts (never sent).
    pub texts: None0,
    /// Models (never sent).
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

/// One annotation of a scene entity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyValuePair {
    /// Its name.
    pub key: String,
    /// Its value.
    pub value: String,
}

/// `foxglove.CylinderPrimitive`: `size` is the bounding box (x, y diameters, z height).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    /// Centre and orientation of the cylinder.
    pub pose: Pose,
    /// Bounding box: x and y diameters, z height, m.
    pub size: Vector3,
    /// Bottom radius as a fraction of `size` (1: a cylinder).
    pub bottom_scale: f64,
    /// Top radius as a fraction of `size` (1: a cylinder).
    pub top_scale: f64,
    /// Fill colour.
    pub color: Color,
}

/// `foxglove.LinePrimitive`; `kind` 0 strip, 1 loop, 2 list (pairs of points).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    /// [`LINE_STRIP`], 1 (loop) or [`LINE_LIST`].
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin and orientation of the points.
    pub pose: Pose,
    /// World units (m) unless `scale_invariant` (then px).
    pub thickness: f64,
    /// Whether `thickness` is in pixels rather than metres.
    pub scale_invariant: bool,
    /// The points, in the pose's axes, m.
    pub points: Vec<Vector3>,
    /// Colour of the whole line, unless `colors` is given.
    pub color: Color,
    /// One colour per point, or empty for `color`.
    pub colors: Vec<Color>,
    /// Indices into `points` to draw, or empty for all in order.
    pub indices: Vec<u32>,
}

/// [`LinePrimitive::kind`]: one line through the points in order.
pub const LINE_STRIP: u8 = 0;
/// [`LinePrimitive::kind`]: pairs of points, each pair one line.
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
