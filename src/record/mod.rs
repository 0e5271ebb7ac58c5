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
    pub const LASER_SCAN: &str = "/scan";
    pub const SCAN: &str = "/morphoplan/scan";
    pub const STATE: &str = "/morphoplan/state";
    pub const SEGMENTS: &str = "/morphoplan/segments";
    pub const PLAN: &str = "/morphoplan/plan";
    pub const SETPOINT: &str = "/morphoplan/setpoint";
    pub const FOXGLOVE_SCAN: &str = "/foxglove/scan";
    pub const TF: &str = "/foxglove/tf";
    pub const SEGMENTS_SCENE: &str = "/foxglove/segments";
    pub const FOOTPRINT_SCENE: &str = "/foxglove/footprint";
    pub const PLAN_FOOTPRINT_SCENE: &str = "/foxglove/plan_footprint";
    pub const PLAN_POSES: &str = "/foxglove/plan";
}

/// Why a flight record could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("flight record I/O: {0}")]
    Io(#[source] std::io::Error),
    #[error("not an MCAP file (no magic)")]
    NotMcap,
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("cannot encode: {0}")]
    Encode(String),
    #[error("the record is already finished")]
    Finished,
    #[error("malformed MCAP record (opcode 0x{opcode:02x}): {what}")]
    Malformed { opcode: u8, what: String },
    #[error("{topic} message at log time {log_time_s:.3} s does not decode: {what}")]
    Message {
        topic: String,
        log_time_s: f64,
        what: String,
    },
    #[error("no LaserScan channel (sensor_msgs/msg/LaserScan in CDR, foxglove.LaserScan in JSON, or {}); channels found: {found}", topic::SCAN)]
    NoLaserScan { found: String },
}
