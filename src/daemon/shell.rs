//! `run`'s async shell on a tokio runtime: one task drives the MAVLink transport, the
//! setpoint stream, the 10 Hz planner dispatch, the status line, signals and the deadline;
//! the planner, the LiDAR and the recorder run on their own threads ([`super::planner`],
//! [`super::lidar_feed`], [`super::recorder`]); the live view's server runs on this runtime
//! and encodes on its own thread ([`super::live`]). The core stays synchronous and clock-free:
//! time enters here, as seconds since the run's epoch.
//!
//! Stopping: the first SIGINT or SIGTERM, the deadline, or a fault ends the loop; the link
//! then asks for a hold mode only if the daemon holds OFFBOARD, and the threads get a bounded
//! time to end (whatever the LiDAR does, the shell returns within about half a second). A
//! second signal exits at once (130). A fault — a panicked planner, LiDAR feed or recorder,
//! a failed transport — holds for half a second, then ends the run with `Totals::fault` set.

use super::companion::LinkStage;
use super::lidar_feed::LidarFeed;
use super::live::LiveView;
use super::planner::{Job, PlannerThread};
use super::recorder::RecorderThread;
use super::status::{describe, link_status, status_line, Extra, Totals};
use super::transport::{Incoming, Transport};
use crate::config::Config;
use crate::link::peer::PeerLock;
use crate::link::stream::StreamDecoder;
use crate::link::{HoldReason, Phase};
use crate::pipeline::PLANNER_RATE_HZ;
use std::time::{Duration, Instant};
use tokio::signal::unix::{signal, Signal, SignalKind};
use tokio::time::{interval, sleep_until, MissedTickBehavior};
use tracing::{error, info, warn};

/// How often the link is polled: bounds the setpoint timing jitter.
const POLL: Duration = Duration::from_millis(2);
/// How long a fault is held before the run ends.
const FAULT_HOLD: Duration = Duration::from_millis(500);
/// Planner jobs are at least this far apart, s (half the 10 Hz period: a revolution that
/// arrives just after a tick's job still gets planned on at once).
const MIN_JOB_SPACING_S: f64 = 0.05;
/// How long stopping threads are waited for.
const JOIN_WAIT: Duration = Duration::from_millis(400);

/// Everything the shell drives.
pub struct Parts {
    /// The MAVLink link to the autopilot.
    pub transport: Transport,
    /// Whose datagrams are read and answered.
    pub peer: PeerLock,
    /// The LiDAR thread's revolutions.
    pub lidar: LidarFeed,
    /// The planner thread.
    pub planner: PlannerThread,
    /// The recorder thread, with `--record`.
    pub recorder: Option<RecorderThread>,
    /// The Foxglove live view, serving from this runtime.
    pub live: Option<LiveView>,
}

/// How the run is bounded.
pub struct Options {
    /// The run's epoch: the LiDAR's arrival times count from it too.
    pub epoch: Instant,
    /// Stop after this long, s (`--duration`); None: until a signal or a fault.
    pub duration_s: Option<f64>,
}

/// The loop's own state.
struct Run {
    link: LinkStage,
    decoder: StreamDecoder,
    tot: Totals,
    extra: Extra,
    busy: bool,
    last_session: Option<f64>,
    pending_latency: Option<f64>,
    sent_at_status: u64,
    fault: Option<(Instant, String)>,
    lidar_closed: bool,
    last_job_s: f64,
    last_reset_s: f64,
}

