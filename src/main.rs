//! The `morphoplan` command line.

use anyhow::Result;
use clap::{Parser, Subcommand};
use morphoplan::config::Config;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "morphoplan",
    version,
    about = "Onboard MPC flight planner for a morphing quadrotor"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a config file and print a summary of it.
    CheckConfig {
        /// The TOML file (see config/default.toml).
        file: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::CheckConfig { file } => {
            let cfg = Config::load(&file)?;
            println!("{}: ok\n{}", file.display(), cfg.summary());
            Ok(ExitCode::SUCCESS)
        }
    }
}
