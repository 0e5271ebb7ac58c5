//! `morphoplan run`, the wall-clock daemon: clear errors for a bad endpoint and a port in
//! use, and the real binary against the simulated autopilot served on a loopback socket
//! (ephemeral port) in real time. The flight test checks the order of the link's events and
//! that setpoints arrived. It does not depend on how fast this machine is: it reads the
//! daemon's log until the daemon reports it is armed and flying, then stops it with SIGTERM
//! (its clean shutdown); a `--duration` of 120 s bounds it if that line never comes.

use morphoplan::config::Config;
use morphoplan::link::codec::{self, Framer};
use morphoplan::link::udp::{Endpoint, UdpLink};
use morphoplan::model::hover_state;
use morphoplan::sim::autopilot::{self, SimAutopilot};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphoplan"))
}

const SCAN: &str = concat!(
    "csv:",
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/scan_wall.csv"
);

#[test]
fn a_bad_endpoint_is_named() {
    let out = bin()
        .args([
            "run",
            "--lidar",
            SCAN,
            "--mavlink",
            "udp-listen:nowhere",
            "--duration",
            "1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad MAVLink endpoint \"udp-listen:nowhere\""),
        "{err}"
    );
}

#[test]
fn a_port_in_use_is_named() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap();
    let out = bin()
        .args([
            "run",
            "--lidar",
            SCAN,
            "--mavlink",
            &format!("udp-listen:{addr}"),
            "--duration",
            "1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("UDP address {addr} is already in use")),
        "{err}"
    );
}

/// Serves the simulated autopilot on `link` in real time until `stop`; returns it.
fn serve(mut link: UdpLink, stop: Arc<AtomicBool>) -> SimAutopilot {
    let cfg = Config::default();
    let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.2], 0.0));
    let mut framer = Framer::new(autopilot::SYSTEM_ID, codec::AUTOPILOT_COMPONENT_ID);
    let start = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        while let Some(d) = link.recv_timeout(Duration::from_millis(1)).unwrap() {
            for (h, m) in codec::decode_datagram(d) {
                ap.handle(&h, &m);
            }
        }
        while ap.time_s() < start.elapsed().as_secs_f64() {
            ap.advance();
        }
        for m in ap.drain_outbox() {
            link.send(&framer.frame(&m)).unwrap();
        }
    }
    ap
}

#[test]
fn the_daemon_reaches_offboard_and_arms_against_the_simulated_autopilot() {
    let link = UdpLink::open(&Endpoint::Listen(([127, 0, 0, 1], 0).into())).unwrap();
    let addr = link.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || serve(link, stop))
    };
    let mut child = bin()
        .args([
            "run",
            "--lidar",
            SCAN,
            "--mavlink",
            &format!("udp:{addr}"),
            "--duration",
            "120",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = String::new();
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        err.push_str(&line);
        err.push('\n');
        if line.contains("armed: flying") {
            let pid = child.id().to_string();
            let killed = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
            assert!(killed.success(), "kill -TERM {pid}");
        }
    }
    let out = child.wait_with_output().unwrap();
    stop.store(true, Ordering::Relaxed);
    let ap = server.join().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{err}\n{text}");
    assert!(out.status.success(), "{err}");
    let at = |s: &str| err.find(s).unwrap_or_else(|| panic!("no {s:?} in:\n{err}"));
    assert!(at("autopilot found") < at("streaming setpoints"));
    assert!(at("streaming setpoints") < at("OFFBOARD requested (try 1)"));
    assert!(at("OFFBOARD requested (try 1)") < at("OFFBOARD confirmed"));
    assert!(at("OFFBOARD confirmed") < at("arming (try 1)"));
    assert!(at("arming (try 1)") < at("armed: flying"));
    assert!(
        ap.armed() && ap.main_mode() == codec::PX4_MAIN_MODE_AUTO,
        "released to hold on exit"
    );
    // The stream's rate is checked on simulated time in tests/link_loopback.rs; on the wall
    // clock of a shared machine only its presence is.
    eprintln!(
        "setpoints at the autopilot: {} in {:.1} s",
        ap.setpoints_received,
        ap.time_s()
    );
    assert!(ap.setpoints_received > 0 && ap.setpoints_rejected == 0);
    assert!(text.contains("final phase Active"), "{text}");
}

#[test]
fn sitl_flies_open_field_through_the_link_and_prints_the_summary() {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/scenarios/open_field.toml"
    );
    let out = bin()
        .args(["sitl", scenario, "--json", "-"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("expectations: PASS"), "{text}");
    assert!(text.contains("link: OFFBOARD at 1.50 s"), "{text}");
    let json = &text[text.find("{\n").expect("json")..];
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(v["link"]["final_phase"], "Active");
    assert_eq!(v["metrics"]["reached_goal"], true);
}
