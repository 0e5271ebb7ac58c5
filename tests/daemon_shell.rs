//! The tokio shell's fault path, in-process: a planner that panics on its fifth job in
//! OFFBOARD, while the daemon flies (opted in) the simulated autopilot served over loopback
//! UDP in real time.
//! The panic must hold the vehicle (a HOLD STATUSTEXT, setpoints at rest), then end the run
//! with a fault (the CLI exits 1) after asking the autopilot for AUTO.LOITER. The test waits
//! for the run to end; a watchdog bounds it if the fault is never seen.
//! Then the planner dispatch: 10 Hz on the newest scan, never a stale one, and a failing
//! planner restarted cold once a second.

use mavlink::dialects::common::MavMessage;
use morphoplan::config::Config;
use morphoplan::daemon::lidar_feed::LidarFeed;
use morphoplan::daemon::planner::{Job, PlanWorker, PlannerThread};
use morphoplan::daemon::recorder::{RecordSink, RecorderThread};
use morphoplan::daemon::shell::{self, Options, Parts};
use morphoplan::daemon::status::Totals;
use morphoplan::daemon::transport::Transport;
use morphoplan::lidar::source::ScanStream;
use morphoplan::link::codec::{self, Framer};
use morphoplan::link::udp::UdpLink;
use morphoplan::link::Endpoint;
use morphoplan::model::hover_state;
use morphoplan::mpc::Clock;
use morphoplan::perception::Scan;
use morphoplan::pipeline::{Cycle, PlanStage};
use morphoplan::sim::autopilot::{self, SimAutopilot};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The real pipeline, until its fifth job in OFFBOARD.
struct PanicsOnFifth {
    inner: PlanStage,
    jobs: Option<usize>,
}

impl PlanWorker for PanicsOnFifth {
    fn plan(&mut self, job: &Job, clock: &dyn Clock) -> Cycle {
        if job.new_session {
            self.jobs = Some(0);
        }
        if let Some(n) = self.jobs.as_mut() {
            *n += 1;
            assert!(*n < 5, "planted planner panic");
        }
        self.inner.plan(job, clock)
    }
}

fn open_room() -> Scan {
    let angles_rad: Vec<f64> = (0..400)
        .map(|i| f64::from(i) * std::f64::consts::TAU / 400.0)
        .collect();
    Scan {
        stamp_s: 0.0,
        ranges_m: vec![6.0; 400],
        angles_rad,
        quality: None,
    }
}

#[derive(Default)]
struct Seen {
    /// (wall s, vx) of setpoints, and the wall times of HOLD texts.
    setpoints: Vec<(f64, f32)>,
    fault_hold_s: Option<f64>,
    main_mode: u8,
}

fn serve(mut link: UdpLink, stop: Arc<AtomicBool>, seen: Arc<Mutex<Seen>>, t0: Instant) {
    let mut ap = SimAutopilot::new(&Config::default(), hover_state([0.0, 0.0, -1.2], 0.0));
    let mut framer = Framer::new(autopilot::SYSTEM_ID, codec::AUTOPILOT_COMPONENT_ID);
    while !stop.load(Ordering::Relaxed) {
        while let Some((d, _)) = link.recv_timeout(Duration::from_millis(1)).unwrap() {
            for (h, m) in codec::decode_datagram(d) {
                let t = t0.elapsed().as_secs_f64();
                let mut s = seen.lock().unwrap();
                match &m {
                    MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => s.setpoints.push((t, p.vx)),
                    MavMessage::STATUSTEXT(x)
                        if x.text.to_str().is_ok_and(|x| x.contains("daemon fault")) =>
                    {
                        s.fault_hold_s.get_or_insert(t);
                    }
                    _ => {}
                }
                ap.handle(&h, &m);
            }
        }
        while ap.time_s() < t0.elapsed().as_secs_f64() {
            ap.advance();
        }
        for m in ap.drain_outbox() {
            link.send(&framer.frame(&m)).unwrap();
        }
        seen.lock().unwrap().main_mode = ap.main_mode();
    }
}

