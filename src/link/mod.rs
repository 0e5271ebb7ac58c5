//! The link to the autopilot: setpoint shaping, the MAVLink glue, frames, the telemetry
//! estimate, the offboard state machine, endpoint strings, peer discipline and the serial
//! stream decoder (all pure, time as an argument), and the std UDP transport of `sitl` and
//! the tests. The simulated autopilot is in `sim::autopilot`; the daemon's tokio transport in
//! `daemon::transport`.

pub mod brake;
pub mod codec;
pub mod endpoint;
pub mod frames;
pub mod guard;
pub mod offboard;
pub mod peer;
pub mod setpoint;
pub mod stream;
pub mod telemetry;
pub mod udp;

pub use brake::Brake;
pub use endpoint::Endpoint;
pub use guard::SetpointGuard;
pub use offboard::{HoldReason, LinkEvent, Offboard, Phase};
pub use setpoint::Setpoint;
