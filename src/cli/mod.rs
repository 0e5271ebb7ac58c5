//! The bodies of the CLI's subcommands; `main.rs` only parses arguments and dispatches.

pub mod check_config;
pub mod costmap;
pub mod lidar_dump;
pub mod plan;
pub mod replay;
pub mod run;
pub mod segments;
pub mod sim;
pub mod sim_picture;
pub mod sim_record;
pub mod sitl;
pub mod sweep;
pub mod sweep_csv;
pub mod sweep_plan;
