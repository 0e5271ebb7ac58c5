//! morphoplan: an onboard real-time MPC flight planner for a morphing quadrotor.
//!
//! The numerical core (`model`, `perception`, `cost`, `reference`, `mpc`, `sim`) is pure,
//! synchronous Rust with no I/O and no clock reads: time is an argument (DESIGN.md §1).
#![forbid(unsafe_code)]

pub mod config;
pub mod lidar;
pub mod model;
pub mod perception;
pub mod record;
