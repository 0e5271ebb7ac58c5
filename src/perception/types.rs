//! The data perception consumes and produces.

use serde::{Deserialize, Serialize};

/// One LiDAR revolution in the body frame (docs/ARCHITECTURE.md §3).
///
/// Bearing `angles_rad[i]` is measured from the vehicle nose, positive clockwise seen from
/// above (RPLIDAR's convention), after the mount yaw and flip of `[lidar]` are applied by the
/// source. A range that is NaN, infinite, zero or outside the sensor limits is an invalid
/// return, not an error.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Scan {
    /// Time of the revolution (monotonic, s).
    pub stamp_s: f64,
    /// Bearing of each return, rad (body frame, clockwise from the nose).
    pub angles_rad: Vec<f64>,
    /// Range of each return, m.
    pub ranges_m: Vec<f64>,
    /// Per-return quality as the device reports it, where it does.
    pub quality: Option<Vec<u8>>,
}

/// An obstacle line segment in the world frame (north, east), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// One end, m.
    pub start_m: [f64; 2],
    /// The other end, m.
    pub end_m: [f64; 2],
    /// The DBSCAN cluster the segment was fitted to: one obstacle never forms a passage with
    /// itself (Algorithm 2's same-cluster exemption).
    pub cluster: usize,
}
