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
    /// Print LiDAR revolutions as CSV: revolution,angle_rad,range_m,quality (sensor frame,
    /// radians, clockwise; valid returns only).
    LidarDump {
        /// rplidar:/dev/ttyUSB0[:baud], rplidar-capture:FILE, replay:LOG.mcap or csv:SCAN.csv.
        #[arg(long)]
        lidar: String,
        /// Stop after this many revolutions (default: all of a file, forever for a device).
        #[arg(long)]
        revolutions: Option<usize>,
        /// Config file for [lidar] (baud, scan mode, rate); default: built-in defaults.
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
        Command::LidarDump {
            lidar,
            revolutions,
            config,
        } => {
            cli::lidar_dump::run(
                &lidar,
                revolutions,
                config.as_deref(),
                &mut std::io::stdout().lock(),
            )?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
