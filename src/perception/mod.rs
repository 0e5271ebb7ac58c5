//! LiDAR scan → obstacle line segments (Algorithm 1, docs/ARCHITECTURE.md §4).
//!
//! [`SegmentExtractor::extract`] runs the pipeline: drop invalid returns ([`filter`]), place
//! the returns in the world ([`frames`]), smooth close ranges ([`smooth`]), DBSCAN ([`cluster`]), break points, TLS fits and
//! merging ([`segments`], [`fit`]), then keep the nearest segments. Pure: no I/O, no clock;
//! only [`scan_csv`] reads files.

pub mod cluster;
pub mod extractor;
pub mod filter;
pub mod fit;
pub mod frames;
pub mod memory;
pub mod moments;
pub mod scan_csv;
pub mod segments;
pub mod smooth;
mod types;

pub use extractor::SegmentExtractor;
pub use frames::{sensor_to_body_bearing_rad, BodyToWorld, ScanPose};
pub use memory::{Perception, SegmentMemory};
pub use scan_csv::{parse_scan_csv, parse_scans_csv, read_scan_csv, read_scans_csv, ScanCsvError};
pub use types::{Scan, Segment};
