//! Bodies of the subcommands; `main.rs` only parses and dispatches.

pub mod plan;
