//! The link to the autopilot: setpoint shaping (pure). The MAVLink transport arrives with the
//! PX4 issue.

pub mod setpoint;

pub use setpoint::Setpoint;
