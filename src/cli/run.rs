//! `morphoplan run --lidar SOURCE [--mavlink ENDPOINT] …`: the onboard daemon. LiDAR thread →
//! planner worker at 10 Hz → setpoints to PX4 over MAVLink at `link.setpoint_rate_hz`; link
//! events as they happen and a status line about once a second on stderr; Ctrl-C (SIGINT)
//! or SIGTERM, or `--duration`, ends it cleanly: the autopilot is asked to hold
//! (AUTO.LOITER), the worker is joined and the flight record closed.

use super::sim::load_world;
use super::sim_record::FlightRecorder;
use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::daemon::live::{self, Report, Status};
use morphoplan::lidar::source::{to_body_frame, LidarSource, ScanStream, SourceError};
use morphoplan::link::udp::{Endpoint, UdpLink};
use morphoplan::link::LinkEvent;
use morphoplan::perception::Scan;
use morphoplan::sim::metrics::percentile;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{self, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The command line of `run`.
pub struct RunArgs<'a> {
    pub lidar: &'a str,
    pub mavlink: &'a str,
    pub config: Config,
    pub record: Option<&'a Path>,
    pub reference: Option<&'a Path>,
    pub duration_s: Option<f64>,
}

/// Runs the daemon.
///
/// # Errors
/// A bad LiDAR source or MAVLink endpoint, a port in use, an unreadable reference or
/// config, an unwritable record, a socket error during the run.
pub fn run(a: &RunArgs) -> Result<()> {
    let cfg = &a.config;
    let endpoint: Endpoint = a.mavlink.parse()?;
    let link = UdpLink::open(&endpoint)?;
    let src: LidarSource = a.lidar.parse()?;
    let stream = src
        .open(&cfg.lidar, Instant::now())
        .with_context(|| format!("opening {}", a.lidar))?;
    let waypoints = match a.reference {
        Some(p) => Some(load_world(Some(p))?.reference.waypoints_m),
        None => None,
    };
    let mut rec = match a.record {
        Some(p) => Some(FlightRecorder::create_with_reference(
            p,
            cfg,
            waypoints.as_deref(),
        )?),
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .context("installing the signal handler")?;
    }
    let (tx, rx) = mpsc::channel();
    let lidar = spawn_lidar(stream, cfg.clone(), tx, Arc::clone(&stop));
    eprintln!(
        "run: MAVLink on {} ({}), LiDAR {}, reference {}; Ctrl-C stops",
        link.local_addr()?,
        a.mavlink,
        a.lidar,
        if waypoints.is_some() {
            "from file"
        } else {
            "hold the first position"
        }
    );
    let totals = live::run(
        cfg,
        link,
        rx,
        waypoints,
        &stop,
        a.duration_s,
        &mut |r| match r {
            Report::Event(t, e) => eprintln!("  t {t:6.2} s  {}", describe(e)),
            Report::Status(s) => eprintln!("{}", status_line(s)),
            Report::Cycle(c) => {
                if let Some(r) = rec.as_mut() {
                    r.cycle(c);
                }
            }
        },
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = lidar.join();
    let totals = totals.context("MAVLink link")?;
    let solve = if totals.solve_ms.is_empty() {
        "no solve".to_string()
    } else {
        format!(
            "solve p50 {:.1} ms, p99 {:.1} ms",
            percentile(&totals.solve_ms, 50.0),
            percentile(&totals.solve_ms, 99.0)
        )
    };
    println!(
        "run: {:.1} s, {} planner cycles ({solve}), {} setpoints ({:.1} Hz), \
         {} datagrams without MAVLink, final phase {}",
        totals.duration_s,
        totals.cycles,
        totals.setpoints_sent,
        totals.setpoints_sent as f64 / totals.duration_s.max(1e-9),
        totals.garbage_datagrams,
        totals.final_phase
    );
    if let Some(r) = rec {
        r.finish()?;
    }
    Ok(())
}

/// The LiDAR thread: scans in the body frame onto `tx`; a file plays at `lidar.rate_hz`.
fn spawn_lidar(
    mut stream: ScanStream,
    cfg: Config,
    tx: Sender<Scan>,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let paced = matches!(stream, ScanStream::Buffered(_));
        let period = Duration::from_secs_f64(1.0 / cfg.lidar.rate_hz.max(1e-3));
        while !stop.load(std::sync::atomic::Ordering::Relaxed) {
            match stream.next_scan() {
                Ok(Some(mut s)) => {
                    to_body_frame(&mut s, &cfg.lidar);
                    if tx.send(s).is_err() {
                        break;
                    }
                    if paced {
                        std::thread::sleep(period);
                    }
                }
                Ok(None) => {
                    eprintln!("note: the LiDAR source ended: no new plans from here on");
                    break;
                }
                Err(e @ SourceError::Silent { .. }) => eprintln!("warning: {e}"),
                Err(e) => {
                    eprintln!("error: LiDAR: {e}");
                    break;
                }
            }
        }
    })
}

fn describe(e: &LinkEvent) -> String {
    match e {
        LinkEvent::AutopilotFound {
            system_id,
            component_id,
        } => format!("autopilot found: system {system_id}, component {component_id}"),
        LinkEvent::Streaming => "streaming setpoints (holding the current position)".into(),
        LinkEvent::OffboardRequested { attempt } => format!("OFFBOARD requested (try {attempt})"),
        LinkEvent::ArmRequested { attempt } => format!("arming (try {attempt})"),
        LinkEvent::CommandAck { command, result } => format!("COMMAND_ACK {command:?}: {result:?}"),
        LinkEvent::OffboardConfirmed => "OFFBOARD confirmed by HEARTBEAT".into(),
        LinkEvent::Armed => "armed: flying the planner's setpoints".into(),
        LinkEvent::Holding(r) => {
            format!("HOLD ({r:?}): no new plans, holding the last position setpoint")
        }
        LinkEvent::Resumed => "telemetry fresh again: flying plans".into(),
        LinkEvent::StatusText(t) => format!("autopilot says: {t}"),
    }
}

fn status_line(s: &Status) -> String {
    let mode = match s.main_mode {
        Some(6) => "OFFBOARD".to_string(),
        Some(m) => format!("main mode {m}"),
        None => "no autopilot".into(),
    };
    let age = |a: Option<f64>| a.map_or("-".to_string(), |a| format!("{a:.2} s"));
    let pose = s.state.map_or("no fresh state".to_string(), |x| {
        format!(
            "north {:6.2}  east {:6.2}  alt {:4.2}  joint {:4.2} rad",
            x[0], x[1], -x[2], x[12]
        )
    });
    format!(
        "  t {:6.1} s  {}  {}{}  telemetry {}  {}  setpoints {:4.1} Hz  scan {}  cycles {}  solve {}  peer {}",
        s.t_s,
        s.phase,
        mode,
        if s.armed { " armed" } else { "" },
        age(s.telemetry_age_s),
        pose,
        s.setpoint_rate_hz,
        age(s.scan_age_s),
        s.cycles,
        s.last_solve_ms.map_or("-".to_string(), |m| format!("{m:.1} ms")),
        s.peer.map_or("-".to_string(), |p| p.to_string()),
    )
}