/// A run of the shell against the simulated autopilot on loopback UDP, flying `scans` (played
/// at `cfg.lidar.rate_hz`) with `worker`; returns the totals and what the autopilot saw.
/// Without a `duration_s` a watchdog sends the process SIGTERM after 60 s, so a run that
/// never ends by itself fails instead of hanging.
fn fly(
    cfg: &Config,
    worker: impl PlanWorker,
    recorder: Option<Box<dyn RecordSink>>,
    scans: usize,
    (epoch, duration_s): (Instant, Option<f64>),
) -> (Totals, Arc<Mutex<Seen>>) {
    let ap_link = UdpLink::open(&Endpoint::UdpIn(([127, 0, 0, 1], 0).into())).unwrap();
    let ap_addr = ap_link.local_addr().unwrap();
    let (stop, seen, t0) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(Mutex::new(Seen::default())),
        Instant::now(),
    );
    let server = {
        let (stop, seen) = (stop.clone(), seen.clone());
        std::thread::spawn(move || serve(ap_link, stop, seen, t0))
    };
    let done = Arc::new(AtomicBool::new(false));
    let watchdog = duration_s.is_none().then(|| {
        let done = done.clone();
        std::thread::spawn(move || {
            let until = Instant::now() + Duration::from_secs(60);
            while !done.load(Ordering::Relaxed) && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(50));
            }
            if !done.load(Ordering::Relaxed) {
                let pid = std::process::id().to_string();
                let _ = std::process::Command::new("kill")
                    .args(["-TERM", &pid])
                    .status();
            }
        })
    });
    let ep = Endpoint::UdpOut(ap_addr.to_string());
    let totals = run_shell(cfg, &ep, worker, recorder, scans, (epoch, duration_s));
    done.store(true, Ordering::Relaxed);
    // Let the released mode reach the autopilot.
    let until = Instant::now() + Duration::from_secs(2);
    while seen.lock().unwrap().main_mode != codec::PX4_MAIN_MODE_AUTO && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::Relaxed);
    server.join().unwrap();
    if let Some(w) = watchdog {
        w.join().unwrap();
    }
    eprintln!("{totals:?}");
    (totals, seen)
}

/// The shell on its own runtime, its MAVLink on `ep`, `scans` revolutions of the open room.
fn run_shell(
    cfg: &Config,
    ep: &Endpoint,
    worker: impl PlanWorker,
    recorder: Option<Box<dyn RecordSink>>,
    scans: usize,
    (epoch, duration_s): (Instant, Option<f64>),
) -> Totals {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (transport, peer) = rt.block_on(Transport::open(ep)).unwrap();
    let scans = ScanStream::Buffered(std::iter::repeat_n(open_room(), scans).collect());
    let parts = Parts {
        transport,
        peer,
        lidar: LidarFeed::spawn(scans, cfg.lidar.clone(), "test".into(), epoch).unwrap(),
        planner: PlannerThread::spawn(worker).unwrap(),
        recorder: recorder.map(|r| RecorderThread::spawn(r).unwrap()),
        live: None,
    };
    let opts = Options { epoch, duration_s };
    rt.block_on(shell::run(cfg, parts, opts)).unwrap()
}

/// The link may request OFFBOARD and arm: the tests fly plans.
fn flying_config() -> Config {
    let mut cfg = Config::default();
    (cfg.link.request_offboard, cfg.link.arm) = (true, true);
    cfg
}

/// The run has no `--duration`: only the fault may end it (a deadline in the past, or none
/// kept, would end it at once without one).
#[test]
fn a_panic_in_the_planner_holds_the_vehicle_then_ends_the_run_with_a_fault() {
    let cfg = flying_config();
    let worker = PanicsOnFifth {
        inner: PlanStage::new(&cfg, &cfg, None),
        jobs: None,
    };
    let (totals, seen) = fly(&cfg, worker, None, 600, (Instant::now(), None));
    let s = seen.lock().unwrap();
    let held = assert_fault_held_and_released(&totals, &s, "planner");
    let after: Vec<f32> = s
        .setpoints
        .iter()
        .filter(|(t, _)| *t > held)
        .map(|(_, v)| *v)
        .collect();
    assert!(
        !after.is_empty() && after.iter().all(|v| *v == 0.0),
        "held at rest: {after:?}"
    );
}

/// The run ended with a fault naming `what`, the autopilot was told of the hold, then
/// released to AUTO.LOITER; returns when the hold's STATUSTEXT arrived.
fn assert_fault_held_and_released(totals: &Totals, s: &Seen, what: &str) -> f64 {
    assert!(
        totals.fault.as_deref().is_some_and(|f| f.contains(what)),
        "{totals:?}"
    );
    assert_eq!(
        s.main_mode,
        codec::PX4_MAIN_MODE_AUTO,
        "released to AUTO.LOITER"
    );
    s.fault_hold_s.expect("no HOLD (daemon fault) STATUSTEXT")
}

/// What the shell handed the planner, per job.
#[derive(Debug, Clone, Copy)]
struct JobSeen {
    /// The job's time and its scan's arrival, s since the run's epoch.
    t_s: f64,
    received_s: f64,
    new_session: bool,
    /// When the worker returned it, on the same epoch.
    done_s: f64,
}

type Jobs = Arc<Mutex<Vec<JobSeen>>>;

