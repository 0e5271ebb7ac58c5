//! The link to the autopilot: setpoint shaping, the MAVLink glue, frames, the telemetry
//! estimate and the offboard state machine (all pure, time as an argument), and the std UDP
//! transport of `sitl` and the tests. The simulated autopilot is [`crate::sim::autopilot`].

pub mod codec;
pub mod frames;
pub mod offboard;
pub mod setpoint;
pub mod telemetry;
pub mod udp;

pub use offboard::{HoldReason, LinkEvent, Offboard, Phase};
pub use setpoint::Setpoint;
