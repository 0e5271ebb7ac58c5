//! LiDAR input: the RPLIDAR protocol, its device emulator, the serial transport and the
//! LiDAR sources every scan reader goes through.

pub mod emulator;
pub mod ld19;
pub mod ld19_serial;
pub mod rplidar;
pub mod serial;
pub mod source;
