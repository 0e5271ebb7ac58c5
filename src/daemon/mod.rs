//! The daemon's shells: the companion's link side shared by `run` and the in-process `sitl`
//! ([`companion`]); `run` on a tokio runtime ([`shell`], [`transport`], with the planner, the
//! LiDAR and the recorder on their own threads); the in-process `sitl` in lock step on
//! simulated time ([`sitl`]); and `sitl --mavlink`, the simulated vehicle served in real time
//! the way PX4 SITL serves a companion ([`px4_sitl`]); the live view's Foxglove WebSocket
//! server ([`live`]). This is the only tokio code.

pub mod companion;
pub mod lidar_feed;
pub mod live;
mod live_client;
pub mod planner;
pub mod px4_sitl;
pub mod recorder;
pub mod shell;
pub mod sitl;
pub mod status;
pub mod transport;
