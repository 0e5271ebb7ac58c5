//! Flight records: one MCAP file per run (docs/ARCHITECTURE.md §6), written by the daemon and
//! the simulator on the `mcap` crate, read by `replay` and the `replay:` LiDAR source.
//!
//! Exact-replay channels: `/morphoplan/scan` (the revolution as the planner saw it: body
//! bearings, clockwise, from the sensor origin; `morphoplan_msgs/msg/Scan`, CDR) and the JSON
//! channels `/morphoplan/state`, `/morphoplan/segments`, `/morphoplan/plan`,
//! `/morphoplan/setpoint`. Viewer channels in Foxglove's well-known schemas (JSON):
//! `/foxglove/scan` (`foxglove.LaserScan`), `/foxglove/tf` (`foxglove.FrameTransform`),
//! `/foxglove/segments`, `/foxglove/footprint`, `/foxglove/plan_footprint`
//! (`foxglove.SceneUpdate`) and `/foxglove/plan` (`foxglove.PosesInFrame`); and `/scan`
//! (`sensor_msgs/msg/LaserScan`, CDR) for ROS tools. The config is the `config` Metadata
//! record (key `toml`), the reference path the `reference` one (key `waypoints_m`, JSON).
//! Log time is the monotonic receive time.

mod cdr;
mod channels;
mod convert;
mod flight_log;
pub mod foxglove;
mod foxglove_schema;
mod reader;
mod recorder;
pub mod replay;
mod scene;
mod types;

pub use cdr::{decode_laser_scan, encode_laser_scan, LaserScanInfo, LASER_SCAN_SCHEMA};
pub use channels::{Channel, ChannelDef, CycleEncoder, Message};
pub use convert::{status_name, REFERENCE_METADATA, WAYPOINTS_KEY};
pub use flight_log::{read_scans, FlightLog, LoggedCycle};
pub use reader::{ChannelInfo, Record, RecordReader};
pub use recorder::{Recorder, RecorderOptions};
pub use scene::frame;
pub use types::{PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};

/// Topic names.
pub mod topic {
    /// The scan as `sensor_msgs/msg/LaserScan` (CDR), for ROS tools.
    pub const LASER_SCAN: &str = "/scan";
    /// The exact-replay scan: the revolution as the planner saw it (CDR).
    pub const SCAN: &str = "/morphoplan/scan";
    /// The vehicle state the cycle planned from (JSON).
    pub const STATE: &str = "/morphoplan/state";
    /// The obstacle segments perception extracted (JSON).
    pub const SEGMENTS: &str = "/morphoplan/segments";
    /// The plan, when the planner accepted the input (JSON).
    pub const PLAN: &str = "/morphoplan/plan";
    /// The setpoint sent at the cycle's time (JSON).
    pub const SETPOINT: &str = "/morphoplan/setpoint";
    /// The scan as `foxglove.LaserScan`, in the `lidar` frame.
    pub const FOXGLOVE_SCAN: &str = "/foxglove/scan";
    /// The frame chain `map` → `ned` → `body` → `lidar` (`foxglove.FrameTransform`).
    pub const TF: &str = "/foxglove/tf";
    /// The segments as lines (`foxglove.SceneUpdate`).
    pub const SEGMENTS_SCENE: &str = "/foxglove/segments";
    /// The prop discs and arms at the state (`foxglove.SceneUpdate`).
    pub const FOOTPRINT_SCENE: &str = "/foxglove/footprint";
    /// The prop discs and arms along the plan (`foxglove.SceneUpdate`).
    pub const PLAN_FOOTPRINT_SCENE: &str = "/foxglove/plan_footprint";
    /// The plan's poses (`foxglove.PosesInFrame`).
    pub const PLAN_POSES: &str = "/foxglove/plan";
}

/// Why a flight record could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Reading or writing the file failed.
    #[error("flight record I/O: {0}")]
    Io(#[source] std::io::Error),
    /// The file does not start with the MCAP magic bytes.
    #[error("not an MCAP file (no magic)")]
    NotMcap,
    /// The `mcap` crate refused the file or a record.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message or the config could not be serialized.
    #[error("cannot encode: {0}")]
    Encode(String),
    /// A write or a second finish after the record was finished.
    #[error("the record is already finished")]
    Finished,
    /// A record whose fields do not parse.
    #[error("malformed MCAP record (opcode 0x{opcode:02x}): {what}")]
    Malformed {
        /// The record's opcode.
        opcode: u8,
        /// What is wrong with it.
        what: String,
    },
    /// A message on one of our channels that does not decode.
    #[error("{topic} message at log time {log_time_s:.3} s does not decode: {what}")]
    Message {
        /// The message's channel.
        topic: String,
        /// Its log time, s.
        log_time_s: f64,
        /// Why it does not decode.
        what: String,
    },
    /// The file has no channel a scan can be read from.
    #[error("no LaserScan channel (sensor_msgs/msg/LaserScan in CDR, foxglove.LaserScan in JSON, or {}); channels found: {found}", topic::SCAN)]
    NoLaserScan {
        /// The channels the file has, as `topic [schema, encoding]`, or `none`.
        found: String,
    },
}