/// Runs the daemon until a signal, the deadline or a fault.
///
/// # Errors
/// Only when the signal handlers cannot be installed; faults are in the totals.
pub async fn run(cfg: &Config, mut parts: Parts, opts: Options) -> std::io::Result<Totals> {
    let mut sigint = signal(SignalKind::interrupt())?;
    let mut sigterm = signal(SignalKind::terminate())?;
    let epoch = opts.epoch;
    let now = || epoch.elapsed().as_secs_f64();
    let mut run = Run {
        link: LinkStage::new(cfg, parts.peer.clone()),
        decoder: StreamDecoder::new(),
        tot: Totals::default(),
        extra: Extra::default(),
        busy: false,
        last_session: None,
        pending_latency: None,
        sent_at_status: 0,
        fault: None,
        lidar_closed: false,
        last_job_s: f64::NEG_INFINITY,
        last_reset_s: f64::NEG_INFINITY,
    };
    let deadline = opts
        .duration_s
        .map(|d| tokio::time::Instant::from_std(epoch + Duration::from_secs_f64(d)));
    let mut poll = interval(POLL);
    poll.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut plan_tick = interval(Duration::from_secs_f64(1.0 / PLANNER_RATE_HZ));
    plan_tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut status_tick = interval(Duration::from_secs(1));
    status_tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let why = loop {
        tokio::select! {
            biased;
            _ = sigint.recv() => break "SIGINT",
            _ = sigterm.recv() => break "SIGTERM",
            // Without --duration the branch is off: its sleep is made every turn, never polled.
            _ = sleep_until(deadline.unwrap_or_else(tokio::time::Instant::now)),
                if deadline.is_some() => break "the --duration ended",
            r = parts.transport.recv() => match r {
                Ok(i) => run.incoming(i, now()),
                Err(e) => run.set_fault(format!("MAVLink transport: {e}")),
            },
            d = parts.planner.results.recv() => match d {
                Some(d) => run.cycle_done(d, parts.live.as_ref(), parts.recorder.as_mut(), now()),
                None => run.set_fault("the planner thread died".into()),
            },
            c = parts.lidar.newest.changed(), if !run.lidar_closed => match c {
                Ok(()) => {
                    let received = parts.lidar.newest.borrow().as_ref().map(|a| a.received_s);
                    if let Some(r) = received {
                        run.link.note_scan(r);
                        run.dispatch(&parts, now(), cfg.safety.scan_timeout_s, MIN_JOB_SPACING_S);
                    }
                }
                Err(_) => run.lidar_ended(&parts.lidar),
            },
            _ = plan_tick.tick() => {
                let spacing = 0.95 / PLANNER_RATE_HZ;
                run.dispatch(&parts, now(), cfg.safety.scan_timeout_s, spacing);
            }
            _ = status_tick.tick() => run.status(now(), &parts),
            _ = poll.tick() => {}
        }
        let t = now();
        run.send(&parts.transport, t).await;
        if run
            .fault
            .as_ref()
            .is_some_and(|(at, _)| at.elapsed() >= FAULT_HOLD)
        {
            break "a fault";
        }
    };
    info!("stopping ({why})");
    tokio::spawn(second_signal(sigint, sigterm));
    run.shutdown(&parts.transport, now()).await;
    finish(run, parts, now()).await
}

/// A second signal while stopping: exit at once.
async fn second_signal(mut sigint: Signal, mut sigterm: Signal) {
    tokio::select! {
        _ = sigint.recv() => {},
        _ = sigterm.recv() => {},
    }
    eprintln!("second signal: exiting now");
    std::process::exit(130);
}

impl Run {
    fn incoming(&mut self, i: Incoming, t: f64) {
        match i {
            Incoming::Datagram(bytes, from) => self.link.receive_datagram(&bytes, from, t),
            Incoming::Bytes(bytes) => {
                let mut msgs = Vec::new();
                self.decoder.feed(&bytes, &mut msgs);
                self.link.receive_messages(&msgs, t);
            }
        }
    }

    fn set_fault(&mut self, why: String) {
        if self.fault.is_none() {
            error!("fault: {why}: holding, then stopping");
            self.link.offboard_mut().fault();
            self.fault = Some((Instant::now(), why));
        }
    }

    fn lidar_ended(&mut self, lidar: &LidarFeed) {
        self.lidar_closed = true;
        if !lidar.ended.load(std::sync::atomic::Ordering::Relaxed) {
            self.set_fault("the LiDAR thread died".into());
        }
    }

    fn cycle_done(
        &mut self,
        d: super::planner::Done,
        live: Option<&LiveView>,
        rec: Option<&mut RecorderThread>,
        t: f64,
    ) {
        self.busy = false;
        let mut c = d.cycle;
        if self.link.take_cycle(&mut c) {
            self.pending_latency = Some(d.scan_received_s);
        }
        self.tot.cycles += 1;
        self.extra.note_cycle(&c);
        if let Ok(o) = &c.output {
            self.tot.solve_ms.push(o.timings.total_ms);
        }
        if let Some(l) = live {
            l.publish_cycle(&c);
            self.publish_status(l, t);
        }
        if let Some(r) = rec {
            if !r.push(c) {
                self.set_fault("the recorder thread died".into());
            }
        }
    }

    /// The link status to the live view's clients, if any.
    fn publish_status(&mut self, live: &LiveView, t: f64) {
        if live.has_clients() {
            self.extra.live_dropped = live.dropped();
            live.publish_status(link_status(&mut self.link, t, &self.extra, "run"));
        }
    }

