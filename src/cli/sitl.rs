//! `morphoplan sitl [SCENARIO.toml]`: the companion against the simulated autopilot over
//! loopback UDP (MAVLink as to PX4), the scenario's ray-cast LiDAR taken from the autopilot's
//! pose; simulated time, as fast as it computes or paced with `--realtime`; the summary of
//! `sim` plus the link's figures.

use super::sim::{load_world, progress_line, summary, SimArgs};
use super::sim_record::FlightRecorder;
use anyhow::{Context, Result};
use morphoplan::daemon::sitl::{self, LinkFigures};
use morphoplan::mpc::{Clock, WallClock};
use std::path::Path;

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

/// Runs one SITL flight; returns whether the scenario's expectations were met.
///
/// # Errors
/// A bad scenario, sockets that cannot be opened, unwritable outputs.
pub fn run(
    path: Option<&Path>,
    args: &SimArgs,
    json: Option<&str>,
    record: Option<&Path>,
) -> Result<bool> {
    let world = load_world(path)?;
    let cfg = args.effective();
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
    let res = sitl::run(&world, &cfg, &clock, &mut |c| {
        if let Some(r) = rec.as_mut() {
            r.cycle(c);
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
    println!("{}\n{}", summary(&res.metrics), link_summary(&res.link));
    if let Some(r) = rec {
        r.finish()?;
    }
    if let Some(j) = json {
        let v = serde_json::json!({ "metrics": res.metrics, "link": res.link });
        let text = serde_json::to_string_pretty(&v)?;
        if j == "-" {
            println!("{text}");
        } else {
            std::fs::write(j, text).with_context(|| format!("{j}: cannot write"))?;
        }
    }
    Ok(res.metrics.expect_met)
}
