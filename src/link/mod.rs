//! The link to the autopilot (DESIGN.md §9): setpoint shaping, the MAVLink glue, frames, the
//! telemetry estimate and the offboard state machine (all pure, time as an argument), the
//! UDP transport, and a simulated PX4-like autopilot for `sitl` and the tests.

pub mod autopilot_sim;
pub mod codec;
pub mod frames;
pub mod offboard;
pub mod setpoint;
pub mod telemetry;
pub mod udp;

pub use offboard::{HoldReason, LinkEvent, Offboard, Phase};
pub use setpoint::Setpoint;