    /// A job for an idle planner, with a fresh state and a fresh scan: as soon as a new
    /// revolution arrives (the lowest latency), else at 10 Hz on the newest one; jobs at least
    /// `spacing_s` apart.
    fn dispatch(&mut self, parts: &Parts, t: f64, scan_timeout_s: f64, spacing_s: f64) {
        if self.busy || self.fault.is_some() || t - self.last_job_s < spacing_s {
            return;
        }
        // Plans matter only while flying them (or to see a failing planner recover); the
        // planner does not run while the pilot flies or the vehicle takes off.
        let phase = self.link.offboard().phase();
        if !matches!(phase, Phase::Active | Phase::Hold(_)) {
            return;
        }
        let Some(state) = self.link.state(t) else {
            return;
        };
        let Some(a) = parts.lidar.newest.borrow().clone() else {
            return;
        };
        if t - a.received_s > scan_timeout_s {
            return;
        }
        let session = self.link.offboard().session_start_s();
        let mut new_session = session.is_some() && session != self.last_session;
        self.last_session = session;
        // A planner stuck in its fallback starts cold again, once a second.
        if phase == Phase::Hold(HoldReason::PlannerFailed) && t - self.last_reset_s >= 1.0 {
            new_session = true;
        }
        if new_session {
            self.last_reset_s = t;
        }
        self.last_job_s = t;
        self.busy = parts.planner.submit(Job {
            state,
            t_s: t,
            scan: a.scan,
            scan_received_s: a.received_s,
            new_session,
        });
    }

    fn status(&mut self, t: f64, parts: &Parts) {
        let sent = self.link.setpoints_sent - self.sent_at_status;
        self.sent_at_status = self.link.setpoints_sent;
        self.extra.setpoint_rate_hz = sent as f64;
        self.extra.lidar = parts.lidar.counts();
        if let Some(l) = &parts.live {
            self.publish_status(l, t);
        }
        if t > 0.5 {
            info!("{}", status_line(&mut self.link, t, &self.extra));
        }
    }

    /// Polls the link and sends what is due; logs its events.
    async fn send(&mut self, transport: &Transport, t: f64) {
        let before = self.link.setpoints_sent;
        let frames = self.link.outgoing(t);
        self.transmit(transport, &frames).await;
        if self.link.setpoints_sent > before {
            if let Some(t0) = self.pending_latency.take() {
                self.tot.scan_to_setpoint_ms.push((t - t0) * 1e3);
            }
        }
        for e in self.link.offboard_mut().drain_events() {
            if e.is_fault() {
                warn!("{}", describe(&e));
            } else {
                info!("{}", describe(&e));
            }
        }
    }

    async fn transmit(&mut self, transport: &Transport, frames: &[Vec<u8>]) {
        let to = self.link.destination();
        for f in frames {
            if let Err(e) = transport.send(f, to).await {
                self.set_fault(format!("MAVLink transport: {e}"));
                return;
            }
        }
    }

    /// The last frames: a hold mode, only while the daemon holds OFFBOARD.
    async fn shutdown(&mut self, transport: &Transport, t: f64) {
        let frames = self.link.release(t);
        if !frames.is_empty() {
            info!("asking the autopilot to hold (AUTO.LOITER): it is in OFFBOARD");
        }
        self.transmit(transport, &frames).await;
    }
}

/// Stops the threads (bounded waits) and returns the totals.
async fn finish(mut run: Run, mut parts: Parts, t: f64) -> std::io::Result<Totals> {
    let planner = parts.planner.close();
    let lidar = parts.lidar.stop();
    let recorder = parts.recorder.as_mut().and_then(RecorderThread::close);
    join_within(planner, "the planner").await;
    join_within(lidar, "the LiDAR").await;
    if let Some(h) = recorder {
        // The record is closed properly, however long the queue takes to write.
        match tokio::task::spawn_blocking(move || h.join()).await {
            Ok(Ok(Ok(()))) => {}
            Ok(Ok(Err(e))) => run.set_fault(format!("flight record: {e}")),
            _ => run.set_fault("the recorder thread died".into()),
        }
    }
    let mut tot = run.tot;
    tot.duration_s = t;
    tot.setpoints_sent = run.link.setpoints_sent;
    tot.garbage_datagrams = run.link.garbage_datagrams;
    tot.foreign_datagrams = run.link.peer().foreign_datagrams;
    tot.foreign_messages = run.link.offboard().foreign_messages;
    tot.record_dropped = parts.recorder.as_ref().map_or(0, |r| r.dropped);
    tot.live_dropped = parts.live.take().map_or(0, |l| l.close().dropped_cycles);
    tot.final_phase = format!("{:?}", run.link.offboard().phase());
    tot.fault = run.fault.map(|(_, w)| w);
    Ok(tot)
}

async fn join_within(h: Option<std::thread::JoinHandle<()>>, what: &str) {
    let Some(h) = h else { return };
    let joined = tokio::task::spawn_blocking(move || h.join());
    if tokio::time::timeout(JOIN_WAIT, joined).await.is_err() {
        warn!(
            "{what} did not stop within {} ms: leaving it",
            JOIN_WAIT.as_millis()
        );
    }
}
