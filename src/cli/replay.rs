//! `morphoplan replay LOG.mcap [--config FILE] [--reference SCENARIO.toml] [--json OUT]
//! [--wall-clock-budget]`: perception and the planner re-run open-loop on a flight record's
//! (or any LaserScan MCAP's) scans and states
//! ([`morphoplan::record::replay`]), with a short summary and an optional full JSON report.

use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::record::replay::{self, Budget, ReplayReport};
use morphoplan::record::{FlightLog, RecordReader};
use morphoplan::sim::World;
use std::path::Path;

/// What `replay` was asked for.
pub struct ReplayArgs<'a> {
    pub log: &'a Path,
    pub config: Option<&'a Path>,
    /// A scenario whose [reference] waypoints replace the recorded ones.
    pub reference: Option<&'a Path>,
    pub json: Option<&'a str>,
    pub budget: Budget,
}

/// Runs the replay and prints the summary (to stderr when the JSON goes to stdout).
///
/// # Errors
/// An unreadable or non-MCAP log, a log without a LaserScan channel (the error lists the
/// channels found), a bad config or scenario.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let name = args.log.display();
    let reader = RecordReader::open(args.log).with_context(|| format!("{name}: cannot replay"))?;
    let mut log = FlightLog::read(reader).with_context(|| format!("{name}: cannot replay"))?;
    let cfg = config(args, &log)?;
    let waypoints = waypoints(args, &mut log)?;
    let report = replay::replay(&log, &cfg, &waypoints, args.budget, &WallClock::new());
    super::report(&summary(&report), args.json, &report)?;
    Ok(())
}

/// `--reference`, else the recorded reference path, else holding at the first scan's pose.
fn waypoints(args: &ReplayArgs, log: &mut FlightLog) -> Result<Vec<[f64; 3]>> {
    if let Some(p) = args.reference {
        return Ok(World::load(p)?.reference.waypoints_m);
    }
    if let Some(w) = &log.waypoints_m {
        return Ok(w.clone());
    }
    let Some(first) = log.cycles.first() else {
        return Ok(vec![[0.0, 0.0, 0.0]]);
    };
    let p = first.state.position_ned_m;
    log.notes.push(format!(
        "no reference path in the file (and no --reference): holding at north {:.2}, east {:.2}, altitude {:.2} m",
        p[0], p[1], -p[2]
    ));
    Ok(vec![[p[0], p[1], -p[2]]])
}

/// `--config`, else the recorded config, else the built-in defaults.
fn config(args: &ReplayArgs, log: &FlightLog) -> Result<Config> {
    if let Some(p) = args.config {
        return Ok(Config::load(p)?);
    }
    match &log.config_toml {
        Some(t) => {
            let src = format!("{} (recorded config)", args.log.display());
            Ok(Config::from_toml_str(t, Path::new(&src))?)
        }
        None => {
            eprintln!(
                "note: {}: no recorded config, using the built-in defaults",
                args.log.display()
            );
            Ok(Config::default())
        }
    }
}

/// The human summary.
pub fn summary(r: &ReplayReport) -> String {
    let s = &r.summary;
    let statuses: Vec<String> = s.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let mut out = format!(
        "replayed {} cycles{}\n\
         solve p50 {:.1} ms  p99 {:.1} ms  max {:.1} ms, SQP iterations mean {:.2} max {}\n\
         statuses: {}\n\
         plans vs recorded ({} compared): position diff max {:.4} m mean {:.4} m, joint diff max {:.4} rad\n\
         segments: {} cycles differ from the record ({} in count, by at most {})",
        s.cycles,
        if s.truncated { " (file cut short)" } else { "" },
        s.solve_ms_p50,
        s.solve_ms_p99,
        s.solve_ms_max,
        s.sqp_iterations_mean,
        s.sqp_iterations_max,
        if statuses.is_empty() { "-".into() } else { statuses.join(", ") },
        s.plans_compared,
        s.plan_position_diff_max_m,
        s.plan_position_diff_mean_m,
        s.plan_joint_diff_max_rad,
        s.segments_differing_cycles,
        s.segment_count_differing_cycles,
        s.segment_count_diff_max,
    );
    for n in &r.notes {
        out += &format!("\nnote: {n}");
    }
    out
}
