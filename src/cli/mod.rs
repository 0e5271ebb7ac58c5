//! Bodies of the `morphoplan` subcommands; `main.rs` only parses and dispatches.

pub mod lidar_dump;
