//! The tokio shell's fault path, in-process: a planner that panics on its fifth job in
//! OFFBOARD, while the daemon flies (opted in) the simulated autopilot served over loopback
//! UDP in real time.
//! The panic must hold the vehicle (a HOLD STATUSTEXT, setpoints at rest), then end the run
//! with a fault (the CLI exits 1) after asking the autopilot for AUTO.LOITER. The test waits
//! for the run to end; `duration_s` bounds it if the fault is never seen.

use mavlink::dialects::common::MavMessage;
use morphoplan::config::Config;
use morphoplan::daemon::lidar_feed::LidarFeed;
use morphoplan::daemon::planner::{Job, PlanWorker, PlannerThread};
use morphoplan::daemon::shell::{self, Options, Parts};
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

#[test]
fn a_panic_in_the_planner_holds_the_vehicle_then_ends_the_run_with_a_fault() {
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
    let mut cfg = Config::default();
    (cfg.link.request_offboard, cfg.link.arm) = (true, true);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let epoch = Instant::now();
    let ep = Endpoint::UdpOut(ap_addr.to_string());
    let (transport, peer) = rt.block_on(Transport::open(&ep)).unwrap();
    let scans = ScanStream::Buffered(std::iter::repeat_n(open_room(), 600).collect());
    let parts = Parts {
        transport,
        peer,
        lidar: LidarFeed::spawn(scans, cfg.lidar.clone(), "test".into(), epoch).unwrap(),
        planner: PlannerThread::spawn(PanicsOnFifth {
            inner: PlanStage::new(&cfg, &cfg, None),
            jobs: None,
        })
        .unwrap(),
        recorder: None,
        live: None,
    };
    let opts = Options {
        epoch,
        duration_s: Some(30.0),
    };
    let totals = rt.block_on(shell::run(&cfg, parts, opts)).unwrap();
    // Let the released mode reach the autopilot.
    let until = Instant::now() + Duration::from_secs(2);
    while seen.lock().unwrap().main_mode != codec::PX4_MAIN_MODE_AUTO && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::Relaxed);
    server.join().unwrap();
    let s = seen.lock().unwrap();
    eprintln!("{totals:?}");
    assert!(
        totals
            .fault
            .as_deref()
            .is_some_and(|f| f.contains("planner")),
        "{totals:?}"
    );
    let held = s.fault_hold_s.expect("no HOLD (daemon fault) STATUSTEXT");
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
    assert_eq!(
        s.main_mode,
        codec::PX4_MAIN_MODE_AUTO,
        "released to AUTO.LOITER"
    );
}
