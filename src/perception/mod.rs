//! LiDAR scan → obstacle line segments (Algorithm 1, DESIGN.md §5).

mod types;

pub use types::{Scan, Segment};
