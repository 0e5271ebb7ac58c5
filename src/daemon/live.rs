//! `run`: the companion on the wall clock against a real autopilot. Two threads: this one owns
//! the socket and the link stage (datagrams in, setpoints out at the fixed stream rate, never
//! waiting for the planner), a worker owns perception and the planner (10 Hz, within
//! `mpc.time_budget_ms`). Scans arrive on a channel from the LiDAR thread the caller runs.
//! New plans need fresh telemetry and a scan younger than [`SCAN_MAX_AGE_S`]; without them
//! the latest plan plays out and ends at rest (setpoint sampling holds its last node).

use super::companion::LinkStage;
use crate::config::Config;
use crate::link::udp::{UdpError, UdpLink};
use crate::link::LinkEvent;
use crate::model::State;
use crate::mpc::{Clock, WallClock};
use crate::perception::Scan;
use crate::pipeline::{Cycle, PlanStage, PLANNER_RATE_HZ};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::time::Duration;

/// A scan older than this (wall clock, s) is not planned on.
pub const SCAN_MAX_AGE_S: f64 = 0.5;
/// Socket wait per loop turn: bounds the setpoint timing jitter.
const POLL: Duration = Duration::from_millis(2);

/// What the loop reports to its caller.
pub enum Report<'a> {
    /// A link event as it happens.
    Event(f64, &'a LinkEvent),
    /// A finished planner cycle.
    Cycle(&'a Cycle),
    /// About once a second.
    Status(&'a Status),
}

/// The ~1 Hz status.
#[derive(Debug, Clone, Default)]
pub struct Status {
    pub t_s: f64,
    pub phase: String,
    pub main_mode: Option<u8>,
    pub armed: bool,
    pub telemetry_age_s: Option<f64>,
    pub state: Option<State>,
    /// Setpoints sent over the last status period, per second.
    pub setpoint_rate_hz: f64,
    pub scan_age_s: Option<f64>,
    pub cycles: usize,
    pub last_solve_ms: Option<f64>,
    pub peer: Option<std::net::SocketAddr>,
}

/// The run's totals.
#[derive(Debug, Clone, Default)]
pub struct Totals {
    pub duration_s: f64,
    pub cycles: usize,
    pub setpoints_sent: usize,
    pub solve_ms: Vec<f64>,
    pub garbage_datagrams: usize,
    pub final_phase: String,
}

struct Job {
    state: State,
    scan: Scan,
    t_s: f64,
}

/// Runs until `stop` is set or `duration_s` passes.
///
/// # Errors
/// Socket errors (the loop stops; the worker is joined first).
pub fn run(
    cfg: &Config,
    mut link: UdpLink,
    scans: Receiver<Scan>,
    waypoints: Option<Vec<[f64; 3]>>,
    stop: &AtomicBool,
    duration_s: Option<f64>,
    report: &mut dyn FnMut(Report),
) -> Result<Totals, UdpError> {
    let clock = WallClock::new();
    let mut stage = LinkStage::new(cfg);
    let (job_tx, job_rx) = mpsc::channel::<Job>();
    let (res_tx, res_rx) = mpsc::channel::<Cycle>();
    let mut plan = PlanStage::new(cfg, cfg, waypoints);
    let worker = std::thread::spawn(move || {
        let clock = WallClock::new();
        for j in job_rx {
            // Time of the state on the loop's clock; the budget on the worker's own.
            let c = plan.cycle(j.state, &j.scan, j.t_s, &clock);
            if res_tx.send(c).is_err() {
                break;
            }
        }
    });
    let result = drive(
        &clock, &mut link, &mut stage, &scans, &job_tx, &res_rx, stop, duration_s, report,
    );
    for f in stage.release() {
        let _ = link.send(&f);
    }
    drop(job_tx);
    let _ = worker.join();
    result
}

#[allow(clippy::too_many_arguments)]
fn drive(
    clock: &WallClock,
    link: &mut UdpLink,
    stage: &mut LinkStage,
    scans: &Receiver<Scan>,
    jobs: &mpsc::Sender<Job>,
    results: &Receiver<Cycle>,
    stop: &AtomicBool,
    duration_s: Option<f64>,
    report: &mut dyn FnMut(Report),
) -> Result<Totals, UdpError> {
    let mut tot = Totals::default();
    let mut st = Status::default();
    let mut latest_scan: Option<(f64, Scan)> = None;
    let (mut busy, mut next_plan, mut next_status) = (false, 0.0, 1.0);
    let mut sent_at_status = 0;
    loop {
        let t = clock.now_s();
        if stop.load(Ordering::Relaxed) || duration_s.is_some_and(|d| t >= d) {
            tot.duration_s = t;
            break;
        }
        let mut wait = POLL;
        while let Some(d) = link.recv_timeout(wait)? {
            stage.receive(d, clock.now_s());
            wait = Duration::ZERO;
        }
        let t = clock.now_s();
        while let Ok(s) = scans.try_recv() {
            latest_scan = Some((t, s));
        }
        while let Ok(mut c) = results.try_recv() {
            busy = false;
            stage.take_cycle(&mut c);
            tot.cycles += 1;
            if let Ok(o) = &c.output {
                tot.solve_ms.push(o.timings.total_ms);
                st.last_solve_ms = Some(o.timings.total_ms);
            }
            report(Report::Cycle(&c));
        }
        if t >= next_plan {
            next_plan = (next_plan + 1.0 / PLANNER_RATE_HZ).max(t);
            let fresh_scan = latest_scan
                .as_ref()
                .filter(|(ts, _)| t - ts <= SCAN_MAX_AGE_S);
            if let (false, Some(x), Some((_, scan))) = (busy, stage.state(t), fresh_scan) {
                busy = jobs
                    .send(Job {
                        state: x,
                        scan: scan.clone(),
                        t_s: t,
                    })
                    .is_ok();
            }
        }
        for f in stage.outgoing(t) {
            link.send(&f)?;
        }
        for e in stage.offboard_mut().drain_events() {
            report(Report::Event(t, &e));
        }
        if t >= next_status {
            let period = t - next_status + 1.0;
            let sent = stage.setpoints_sent - sent_at_status;
            sent_at_status = stage.setpoints_sent;
            fill_status(&mut st, stage, t, sent as f64 / period);
            st.scan_age_s = latest_scan.as_ref().map(|(ts, _)| t - ts);
            st.cycles = tot.cycles;
            st.peer = link.peer();
            report(Report::Status(&st));
            next_status = t + 1.0;
        }
    }
    tot.setpoints_sent = stage.setpoints_sent;
    tot.garbage_datagrams = stage.garbage_datagrams;
    tot.final_phase = format!("{:?}", stage.offboard().phase());
    Ok(tot)
}

/// The link's part of the status at `t_s`.
fn fill_status(st: &mut Status, stage: &mut LinkStage, t_s: f64, setpoint_rate_hz: f64) {
    st.t_s = t_s;
    st.phase = format!("{:?}", stage.offboard().phase());
    let mode = stage.offboard().autopilot_mode();
    st.main_mode = mode.map(|m| m.main_mode);
    st.armed = mode.is_some_and(|m| m.armed);
    st.telemetry_age_s = stage.offboard().telemetry_age_s(t_s);
    st.state = stage.state(t_s);
    st.setpoint_rate_hz = setpoint_rate_hz;
}
