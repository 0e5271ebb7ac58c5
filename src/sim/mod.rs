//! The closed-loop simulator (DESIGN.md §10).

pub mod follower;
pub mod plant;
