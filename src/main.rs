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
    /// Fly a scenario in the closed-loop simulator (default: the bundled narrow_window).
    /// Exit 0 when the scenario's [expect] is met, 1 when not, 2 on bad input.
    Sim {
        /// The scenario file (config/scenarios/*.toml); omit for the bundled narrow_window.
        scenario: Option<PathBuf>,
        /// Fly every scenario of this folder and print a table.
        #[arg(long, conflicts_with = "scenario")]
        all: Option<PathBuf>,
        /// Config file (default: the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The standard repulsive cost (no cost reduction factor), for the ablation.
        #[arg(long)]
        no_crf: bool,
        /// Seed of the simulator's noise, dropouts and gusts.
        #[arg(long)]
        seed: Option<u64>,
        /// Write the metrics as JSON to this file, or `-` for stdout.
        #[arg(long)]
        json: Option<String>,
        /// Draw the flight figure to this file, PNG or SVG by its extension: the top view
        /// (obstacles, reference, flown path, swept footprint, first contact) and joint angle,
        /// clearance, speed and solve time over time.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Pace the simulation to wall-clock time.
        #[arg(long)]
        realtime: bool,
        /// With --all: fly on this many threads (default 1, so solve times are those of one
        /// flight at a time).
        #[arg(long, requires = "all", default_value_t = 1)]
        jobs: usize,
        /// Write a flight record (MCAP: scans, states, segments, plans, setpoints, config and
        /// reference path) for `replay`. One scenario only: rejected with --all. A write error
        /// is reported at once, recording stops, the flight finishes, and the exit is 2.
        #[arg(long, conflicts_with = "all")]
        record: Option<PathBuf>,
        /// Serve the flight live to Foxglove on ADDR:PORT (e.g. 127.0.0.1:8765; port 0 picks
        /// one): the record's channels and a status channel over the Foxglove WebSocket
        /// protocol. Needs --realtime.
        #[arg(
            long,
            value_name = "ADDR:PORT",
            requires = "realtime",
            conflicts_with = "all"
        )]
        foxglove: Option<String>,
    },
    /// The onboard daemon: LiDAR → segments → MPC at 10 Hz → setpoints to PX4 over MAVLink.
    /// By default it never changes the autopilot's mode or arms: it streams setpoints that
    /// follow the vehicle until the pilot engages OFFBOARD (opt in with link.request_offboard
    /// and link.arm). Ctrl-C, SIGTERM or --duration end it (a hold mode is asked for only
    /// while the daemon holds OFFBOARD); a second Ctrl-C exits at once. Exit 0 on a clean
    /// stop, 1 after a fault, 2 on bad input.
    Run {
        /// rplidar:/dev/ttyUSB0[:baud], ld19:/dev/ttyUSB0[:baud], rplidar-capture:FILE,
        /// replay:LOG.mcap or csv:SCAN.csv (files play at lidar.rate_hz).
        #[arg(long)]
        lidar: String,
        /// udpin:HOST:PORT (listen: PX4 SITL's onboard link sends to 14540), udpout:HOST:PORT
        /// (send there) or serial:/dev/ttyX:BAUD (a TELEM port, e.g. serial:/dev/ttyS1:921600).
        #[arg(long, default_value = "udpin:0.0.0.0:14540")]
        mavlink: String,
        /// Config file (default: the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// A scenario file whose [reference] waypoints (local NED origin of the autopilot,
        /// altitude up) are flown; without it the vehicle holds where it first is.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Write a flight record (MCAP), as `sim --record`.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Serve the flight live to Foxglove on ADDR:PORT (e.g. 0.0.0.0:8765 for the ground
        /// station's network): the record's channels and the link status over the Foxglove
        /// WebSocket protocol.
        #[arg(long, value_name = "ADDR:PORT")]
        foxglove: Option<String>,
    },
    /// The daemon against a simulated PX4-like autopilot over loopback UDP (MAVLink), with the
    /// scenario's ray-cast LiDAR from the autopilot's pose, on simulated time (in one process,
    /// with link.request_offboard and link.arm on). With --mavlink and --lidar-pty it instead
    /// serves the simulated vehicle in real time to a `morphoplan run` in another process, as
    /// PX4 SITL does: MAVLink from the autopilot (starting landed, disarmed, POSCTL) and the
    /// ray-cast LiDAR as an RPLIDAR on a pty; SIGTERM or Ctrl-C prints the flight summary.
    /// Summary as `sim` plus the link's figures; exit 0/1/2 as `sim`.
    Sitl {
        /// The scenario file; omit for the bundled narrow_window.
        scenario: Option<PathBuf>,
        /// Config file (default: the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Seed of the simulator's noise and dropouts.
        #[arg(long)]
        seed: Option<u64>,
        /// Write metrics and link figures as JSON to this file, or `-` for stdout.
        #[arg(long)]
        json: Option<String>,
        /// Pace the simulation to wall-clock time.
        #[arg(long)]
        realtime: bool,
        /// Write a flight record (MCAP).
        #[arg(long, conflicts_with = "mavlink")]
        record: Option<PathBuf>,
        /// Serve the flight live to Foxglove on ADDR:PORT, as `sim --foxglove`. Needs
        /// --realtime (in a served run, give it to the `run` instead).
        #[arg(
            long,
            value_name = "ADDR:PORT",
            requires = "realtime",
            conflicts_with = "mavlink"
        )]
        foxglove: Option<String>,
        /// Serve the vehicle to a companion process: udpout:HOST:PORT (e.g.
        /// udpout:127.0.0.1:14540, where `run` listens) or udpin:HOST:PORT.
        #[arg(long, requires = "lidar_pty")]
        mavlink: Option<String>,
        /// With --mavlink: the path where the RPLIDAR device appears (a symlink to a pty),
        /// for `run --lidar rplidar:PATH`.
        #[arg(long, requires = "mavlink")]
        lidar_pty: Option<PathBuf>,
        /// With --mavlink: the LiDAR stalls (answers nothing, streams nothing) from A to B
        /// seconds, `A:B`, to watch the companion's failsafe.
        #[arg(long, requires = "mavlink")]
        lidar_outage: Option<String>,
        /// With --mavlink: stop after this many seconds (default: the scenario's duration).
        #[arg(long, requires = "mavlink")]
        duration: Option<f64>,
    },
    /// Re-run perception and the planner open-loop on a flight record (`sim --record`), or
    /// on any MCAP file with a LaserScan channel (a `ros2 bag record` file), and report solve
    /// times, SQP iterations, statuses, and how segments and plans differ from the recorded
    /// ones. Exit 0, or 2 on bad input.
    Replay {
        /// The flight record (MCAP).
        log: PathBuf,
        /// Config file (default: the recorded config, else the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Plan towards this scenario's [reference] waypoints (default: the recorded
        /// reference, else hold at the first scan's pose).
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Write the full report as JSON to this file, or `-` for stdout (the summary then
        /// goes to stderr).
        #[arg(long)]
        json: Option<String>,
        /// Apply mpc.time_budget_ms (default: no budget, so results do not depend on load).
        #[arg(long)]
        wall_clock_budget: bool,
    },
    /// Fly every scenario × setting × seed on all cores and write one CSV row per flight
    /// (success, contact, clearances, deviation, time to goal, solve p50/p99), with a
    /// summary table on stdout; `--shard K/N` flies one part, `--merge` joins the parts.
    /// Exit 0, or 2 on bad input.
    Sweep(cli::sweep::SweepCmd),
    /// Ray-cast one LiDAR scan of a scenario from a pose, extract its segments, and draw the
    /// obstacle cost J_o over a square grid around the pose (a PNG, optionally a CSV).
    Costmap {
        /// The scenario file.
        scenario: PathBuf,
        /// The pose `north,east,yaw` (m, m, rad), at the scenario's start altitude.
        #[arg(long, allow_hyphen_values = true)]
        at: String,
        /// The standard repulsive cost (no cost reduction factor).
        #[arg(long)]
        no_crf: bool,
        /// Half the side of the square grid, m.
        #[arg(long, default_value_t = 3.0)]
        extent: f64,
        /// Grid cell size, m.
        #[arg(long, default_value_t = 0.02)]
        resolution: f64,
        /// The picture to write, PNG or SVG by its extension.
        #[arg(long)]
        png: PathBuf,
        /// Also write the grid as CSV `north_m,east_m,cost,mu,d_star_m`.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Config file (default: the built-in defaults).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Write a seeded random forest scenario (TOML) for testing the planner on worlds it has
    /// not seen: cylindrical pillars between a start and a goal 7 m apart, every gap at least
    /// --min-gap, the start and the goal 0.6 m clear. Exit 0, or 2 on bad input.
    Forest {
        /// Seed of the draw (the same seed draws the same forest).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of pillars.
        #[arg(long, default_value_t = 14)]
        pillars: usize,
        /// The smallest gap between two pillars' surfaces, m.
        #[arg(long, default_value_t = 0.30)]
        min_gap: f64,
        /// Pillar radius range `LOW,HIGH`, m.
        #[arg(long, default_value = "0.08,0.2")]
        radius: String,
        /// Write the scenario to this file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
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
            emit(&format!(
                "{}: ok\n{}",
                file.display(),
                cli::check_config::config_summary(&cfg)
            ))?;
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
        Command::Sim {
            scenario,
            all,
            config,
            no_crf,
            seed,
            json,
            png,
            realtime,
            jobs,
            record,
            foxglove,
        } => {
            let args = cli::sim::SimArgs {
                config: load_config(config.as_ref())?,
                no_crf,
                seed,
                realtime,
                quiet: false,
            };
            let ok = match all {
                Some(dir) => cli::sim::run_all(&dir, &args, json.as_deref(), jobs)?,
                None => {
                    let out = cli::sim::Outputs {
                        json: json.as_deref(),
                        png: png.as_deref(),
                        record: record.as_deref(),
                        foxglove: foxglove.as_deref().map(cli::listen_addr).transpose()?,
                    };
                    cli::sim::run_one(scenario.as_deref(), &args, &out)?
                }
            };
            Ok(if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Run {
            lidar,
            mavlink,
            config,
            reference,
            record,
            duration,
            foxglove,
        } => {
            if let Some(d) = duration {
                anyhow::ensure!(d.is_finite() && d > 0.0, "--duration {d}: must be > 0 s");
            }
            let config = load_config(config.as_ref())?;
            cli::init_logging(&config.log.level);
            cli::run::run(&cli::run::RunArgs {
                lidar: &lidar,
                mavlink: &mavlink,
                config,
                record: record.as_deref(),
                reference: reference.as_deref(),
                duration_s: duration,
                foxglove: foxglove.as_deref().map(cli::listen_addr).transpose()?,
            })
        }
        Command::Sitl {
            scenario,
            config,
            seed,
            json,
            realtime,
            record: _,
            foxglove: _,
            mavlink: Some(mavlink),
            lidar_pty: Some(lidar_pty),
            lidar_outage,
            duration,
        } => {
            let config = load_config(config.as_ref())?;
            cli::init_logging(&config.log.level);
            let args = cli::sitl::ServeArgs {
                scenario: scenario.as_deref(),
                config,
                seed,
                json: json.as_deref(),
                mavlink: &mavlink,
                lidar_pty: &lidar_pty,
                lidar_outage: lidar_outage.as_deref(),
                duration_s: duration,
            };
            let ok = cli::sitl::serve(&args)?;
            let _ = realtime; // a served run is always in real time
            Ok(if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Sitl {
            scenario,
            config,
            seed,
            json,
            realtime,
            record,
            foxglove,
            ..
        } => {
            let args = cli::sim::SimArgs {
                config: load_config(config.as_ref())?,
                no_crf: false,
                seed,
                realtime,
                quiet: false,
            };
            let ok = cli::sitl::run(
                scenario.as_deref(),
                &args,
                json.as_deref(),
                record.as_deref(),
                foxglove.as_deref().map(cli::listen_addr).transpose()?,
            )?;
            Ok(if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Replay {
            log,
            config,
            reference,
            json,
            wall_clock_budget,
        } => {
            cli::replay::run(&cli::replay::ReplayArgs {
                log: &log,
                config: config.as_deref(),
                reference: reference.as_deref(),
                json: json.as_deref(),
                budget: if wall_clock_budget {
                    morphoplan::record::replay::Budget::Configured
                } else {
                    morphoplan::record::replay::Budget::Infinite
                },
            })?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Sweep(cmd) => {
            cli::sweep::run(&cmd, &load_config(cmd.config.as_ref())?)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Costmap {
            scenario,
            at,
            no_crf,
            extent,
            resolution,
            png,
            csv,
            config,
        } => {
            let cfg = load_config(config.as_ref())?;
            let args = cli::costmap::CostmapArgs {
                scenario: &scenario,
                at: &at,
                no_crf,
                extent_m: extent,
                resolution_m: resolution,
                png: &png,
                csv: csv.as_deref(),
            };
            eprintln!("{}", cli::costmap::run(&args, &cfg)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Forest {
            seed,
            pillars,
            min_gap,
            radius,
            out,
        } => {
            let r: Vec<f64> = radius
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| anyhow::anyhow!("--radius {radius}: {e} (want LOW,HIGH in m)"))?;
            let [lo, hi] = r[..] else {
                anyhow::bail!("--radius {radius}: want two numbers LOW,HIGH in m");
            };
            let spec = morphoplan::sim::forest::ForestSpec {
                seed,
                pillars,
                min_gap_m: min_gap,
                radius_m: [lo, hi],
            };
            let text = morphoplan::sim::forest::scenario_toml(&spec)?;
            match out {
                Some(path) => std::fs::write(&path, text)
                    .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?,
                None => emit(text.trim_end())?,
            }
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
