//! `morphoplan sitl [SCENARIO.toml]`: the companion against the simulated autopilot over
//! loopback UDP (MAVLink as to PX4), the scenario's ray-cast LiDAR taken from the autopilot's
//! pose; simulated time, as fast as it computes or paced with `--realtime`; the summary of
//! `sim` plus the link's figures. With `--mavlink … --lidar-pty …` it serves the vehicle in
//! real time to a companion in another process instead ([`serve`]).

use super::sim::{live_summary, load_world, progress_line, start_live, summary, SimArgs};
use super::sim_record::FlightRecorder;
use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::daemon::companion::LinkStage;
use morphoplan::daemon::live::LiveView;
use morphoplan::daemon::px4_sitl::{self, ServeOptions, Served};
use morphoplan::daemon::sitl::{self, LinkFigures};
use morphoplan::daemon::status::{link_status, Extra};
use morphoplan::mpc::{Clock, WallClock};
use morphoplan::pipeline::Cycle;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The link part of the summary.
pub fn link_summary(l: &LinkFigures) -> String {
    let at = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.2} s"));
    format!(
        "link: OFFBOARD at {}, armed at {}, flying plans from {}; {} setpoints received \
         ({:.1} Hz, {} rejected), {} datagrams to the autopilot, {} back; final phase {}",
        at(l.offboard_at_s),
        at(l.armed_at_s),
        at(l.active_at_s),
        l.setpoints_received,
        l.setpoint_rate_hz,
        l.setpoints_rejected,
        l.datagrams_to_autopilot,
        l.datagrams_to_companion,
        l.final_phase
    )
}

/// The in-process link's status for the live view: the status line's figures, with the
/// setpoint rate over the last planner period of simulated time.
#[derive(Default)]
struct LiveStatusFeed {
    extra: Extra,
    /// Setpoints sent and the time at the previous cycle.
    last: (u64, f64),
}

impl LiveStatusFeed {
    fn publish(&mut self, live: &LiveView, c: &Cycle, link: &mut LinkStage) {
        self.extra.note_cycle(c);
        live.publish_cycle(c);
        if !live.has_clients() {
            return;
        }
        let (sent, t0) = self.last;
        if c.t_s > t0 {
            self.extra.setpoint_rate_hz =
                link.setpoints_sent.saturating_sub(sent) as f64 / (c.t_s - t0);
        }
        self.last = (link.setpoints_sent, c.t_s);
        self.extra.live_dropped = live.dropped();
        live.publish_status(link_status(link, c.t_s, &self.extra, "sitl"));
    }
}

/// Runs one SITL flight; returns whether the scenario's expectations were met.
///
/// # Errors
/// A bad scenario, sockets that cannot be opened, unwritable outputs.
pub fn run(
    path: Option<&Path>,
    args: &SimArgs,
    json: Option<&str>,
    record: Option<&Path>,
    foxglove: Option<SocketAddr>,
) -> Result<bool> {
    let world = load_world(path)?;
    let cfg = args.effective();
    let live = start_live(foxglove, &cfg)?;
    let mut status = LiveStatusFeed::default();
    let mut rec = match record {
        Some(p) => Some(FlightRecorder::create(p, &cfg, &world)?),
        None => None,
    };
    eprintln!(
        "sitl {} ({:.0} s limit): companion ⇄ simulated autopilot over loopback UDP",
        world.name, world.duration_s
    );
    let clock = WallClock::new();
    let wall = WallClock::new();
    let mut next_report = 0.0;
    let res = sitl::run(&world, &cfg, &clock, &mut |c, link| {
        if let Some(r) = rec.as_mut() {
            r.cycle(c);
        }
        if let Some(l) = &live {
            status.publish(l, c, link);
        }
        if args.realtime {
            let lag = c.t_s - wall.now_s();
            if lag > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(lag));
            }
        }
        if !args.quiet && c.t_s >= next_report {
            next_report += 2.0;
            eprintln!("{}", progress_line(c));
        }
    })
    .context("sitl: loopback UDP")?;
    // The summary and the metrics first: a record that cannot be finished loses neither.
    let text = format!("{}\n{}", summary(&res.metrics), link_summary(&res.link));
    let doc = serde_json::json!({ "metrics": res.metrics, "link": res.link });
    super::report(&text, json, &doc)?;
    if let Some(l) = live {
        eprintln!("{}", live_summary(&l.close()));
    }
    if let Some(r) = rec {
        r.finish()?;
    }
    Ok(res.metrics.expect_met)
}

/// The command line of a served run.
pub struct ServeArgs<'a> {
    pub scenario: Option<&'a Path>,
    pub config: Config,
    pub seed: Option<u64>,
    pub json: Option<&'a str>,
    pub mavlink: &'a str,
    pub lidar_pty: &'a Path,
    pub lidar_outage: Option<&'a str>,
    pub duration_s: Option<f64>,
}

fn parse_outage(s: &str) -> Result<(f64, f64)> {
    let bad = || anyhow::anyhow!("--lidar-outage {s:?}: expected A:B seconds with 0 <= A < B");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    anyhow::ensure!(a.is_finite() && b.is_finite() && 0.0 <= a && a < b, bad());
    Ok((a, b))
}

/// The link part of a served run's summary.
pub fn served_summary(l: &Served) -> String {
    let at = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.2} s"));
    format!(
        "served: ended by {}; OFFBOARD at {}, armed at {}, airborne at {}; {} DO_SET_MODE and \
         {} ARM received; {} setpoints ({:.1} Hz, {} rejected), interval p50 {:.1} ms, p99 {:.1} \
         ms, max {:.1} ms, jitter (std) {:.2} ms; hold {} after the LiDAR outage began",
        l.ended_by,
        at(l.offboard_at_s),
        at(l.armed_at_s),
        at(l.airborne_at_s),
        l.mode_requests,
        l.arm_requests,
        l.setpoints_received,
        l.setpoint_rate_hz,
        l.setpoints_rejected,
        l.setpoint_interval_ms_p50,
        l.setpoint_interval_ms_p99,
        l.setpoint_interval_ms_max,
        l.setpoint_jitter_ms,
        at(l.hold_after_lidar_outage_s),
    )
}

/// Serves the vehicle in real time until the goal, the time limit or SIGTERM/SIGINT; returns
/// whether the scenario's expectations were met.
///
/// # Errors
/// A bad scenario or endpoint, a socket or pty that cannot be opened, unwritable outputs.
pub fn serve(a: &ServeArgs) -> Result<bool> {
    let world = load_world(a.scenario)?;
    let mut cfg = a.config.clone();
    if let Some(s) = a.seed {
        cfg.sim.seed = s;
    }
    let opts = ServeOptions {
        mavlink: a.mavlink.parse()?,
        lidar_pty: a.lidar_pty.to_path_buf(),
        lidar_outage_s: a.lidar_outage.map(parse_outage).transpose()?,
        duration_s: a.duration_s,
    };
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("signal handler")?;
    }
    let res = px4_sitl::serve(&world, &cfg, &opts, &stop)?;
    let text = format!("{}\n{}", summary(&res.metrics), served_summary(&res.link));
    let doc = serde_json::json!({ "metrics": res.metrics, "served": res.link });
    super::report(&text, a.json, &doc)?;
    Ok(res.metrics.expect_met)
}
