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
    /// Solve one planning problem (JSON) and print the plan as JSON. Each repeat starts cold:
    /// every state = the given state, every input = hover.
    Plan {
        /// The problem: {"state": {...}, "segments": [...], "reference": {"waypoints_m": [...]}}.
        problem: PathBuf,
        /// Config file (default: the built-in defaults, as config/default.toml).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Solve the same problem N times and report the timing spread.
        #[arg(long, default_value_t = 1)]
        repeat: usize,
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

/// Prints a result to stdout; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

fn load_config(path: Option<&PathBuf>) -> Result<Config> {
    Ok(match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    })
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
            emit(&format!("{}: ok\n{}", file.display(), cfg.summary()))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Plan {
            problem,
            config,
            repeat,
        } => {
            let cfg = load_config(config.as_ref())?;
            emit(&cli::plan::run(&problem, &cfg, repeat)?)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Segments { scan, pose, config } => {
            emit(&cli::segments::run(
                &scan,
                pose.as_deref(),
                config.as_deref(),
            )?)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
