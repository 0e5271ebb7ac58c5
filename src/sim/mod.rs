//! The closed-loop simulator's world side: scenario worlds, their geometry, a ray-cast 2D
//! LiDAR and a seeded random source (DESIGN.md §10). Pure: no clock, no tokio; only
//! [`World::load`] reads a file.

pub mod geometry;
pub mod lidar;
pub mod raycast;
pub mod rng;
pub mod world;
mod world_raw;

pub use lidar::LidarSim;
pub use raycast::Ray;
pub use rng::Rng;
pub use world::{Expect, Goal, Obstacle, Reference, Shape, Start, World, WorldError};