/// The real pipeline, recording its jobs, taking at least `slow_s` a job (a slower computer);
/// from the `fail_from`-th job of the first session on its input is rejected (a state that is
/// not finite), so the link holds for a failing planner.
struct Recording {
    inner: PlanStage,
    jobs: Jobs,
    in_session: Option<usize>,
    fail_from: usize,
    slow_s: f64,
    epoch: Instant,
}

impl Recording {
    fn new(cfg: &Config, fail_from: usize, slow_s: f64, epoch: Instant) -> (Self, Jobs) {
        let jobs = Jobs::default();
        let w = Self {
            inner: PlanStage::new(cfg, cfg, None),
            jobs: jobs.clone(),
            in_session: None,
            fail_from,
            slow_s,
            epoch,
        };
        (w, jobs)
    }
}

impl PlanWorker for Recording {
    fn plan(&mut self, job: &Job, clock: &dyn Clock) -> Cycle {
        if job.new_session && self.in_session.is_none() {
            self.in_session = Some(0);
        }
        let mut input = job.clone();
        if let Some(n) = self.in_session.as_mut() {
            *n += 1;
            if *n >= self.fail_from {
                input.state[0] = f64::NAN;
            }
        }
        let c = self.inner.plan(&input, clock);
        let until = job.t_s + self.slow_s;
        while self.epoch.elapsed().as_secs_f64() < until {
            std::thread::sleep(Duration::from_millis(2));
        }
        self.jobs.lock().unwrap().push(JobSeen {
            t_s: job.t_s,
            received_s: job.scan_received_s,
            new_session: job.new_session,
            done_s: self.epoch.elapsed().as_secs_f64(),
        });
        c
    }
}

/// Every cycle the planner finished is counted (the last job may still be out at the end).
fn assert_cycles_counted(totals: &Totals, jobs: &[JobSeen]) {
    let n = jobs.len() as u64;
    assert!(
        totals.cycles == n || totals.cycles + 1 == n,
        "{} cycles counted for {n} jobs",
        totals.cycles
    );
}

/// Revolutions every 0.77 s, each fresh for 0.6 s (`safety.scan_timeout_s`): the shell plans
/// at 10 Hz on the newest one while it is fresh (several jobs a revolution, not only one at
/// its arrival) and never on one older than the timeout, in flight or in the hold it causes.
/// The revolutions drift against the 10 Hz tick (0.03 s a turn), so some tick falls just
/// after a revolution's job: it must wait for the jobs' spacing.
#[test]
fn the_shell_replans_the_newest_scan_at_ten_hertz_and_never_a_stale_one() {
    let mut cfg = flying_config();
    cfg.lidar.rate_hz = 1.3;
    cfg.safety.scan_timeout_s = 0.6;
    let epoch = Instant::now();
    let (worker, jobs) = Recording::new(&cfg, usize::MAX, 0.0, epoch);
    let (sink, recorded) = Counting::sink(usize::MAX);
    let (totals, _) = fly(&cfg, worker, Some(sink), 100, (epoch, Some(8.0)));
    assert!(totals.fault.is_none(), "{totals:?}");
    let jobs = jobs.lock().unwrap();
    assert!(jobs.len() >= 10, "{} jobs", jobs.len());
    assert_cycles_counted(&totals, &jobs);
    // Every finished cycle reached the record (or was counted as dropped).
    let recorded = *recorded.lock().unwrap() as u64;
    assert_eq!(
        recorded + totals.record_dropped,
        totals.cycles,
        "{totals:?}"
    );
    for j in jobs.iter() {
        assert!(
            j.t_s - j.received_s <= cfg.safety.scan_timeout_s,
            "a job at {:.3} s on a scan received at {:.3} s",
            j.t_s,
            j.received_s
        );
    }
    // A tick's job never follows a revolution's job (or the reverse) at once.
    for w in jobs.windows(2) {
        assert!(
            w[1].t_s - w[0].t_s >= 0.05,
            "jobs at {:.3} and {:.3} s",
            w[0].t_s,
            w[1].t_s
        );
    }
    let most_per_scan = jobs
        .chunk_by(|a, b| a.received_s == b.received_s)
        .map(<[_]>::len)
        .max()
        .unwrap();
    assert!(
        most_per_scan >= 4,
        "at most {most_per_scan} jobs on one revolution: {jobs:?}"
    );
}

