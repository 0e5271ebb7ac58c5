//! `morphoplan run --lidar SOURCE [--mavlink ENDPOINT] …`: the onboard daemon on a tokio
//! runtime (see `morphoplan::daemon::shell`). Errors at start (a bad endpoint, a port in use,
//! a LiDAR that cannot be opened, a bad reference) exit 2; a fault during the run exits 1; a
//! signal or the `--duration` exits 0.

use super::sim::load_world;
use super::sim_record::FlightRecorder;
use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::daemon::lidar_feed::LidarFeed;
use morphoplan::daemon::live::LiveView;
use morphoplan::daemon::planner::PlannerThread;
use morphoplan::daemon::recorder::{RecordSink, RecorderThread};
use morphoplan::daemon::shell::{self, Options, Parts};
use morphoplan::daemon::status::Totals;
use morphoplan::daemon::transport::Transport;
use morphoplan::lidar::source::LidarSource;
use morphoplan::link::Endpoint;
use morphoplan::pipeline::{Cycle, PlanStage};
use morphoplan::sim::metrics::percentile;
use std::net::SocketAddr;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;
use tracing::info;

/// The command line of `run`.
pub struct RunArgs<'a> {
    pub lidar: &'a str,
    pub mavlink: &'a str,
    pub config: Config,
    pub record: Option<&'a Path>,
    pub reference: Option<&'a Path>,
    pub duration_s: Option<f64>,
    /// Serve the live view here.
    pub foxglove: Option<SocketAddr>,
}

impl RecordSink for FlightRecorder {
    fn cycle(&mut self, c: &Cycle) {
        FlightRecorder::cycle(self, c);
    }

    fn finish(self: Box<Self>) -> Result<(), String> {
        FlightRecorder::finish(*self).map_err(|e| format!("{e:#}"))
    }
}

/// Runs the daemon; exit 0 on a clean stop, 1 after a fault.
///
/// # Errors
/// Anything wrong at start: endpoint, port, LiDAR source or device, reference, record.
pub fn run(a: &RunArgs) -> Result<ExitCode> {
    let cfg = &a.config;
    let endpoint: Endpoint = a.mavlink.parse()?;
    let src: LidarSource = a.lidar.parse()?;
    let waypoints = match a.reference {
        Some(p) => Some(load_world(Some(p))?.reference.waypoints_m),
        None => None,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let epoch = Instant::now();
    let (transport, peer) = rt.block_on(Transport::open(&endpoint))?;
    let stream = src
        .open(&cfg.lidar, epoch)
        .with_context(|| format!("opening the LiDAR {}", a.lidar))?;
    let recorder = match a.record {
        Some(p) => {
            let r = FlightRecorder::create_with_reference(p, cfg, waypoints.as_deref())?;
            Some(RecorderThread::spawn(Box::new(r))?)
        }
        None => None,
    };
    info!(
        "run: MAVLink {} ({}), LiDAR {}, reference {}; autonomy: request_offboard {}, arm {}",
        transport.describe(),
        a.mavlink,
        a.lidar,
        if waypoints.is_some() {
            "from file"
        } else {
            "hold where engaged"
        },
        cfg.link.request_offboard,
        cfg.link.arm
    );
    let live = match a.foxglove {
        Some(addr) => {
            let l = rt
                .block_on(LiveView::serve(addr, cfg))
                .with_context(|| format!("serving the live view on {addr}"))?;
            info!("{}", super::live_banner(l.local_addr()));
            Some(l)
        }
        None => None,
    };
    let parts = Parts {
        transport,
        peer,
        lidar: LidarFeed::spawn(stream, cfg.lidar.clone(), a.lidar.to_string(), epoch)?,
        planner: PlannerThread::spawn(PlanStage::new(cfg, cfg, waypoints))?,
        recorder,
        live,
    };
    let opts = Options {
        epoch,
        duration_s: a.duration_s,
    };
    let totals = rt.block_on(shell::run(cfg, parts, opts))?;
    println!("{}", summary(&totals));
    Ok(match &totals.fault {
        Some(f) => {
            eprintln!("error: stopped after a fault: {f}");
            ExitCode::from(1)
        }
        None => ExitCode::SUCCESS,
    })
}

/// The one-line summary on stdout.
pub fn summary(t: &Totals) -> String {
    let p = |v: &[f64], q: f64| percentile(v, q);
    let solve = if t.solve_ms.is_empty() {
        "no solve".to_string()
    } else {
        format!(
            "solve p50 {:.1} ms, p99 {:.1} ms",
            p(&t.solve_ms, 50.0),
            p(&t.solve_ms, 99.0)
        )
    };
    let latency = if t.scan_to_setpoint_ms.is_empty() {
        "no plan flown".to_string()
    } else {
        format!(
            "scan-to-setpoint p50 {:.1} ms, p99 {:.1} ms",
            p(&t.scan_to_setpoint_ms, 50.0),
            p(&t.scan_to_setpoint_ms, 99.0)
        )
    };
    format!(
        "run: {:.1} s, {} planner cycles ({solve}), {latency}, {} setpoints ({:.1} Hz); \
         ignored {} datagrams from other addresses, {} messages from other systems, {} \
         datagrams without MAVLink; {} cycles not recorded, {} not published live; {}; final \
         phase {}",
        t.duration_s,
        t.cycles,
        t.setpoints_sent,
        t.setpoints_sent as f64 / t.duration_s.max(1e-9),
        t.foreign_datagrams,
        t.foreign_messages,
        t.garbage_datagrams,
        t.record_dropped,
        t.live_dropped,
        resources(),
        t.final_phase
    )
}

/// CPU time and peak memory of this process (Linux /proc; "-" elsewhere).
fn resources() -> String {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    // Fields 14 and 15 (utime, stime) after the parenthesized command name, in clock ticks.
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
    let cpu = ticks(11).zip(ticks(12)).map(|(u, s)| (u + s) / 100.0);
    let hwm = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok());
    format!(
        "cpu {}, peak memory {}",
        cpu.map_or("-".into(), |c| format!("{c:.2} s")),
        hwm.map_or("-".into(), |k| format!("{:.1} MB", k / 1024.0))
    )
}
