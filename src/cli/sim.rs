//! `morphoplan sim [SCENARIO.toml] [--all DIR] …`: closed-loop flights with a progress line, a
//! one-screen summary, JSON metrics and a top-view picture.

use super::sim_record::FlightRecorder;
use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::daemon::live::{LiveStats, LiveView};
use morphoplan::live::LinkStatus;
use morphoplan::model::VehicleParams;
use morphoplan::mpc::WallClock;
use morphoplan::pipeline::Cycle;
use morphoplan::plot::Timeline;
use morphoplan::record::status_name;
use morphoplan::sim::metrics::Metrics;
use morphoplan::sim::runner::{self, SimResult};
use morphoplan::sim::World;
use std::io::Write;
use std::net::SocketAddr;
use std::path::Path;

/// The scenario flown when none is named (bundled, so a fresh clone can fly it).
pub const DEFAULT_SCENARIO: &str = include_str!("../../config/scenarios/narrow_window.toml");

/// Options shared by single and `--all` runs.
pub struct SimArgs {
    pub config: Config,
    pub no_crf: bool,
    pub seed: Option<u64>,
    pub realtime: bool,
    pub quiet: bool,
}

impl SimArgs {
    /// The config with the command line's overrides applied.
    pub fn effective(&self) -> Config {
        let mut c = self.config.clone();
        if self.no_crf {
            c.cost.crf = false;
        }
        if let Some(s) = self.seed {
            c.sim.seed = s;
        }
        c
    }
}

/// Loads a scenario file, or the bundled default when `path` is None.
pub fn load_world(path: Option<&Path>) -> Result<World> {
    Ok(match path {
        Some(p) => World::load(p)?,
        None => World::from_toml_str(DEFAULT_SCENARIO, Path::new("<bundled narrow_window.toml>"))?,
    })
}

/// Flies one scenario, printing progress to stderr, recording each cycle into `rec` and
/// publishing it to `live`.
pub fn fly(
    world: &World,
    args: &SimArgs,
    mut rec: Option<&mut FlightRecorder>,
    live: Option<&LiveView>,
) -> (SimResult, Timeline) {
    let cfg = args.effective();
    let prm = VehicleParams::from(&cfg.vehicle);
    let mut timeline = Timeline::default();
    let clock = WallClock::new();
    let wall = WallClock::new();
    let mut next_report = 0.0;
    let mut err = std::io::stderr();
    let mut cycles = 0;
    let mut observer = |e: &Cycle| {
        cycles += 1;
        if let Some(r) = rec.as_deref_mut() {
            r.cycle(e);
        }
        if let Some(l) = live {
            publish(l, e, cycles);
        }
        super::sim_picture::sample(&mut timeline, world, &prm, e);
        if args.realtime {
            use morphoplan::mpc::Clock;
            let lag = e.t_s - wall.now_s();
            if lag > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(lag));
            }
        }
        if !args.quiet && e.t_s >= next_report {
            next_report += 2.0;
            let _ = writeln!(err, "{}", progress_line(e));
        }
    };
    let res = runner::run(world, &cfg, &clock, &mut observer);
    (res, timeline)
}

/// A cycle of a flight without a link, and its status, to the live view's clients.
pub fn publish(live: &LiveView, c: &Cycle, cycles: u64) {
    live.publish_cycle(c);
    if live.has_clients() {
        live.publish_status(LinkStatus::simulated(c, cycles, live.dropped()));
    }
}

/// Starts the live view on `addr` (`--foxglove`) on its own thread, and says where it is.
///
/// # Errors
/// When the address cannot be served.
pub fn start_live(addr: Option<SocketAddr>, cfg: &Config) -> Result<Option<LiveView>> {
    let Some(addr) = addr else { return Ok(None) };
    let l =
        LiveView::spawn(addr, cfg).with_context(|| format!("serving the live view on {addr}"))?;
    eprintln!("{}", super::live_banner(l.local_addr()));
    Ok(Some(l))
}

/// The live view's figures at the end of a flight.
pub fn live_summary(s: &LiveStats) -> String {
    format!(
        "live view: {} client(s) served, {} cycles not published (publisher behind), {} \
         messages missed by slow clients",
        s.served, s.dropped_cycles, s.lagged_messages
    )
}

/// One progress line of a planner cycle.
pub fn progress_line(e: &Cycle) -> String {
    let (status, ms) = match &e.output {
        Ok(o) => (status_name(&o.status), o.timings.total_ms),
        Err(x) => (format!("rejected: {x}"), 0.0),
    };
    let s = e.state;
    format!(
        "  t {:5.1} s  north {:6.2}  east {:6.2}  alt {:4.2}  joint {:4.2} rad  segments {:2}  solve {:5.1} ms  {}",
        e.t_s, s[0], s[1], -s[2], s[12], e.segments.len(), ms, status
    )
}

