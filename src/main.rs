//! The `morphoplan` command line.

mod cli;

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
    /// Turn a scan file (CSV `angle_rad,range_m[,quality]`) into world-frame obstacle
    /// segments, printed as JSON.
    Segments {
        /// The scan file.
        scan: PathBuf,
        /// Vehicle pose `north,east,yaw` (m, m, rad); default 0,0,0.
        #[arg(long, allow_hyphen_values = true)]
        pose: Option<String>,
        /// Config file (default: the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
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
        Command::Segments { scan, pose, config } => {
            println!(
                "{}",
                cli::segments::run(&scan, pose.as_deref(), config.as_deref())?
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}
