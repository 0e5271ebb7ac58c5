//! morphoplan: an onboard real-time MPC flight planner for a morphing quadrotor.
//!
//! The numerical core (`model`, `perception`, `cost`, `reference`, `mpc`, `sim`) is pure,
//! synchronous Rust with no I/O and no clock reads: time is an argument (docs/ARCHITECTURE.md §1).
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Numerical kernels index several arrays with one subscript (state i, row r, stage k), as the
// equations do; iterator chains over zipped arrays would read worse.
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod cost;
pub mod daemon;
pub mod geom;
pub mod lidar;
pub mod link;
pub mod live;
pub mod model;
pub mod mpc;
pub mod perception;
pub mod pipeline;
pub mod plot;
pub mod record;
pub mod reference;
pub mod sim;
