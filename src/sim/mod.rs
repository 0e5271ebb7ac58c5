//! The closed-loop simulator: scenario worlds, their geometry, a ray-cast 2D
//! LiDAR, a seeded random source, the plant and its low-level follower, and a simulated
//! PX4-like autopilot around them that speaks MAVLink. Pure: no clock, no tokio; only
//! [`World::load`] reads a file.

pub mod autopilot;
pub mod follower;
pub mod forest;
pub mod geometry;
pub mod lidar;
pub mod metrics;
pub mod plant;
pub mod raycast;
pub mod rng;
pub mod runner;
pub mod world;
mod world_raw;

pub use lidar::LidarSim;
pub use raycast::Ray;
pub use rng::Rng;
pub use world::{Expect, Goal, Obstacle, Reference, Shape, Start, World, WorldError};