/// A planner that keeps failing holds the vehicle and is restarted cold (`new_session`) once
/// a second, not every cycle and not never. It takes 0.15 s a job, longer than the 10 Hz
/// tick: no job is handed over before the one before it came back, and the plans it made
/// before failing reached the autopilot 0.15 s or more after their scans. A record that
/// cannot be closed at the end is a fault named after the record.
#[test]
fn a_failing_planner_is_restarted_cold_once_a_second() {
    let cfg = flying_config();
    let epoch = Instant::now();
    let (worker, jobs) = Recording::new(&cfg, 3, 0.15, epoch);
    // Its record cannot be closed at the end: that, and only that, is the run's fault.
    let (sink, _) = Counting::failing_to_close(usize::MAX, Some("disk full"));
    let (totals, _) = fly(&cfg, worker, Some(sink), 600, (epoch, Some(10.0)));
    assert_eq!(
        totals.fault.as_deref(),
        Some("flight record: disk full"),
        "{totals:?}"
    );
    let jobs = jobs.lock().unwrap();
    assert_cycles_counted(&totals, &jobs);
    // From a revolution's arrival to the first setpoint of the plan made on it: the planner's
    // 0.15 s at least, and no more than the scan's timeout (0.3 s), the planner and a
    // setpoint period or so.
    let latency = &totals.scan_to_setpoint_ms;
    assert!(
        !latency.is_empty() && latency.iter().all(|l| (150.0..900.0).contains(l)),
        "scan to setpoint: {latency:?} ms"
    );
    for w in jobs.windows(2) {
        assert!(
            w[1].t_s >= w[0].done_s,
            "a job at {:.3} s while the one before ran until {:.3} s",
            w[1].t_s,
            w[0].done_s
        );
    }
    let first = jobs.iter().position(|j| j.new_session).expect("no session");
    let failing = &jobs[(first + 3).min(jobs.len())..];
    let resets: Vec<f64> = failing
        .iter()
        .filter(|j| j.new_session)
        .map(|j| j.t_s)
        .collect();
    assert!(
        resets.len() >= 3 && failing.len() > 2 * resets.len(),
        "{} cold restarts in {} failing jobs: {resets:?}",
        resets.len(),
        failing.len()
    );
    for w in resets.windows(2) {
        assert!(
            w[1] - w[0] >= 1.0,
            "restarts {:.3} s apart: {resets:?}",
            w[1] - w[0]
        );
    }
}

/// A record that counts its cycles and dies (panics) on its `die_at`-th, or cannot be
/// closed (`close_error`).
struct Counting {
    cycles: Arc<Mutex<usize>>,
    die_at: usize,
    close_error: Option<String>,
}

impl Counting {
    fn sink(die_at: usize) -> (Box<dyn RecordSink>, Arc<Mutex<usize>>) {
        Self::failing_to_close(die_at, None)
    }

    fn failing_to_close(
        die_at: usize,
        close_error: Option<&str>,
    ) -> (Box<dyn RecordSink>, Arc<Mutex<usize>>) {
        let cycles = Arc::new(Mutex::new(0));
        let sink = Self {
            cycles: cycles.clone(),
            die_at,
            close_error: close_error.map(str::to_string),
        };
        (Box::new(sink), cycles)
    }
}

impl RecordSink for Counting {
    fn cycle(&mut self, _: &Cycle) {
        let n = {
            let mut n = self.cycles.lock().unwrap();
            *n += 1;
            *n
        };
        assert!(n < self.die_at, "planted recorder death");
    }

    fn finish(self: Box<Self>) -> Result<(), String> {
        self.close_error.map_or(Ok(()), Err)
    }
}

/// A recorder that dies mid-flight is a fault: the vehicle is held, then released to
/// AUTO.LOITER, and the run ends with the fault named.
#[test]
fn a_recorder_that_dies_mid_flight_holds_the_vehicle_and_ends_the_run() {
    let cfg = flying_config();
    let epoch = Instant::now();
    let (worker, _) = Recording::new(&cfg, usize::MAX, 0.0, epoch);
    let (sink, recorded) = Counting::sink(20);
    let (totals, seen) = fly(&cfg, worker, Some(sink), 600, (epoch, None));
    assert_eq!(*recorded.lock().unwrap(), 20);
    assert_fault_held_and_released(&totals, &seen.lock().unwrap(), "recorder");
}

/// `udpout:` to an autopilot that is not up yet (nobody on the port, which answers the
/// daemon's HEARTBEATs with ICMP "port unreachable"): no fault, the daemon waits for it until
/// the run's end, and the planner never runs.
#[test]
fn an_autopilot_that_is_not_up_yet_is_waited_for_not_a_fault() {
    let closed = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = closed.local_addr().unwrap();
    drop(closed);
    let cfg = flying_config();
    let ep = Endpoint::UdpOut(addr.to_string());
    let worker = PlanStage::new(&cfg, &cfg, None);
    let totals = run_shell(&cfg, &ep, worker, None, 100, (Instant::now(), Some(3.0)));
    assert!(totals.fault.is_none(), "{totals:?}");
    assert_eq!(totals.final_phase, "WaitingForAutopilot", "{totals:?}");
    assert_eq!(totals.cycles, 0, "{totals:?}");
}
