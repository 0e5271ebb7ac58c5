//! Flight records: one MCAP file per run (DESIGN.md §2), written by the daemon and the
//! simulator, read by `replay` and the `replay:` LiDAR source.
//!
//! Channels: `/scan` (`sensor_msgs/msg/LaserScan`, CDR, for Foxglove and rosbag2),
//! `/morphoplan/scan` (the exact revolution, `morphoplan_msgs/msg/Scan`, CDR, for replay),
//! and JSON channels `/morphoplan/state`, `/morphoplan/segments`, `/morphoplan/plan`,
//! `/morphoplan/setpoint`; the config is the `config` Metadata record (key `toml`), the reference path the `reference`
//! one (key `waypoints_m`, JSON). Log time
//! is the monotonic receive time.

mod cdr;
mod convert;
mod flight_log;
pub mod mcap;
mod reader;
mod recorder;
pub mod replay;
mod types;

pub use cdr::{decode_laser_scan, encode_laser_scan, LaserScanInfo};
pub use convert::{status_name, REFERENCE_METADATA, WAYPOINTS_KEY};
pub use flight_log::{FlightLog, LoggedCycle};
pub use reader::{Record, RecordReader};
pub use recorder::Recorder;
pub use types::{PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};

/// Topic names.
pub mod topic {
    pub const LASER_SCAN: &str = "/scan";
    pub const SCAN: &str = "/morphoplan/scan";
    pub const STATE: &str = "/morphoplan/state";
    pub const SEGMENTS: &str = "/morphoplan/segments";
    pub const PLAN: &str = "/morphoplan/plan";
    pub const SETPOINT: &str = "/morphoplan/setpoint";
}

/// Why a flight record could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("flight record I/O: {0}")]
    Io(#[source] std::io::Error),
    #[error("not an MCAP file (no magic)")]
    NotMcap,
    #[error("malformed record at byte {offset}: {what}")]
    Malformed { offset: usize, what: String },
}
