//! Scenario worlds: the TOML format of `config/scenarios/README.md`, loaded into typed,
//! validated values. Positions are `[north, east]` m in the NED world frame; heights are m
//! above the ground (NED z = −altitude); angles in rad, NED yaw (0 = north, clockwise).

use super::world_raw::{self, RawObstacle, RawWorld};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One closed-loop test world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct World {
    /// Short name (the file's `name`), used in tables and file names.
    pub name: String,
    /// One line saying what the world tests.
    pub description: String,
    /// Simulated time limit, s.
    pub duration_s: f64,
    /// Where the vehicle hovers at t = 0.
    pub start: Start,
    /// Where it must get to.
    pub goal: Goal,
    /// The path the planner tracks.
    pub reference: Reference,
    /// What a correct planner achieves here.
    pub expect: Expect,
    /// The obstacles, true geometry (the LiDAR is ray-cast against them).
    pub obstacles: Vec<Obstacle>,
}

/// `[start]`: where the vehicle hovers at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// [north, east], m.
    pub position_m: [f64; 2],
    /// Above the ground, m.
    pub altitude_m: f64,
    /// NED yaw, rad.
    pub yaw_rad: f64,
}

/// `[goal]`: reached when the horizontal distance drops below `tolerance_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// [north, east], m.
    pub position_m: [f64; 2],
    /// Above the ground, m.
    pub altitude_m: f64,
    /// Horizontal distance, m; > 0.
    pub tolerance_m: f64,
}

/// `[reference]`: the waypoint path the planner tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// [north, east, altitude] m, flown in order; at least one.
    pub waypoints_m: Vec<[f64; 3]>,
}

/// `[expect]`: what a correct planner achieves here; every key optional.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Expect {
    /// Reaches the goal without collision within `duration_s`.
    pub reach_goal: Option<bool>,
    /// The joint angle exceeds 1.0 rad at some point.
    pub must_fold: Option<bool>,
    /// Bound on the mean horizontal distance to the reference path, m.
    pub max_mean_deviation_m: Option<f64>,
    /// Bound on the joint angle over the whole run, rad.
    pub max_joint_angle_rad: Option<f64>,
}

/// A vertical prism: a horizontal cross-section between two heights.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacle {
    /// Its horizontal cross-section.
    pub shape: Shape,
    /// [bottom, top] above the ground, m; bottom < top.
    pub height_m: [f64; 2],
    /// False for an "unknown obstacle" that a global planner's map would not contain.
    pub known: bool,
}

/// The horizontal cross-section of an obstacle, world (north, east) m.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Shape {
    /// Rectangle of `size_m` along its own x and y axes, rotated by `yaw_rad` (NED yaw).
    Box {
        /// Centre [north, east], m.
        center_m: [f64; 2],
        /// Side lengths along the box's own x and y, m.
        size_m: [f64; 2],
        /// Rotation of the box's x axis from north, rad (NED yaw).
        yaw_rad: f64,
    },
    /// Vertical cylinder (a pillar).
    Cylinder {
        /// Centre [north, east], m.
        center_m: [f64; 2],
        /// Radius, m.
        radius_m: f64,
    },
    /// Simple polygon (convex or not, either winding), each vertex once (not closed).
    Polygon {
        /// The vertices [north, east], m, in order around the outline.
        vertices_m: Vec<[f64; 2]>,
    },
}

/// Why a scenario file could not be used. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The message carries the OS error itself (it is not chained as a source, so callers that
    /// print the chain do not repeat it).
    #[error("{file}: cannot read: {error}")]
    Io {
        /// The scenario file.
        file: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// Malformed TOML, an unknown or missing key, or a wrong type; 1-based line and column.
    #[error("{file}:{line}:{col}: {key_prefix}{message}")]
    Parse {
        /// The scenario file.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        col: usize,
        /// The dotted key path followed by ": ", or empty when unknown.
        key_prefix: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A value out of range; `key` is a dotted path such as `obstacles[3].radius_m`.
    #[error("{file}: {key}: {message}")]
    Invalid {
        /// The scenario file.
        file: PathBuf,
        /// Dotted path of the bad value, e.g. `obstacles[3].radius_m`.
        key: String,
        /// What is allowed.
        message: String,
    },
}

impl World {
    /// The vehicle at the scenario's start: hovering at its position, altitude and yaw.
    pub fn start_state(&self) -> crate::model::State {
        let p = self.start.position_m;
        crate::model::hover_state([p[0], p[1], -self.start.altitude_m], self.start.yaw_rad)
    }

    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`WorldError`] naming the file and the line, key or obstacle index at fault.
    pub fn load(path: &Path) -> Result<Self, WorldError> {
        let text = std::fs::read_to_string(path).map_err(|error| WorldError::Io {
            file: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates scenario text; `file` is used only in error messages.
    ///
    /// # Errors
    /// As [`World::load`].
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, WorldError> {
        let raw: RawWorld = toml::from_str(text).map_err(|e| {
            let at = crate::config::check::locate(text, &e, world_raw::key_path_at);
            WorldError::Parse {
                file: file.to_path_buf(),
                line: at.line,
                col: at.col,
                key_prefix: at.key_prefix,
                message: at.message,
            }
        })?;
        raw.validate()
            .map_err(|(key, message)| WorldError::Invalid {
                file: file.to_path_buf(),
                key,
                message,
            })
    }

    /// The obstacles whose height range contains `altitude_m` (m above the ground).
    pub fn obstacles_at(&self, altitude_m: f64) -> impl Iterator<Item = &Obstacle> {
        self.obstacles
            .iter()
            .filter(move |o| o.spans_altitude(altitude_m))
    }

    /// Signed distance from the horizontal point `p_ne_m` to the nearest obstacle boundary
    /// at `altitude_m`, m: positive outside every obstacle, ≤ 0 inside one. `f64::INFINITY`
    /// when no obstacle spans that altitude.
    pub fn distance_to_obstacles(&self, p_ne_m: [f64; 2], altitude_m: f64) -> f64 {
        self.obstacles_at(altitude_m)
            .map(|o| o.signed_distance_m(p_ne_m))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance from the horizontal segment a–b to the nearest obstacle at `altitude_m`, m:
    /// positive when clear, ≤ 0 touching or overlapping (see [`Obstacle::segment_distance_m`]).
    /// `f64::INFINITY` when no obstacle spans that altitude.
    pub fn segment_distance(&self, a_ne_m: [f64; 2], b_ne_m: [f64; 2], altitude_m: f64) -> f64 {
        self.obstacles_at(altitude_m)
            .map(|o| o.segment_distance_m(a_ne_m, b_ne_m))
            .fold(f64::INFINITY, f64::min)
    }
}

impl Obstacle {
    /// Whether the prism spans `altitude_m` (bottom and top included).
    pub fn spans_altitude(&self, altitude_m: f64) -> bool {
        altitude_m >= self.height_m[0] && altitude_m <= self.height_m[1]
    }

    pub(super) fn from_raw(raw: RawObstacle, i: usize) -> Result<Self, (String, String)> {
        world_raw::obstacle_from_raw(raw, i)
    }
}