/// The one-screen summary of a run.
pub fn summary(m: &Metrics) -> String {
    let p = &m.planner;
    let verdict = if m.expect_met {
        "PASS".to_string()
    } else {
        format!("FAIL ({})", m.expect_failures.join("; "))
    };
    format!(
        "scenario {} (reduction factor {}, seed {})\n\
         reached goal {}  collided {}  time to goal {}\n\
         min clearance {}  mean deviation {:.3} m  max deviation {:.3} m  max joint angle {:.3} rad\n\
         first contact {}  min planned clearance {}\n\
         planner: {} cycles, solve p50 {:.1} ms  p99 {:.1} ms  max {:.1} ms, {:.2} SQP iterations/cycle, \
         {} failures, {} deadline misses\n\
         expectations: {verdict}",
        m.scenario,
        if m.crf { "on" } else { "off" },
        m.seed,
        m.reached_goal,
        m.collided,
        m.time_to_goal_s.map_or("-".into(), |t| format!("{t:.1} s")),
        clearance(m, " m"),
        m.mean_deviation_m,
        m.max_deviation_m,
        m.max_joint_angle_rad,
        m.first_contact.as_ref().map_or("none".into(), contact_text),
        planned_text(m),
        p.cycles,
        p.solve_ms_p50,
        p.solve_ms_p99,
        p.solve_ms_max,
        p.sqp_iterations_mean,
        p.failures,
        p.deadline_misses,
    )
}

/// The plans' smallest clearance against the true world and against the segments the planner
/// had (below zero only in the first: a plan into an obstacle its LiDAR had not seen yet).
fn planned_text(m: &Metrics) -> String {
    match (m.min_planned_clearance_m, m.min_planned_seen_clearance_m) {
        (None, _) => "no obstacle".into(),
        (Some(c), Some(s)) => format!("{c:.3} m ({s:.3} m against the segments seen)"),
        (Some(c), None) => format!("{c:.3} m"),
    }
}

/// One line on a contact: when, where, what touched what, how deep.
fn contact_text(c: &morphoplan::sim::metrics::Contact) -> String {
    format!(
        "at t {:.2} s (north {:.2}, east {:.2}): {} on obstacles[{}], {:.3} m deep",
        c.t_s, c.p_ne_m[0], c.p_ne_m[1], c.part, c.obstacle, c.depth_m
    )
}

/// Outputs of `sim SCENARIO`.
pub struct Outputs<'a> {
    pub json: Option<&'a str>,
    pub png: Option<&'a Path>,
    pub record: Option<&'a Path>,
    /// Serve the live view here (with `--realtime`).
    pub foxglove: Option<SocketAddr>,
}

/// `sim SCENARIO`: returns whether the expectations were met.
///
/// # Errors
/// Bad scenario, unwritable outputs, or a flight record that could not be written whole.
pub fn run_one(path: Option<&Path>, args: &SimArgs, out: &Outputs) -> Result<bool> {
    let (json, png) = (out.json, out.png);
    let world = load_world(path)?;
    let live = start_live(out.foxglove, &args.effective())?;
    let mut rec = match out.record {
        Some(p) => Some(FlightRecorder::create(p, &args.effective(), &world)?),
        None => None,
    };
    eprintln!(
        "flying {} ({:.0} s limit): {}",
        world.name, world.duration_s, world.description
    );
    let (res, timeline) = fly(&world, args, rec.as_mut(), live.as_ref());
    // The summary and the metrics first: a record that cannot be finished loses neither.
    super::report(&summary(&res.metrics), json, &res.metrics)?;
    if let Some(l) = live {
        eprintln!("{}", live_summary(&l.close()));
    }
    if let Some(r) = rec {
        r.finish()?;
    }
    if let Some(p) = png {
        super::sim_picture::picture(&world, &res, timeline, p)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(res.metrics.expect_met)
}

/// `sim --all DIR`: every scenario of a folder on `jobs` threads (the sweep's engine), as a
/// table. Returns whether all passed.
pub fn run_all(dir: &Path, args: &SimArgs, json: Option<&str>, jobs: usize) -> Result<bool> {
    let files = super::sweep_plan::scenario_files(dir)?;
    eprintln!("flying {} scenarios on {jobs} thread(s) …", files.len());
    let rows = super::sweep::fly_suite(&files, &args.effective(), jobs)?;
    super::report(&table(&rows), json, &rows)?;
    Ok(rows.iter().all(|m| m.expect_met))
}

/// A Markdown table of runs.
pub fn table(rows: &[Metrics]) -> String {
    let mut s = String::from(
        "| scenario | crf | success | time to goal (s) | min clearance (m) | mean dev (m) | max joint (rad) | solve p50 / p99 (ms) | SQP it | expect |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.2} | {:.1} / {:.1} | {:.2} | {} |\n",
            m.scenario,
            if m.crf { "on" } else { "off" },
            if m.success {
                "yes"
            } else if m.collided {
                "collided"
            } else {
                "no"
            },
            m.time_to_goal_s.map_or("-".into(), |t| format!("{t:.1}")),
            clearance(m, ""),
            m.mean_deviation_m,
            m.max_joint_angle_rad,
            m.planner.solve_ms_p50,
            m.planner.solve_ms_p99,
            m.planner.sqp_iterations_mean,
            if m.expect_met { "met" } else { "NOT met" },
        );
    }
    s
}

/// The min clearance with `unit`, or "no obstacle" in a world without one (it is infinite).
fn clearance(m: &Metrics, unit: &str) -> String {
    if m.min_clearance_m.is_finite() {
        format!("{:.3}{unit}", m.min_clearance_m)
    } else {
        "no obstacle".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_world_without_obstacles_says_so_instead_of_inf() {
        let mut m = Metrics {
            min_clearance_m: f64::INFINITY,
            ..Metrics::default()
        };
        assert!(
            summary(&m).contains("min clearance no obstacle"),
            "{}",
            summary(&m)
        );
        assert!(table(&[m.clone()]).contains("| no obstacle |"));
        m.min_clearance_m = 0.0341;
        assert!(
            summary(&m).contains("min clearance 0.034 m"),
            "{}",
            summary(&m)
        );
        assert!(table(&[m]).contains("| 0.034 |"));
    }
}
