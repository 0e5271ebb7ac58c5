//! Two processes, as against PX4 SITL: `morphoplan sitl SCENARIO --mavlink … --lidar-pty …`
//! serves the simulated vehicle in real time (MAVLink over loopback UDP, its ray-cast LiDAR as
//! an RPLIDAR on a pty), and `morphoplan run` flies it.
//!
//! * Opted in (`link.request_offboard`, `link.arm`): from the ground, through narrow_window's
//!   slot with the arms folded, to the goal — with a 1.5 s LiDAR stall on the way, which the
//!   companion must hold through and fly on from.
//! * Neither set: the companion streams, and never asks for OFFBOARD or arms.
//!
//! The test follows the processes' logs and exits, so it waits for events, not for time; the
//! scenario's duration bounds each run. The figures the report asks for (setpoint rate and
//! jitter at the receiver, scan-to-setpoint latency, CPU and memory of `run`, LiDAR loss to
//! hold) are printed, not asserted.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphoplan"))
}

fn scenario(name: &str) -> String {
    format!(
        "{}/config/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn free_udp_port() -> u16 {
    let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    s.local_addr().unwrap().port()
}

/// Starts `sitl` and waits for its "serving" line; returns the child, that line, and its log
/// (a thread keeps reading it).
fn start_sitl(args: &[&str]) -> (Child, String, std::thread::JoinHandle<String>) {
    let mut child = bin()
        .arg("sitl")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let (mut head, mut serving) = (String::new(), String::new());
    for line in lines.by_ref() {
        let line = line.unwrap();
        head.push_str(&line);
        head.push('\n');
        if line.contains("serving the vehicle") {
            serving = line;
            break;
        }
    }
    assert!(!serving.is_empty(), "sitl did not start:\n{head}");
    let rest = std::thread::spawn(move || {
        let mut log = head;
        for line in lines.map_while(Result::ok) {
            log.push_str(&line);
            log.push('\n');
        }
        log
    });
    (child, serving, rest)
}

/// Starts `run`, collecting its stderr on a thread.
fn start_run(args: &[&str]) -> (Child, std::thread::JoinHandle<String>) {
    let mut child = bin()
        .arg("run")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let log = std::thread::spawn(move || {
        let mut s = String::new();
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            s.push_str(&line);
            s.push('\n');
        }
        s
    });
    (child, log)
}

fn stop(child: &Child) {
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
}

struct Flight {
    sitl_code: Option<i32>,
    sitl_out: String,
    sitl_log: String,
    run_code: Option<i32>,
    run_out: String,
    run_log: String,
}

/// Flies `sitl` + `run` until `sitl` ends, then stops `run`.
fn fly(sitl_args: &[&str], run_args: impl Fn(&str) -> Vec<String>) -> Flight {
    let (sitl, serving, sitl_log) = start_sitl(sitl_args);
    let args = run_args(&serving);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (run, run_log) = start_run(&args);
    let sitl_done = sitl.wait_with_output().unwrap();
    stop(&run);
    let run_done = run.wait_with_output().unwrap();
    Flight {
        sitl_code: sitl_done.status.code(),
        sitl_out: String::from_utf8_lossy(&sitl_done.stdout).into_owned(),
        sitl_log: sitl_log.join().unwrap(),
        run_code: run_done.status.code(),
        run_out: String::from_utf8_lossy(&run_done.stdout).into_owned(),
        run_log: run_log.join().unwrap(),
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphoplan-2p-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json_of(out: &str) -> serde_json::Value {
    serde_json::from_str(&out[out.find("{\n").expect("json")..]).expect("json")
}

#[test]
fn opted_in_the_companion_flies_narrow_window_from_the_ground_to_the_goal_folded() {
    let dir = tmp("optin");
    let pty = dir.join("ttyLIDAR");
    let conf = dir.join("optin.toml");
    std::fs::write(&conf, "[link]\nrequest_offboard = true\narm = true\n").unwrap();
    let port = free_udp_port();
    let (nw, pty_s, conf_s) = (
        scenario("narrow_window"),
        pty.display().to_string(),
        conf.display().to_string(),
    );
    let f = fly(
        &[
            &nw,
            "--mavlink",
            &format!("udpout:127.0.0.1:{port}"),
            "--lidar-pty",
            &pty_s,
            "--lidar-outage",
            "7.0:8.5",
            "--json",
            "-",
        ],
        |_| {
            let mavlink = format!("udpin:127.0.0.1:{port}");
            let lidar = format!("rplidar:{pty_s}");
            [
                "--lidar",
                &lidar,
                "--mavlink",
                &mavlink,
                "--reference",
                &nw,
                "--config",
                &conf_s,
                "--duration",
                "60",
            ]
            .map(String::from)
            .to_vec()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "--- sitl\n{}{}\n--- run\n{}{}",
        f.sitl_log, f.sitl_out, f.run_log, f.run_out
    );
    assert_eq!(
        f.sitl_code,
        Some(0),
        "the scenario's expectations (goal, folded) were not met"
    );
    let v = json_of(&f.sitl_out);
    assert_eq!(v["metrics"]["reached_goal"], true);
    assert_eq!(v["metrics"]["collided"], false);
    assert!(
        v["metrics"]["max_joint_angle_rad"].as_f64().unwrap() > 1.0,
        "folded"
    );
    let s = &v["served"];
    assert!(
        s["airborne_at_s"].as_f64().is_some(),
        "took off from the ground"
    );
    assert!(s["arm_requests"].as_u64().unwrap() >= 1 && s["mode_requests"].as_u64().unwrap() >= 1);
    assert_eq!(s["setpoints_rejected"], 0);
    assert!(
        s["hold_after_lidar_outage_s"].as_f64().is_some(),
        "no hold in the LiDAR stall"
    );
    assert!(
        f.run_log.contains("HOLD (LiDAR scan stale)")
            && f.run_log.contains("planning from where the vehicle is")
    );
    assert_eq!(f.run_code, Some(0), "{}", f.run_log);
    eprintln!(
        "MEASURED: setpoints at the receiver {:.2} Hz, interval p50 {:.1} / p99 {:.1} / max {:.1} ms, \
         jitter (std) {:.2} ms; LiDAR stall → HOLD at the receiver {:.3} s\n{}",
        s["setpoint_rate_hz"].as_f64().unwrap(),
        s["setpoint_interval_ms_p50"].as_f64().unwrap(),
        s["setpoint_interval_ms_p99"].as_f64().unwrap(),
        s["setpoint_interval_ms_max"].as_f64().unwrap(),
        s["setpoint_jitter_ms"].as_f64().unwrap(),
        s["hold_after_lidar_outage_s"].as_f64().unwrap(),
        f.run_out.trim()
    );
}

#[test]
fn with_neither_set_the_companion_streams_and_never_arms() {
    let dir = tmp("default");
    let pty_s = dir.join("ttyLIDAR").display().to_string();
    let nw = scenario("narrow_window");
    // The other arrangement: sitl listens (udpin, an ephemeral port), run sends (udpout).
    let f = fly(
        &[
            &nw,
            "--mavlink",
            "udpin:127.0.0.1:0",
            "--lidar-pty",
            &pty_s,
            "--duration",
            "8",
            "--json",
            "-",
        ],
        |serving| {
            let addr = serving
                .split("on UDP ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .expect("the sitl's address")
                .to_string();
            let (mavlink, lidar) = (format!("udpout:{addr}"), format!("rplidar:{pty_s}"));
            [
                "--lidar",
                &lidar,
                "--mavlink",
                &mavlink,
                "--reference",
                &nw,
                "--duration",
                "60",
            ]
            .map(String::from)
            .to_vec()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "--- sitl\n{}{}\n--- run\n{}{}",
        f.sitl_log, f.sitl_out, f.run_log, f.run_out
    );
    let v = json_of(&f.sitl_out);
    let s = &v["served"];
    assert_eq!(s["ended_by"], "the time limit");
    assert_eq!(
        (s["mode_requests"].as_u64(), s["arm_requests"].as_u64()),
        (Some(0), Some(0))
    );
    assert!(
        s["armed_at_s"].is_null() && s["airborne_at_s"].is_null(),
        "{s}"
    );
    assert!(
        s["setpoints_received"].as_u64().unwrap() > 100,
        "it streams: {s}"
    );
    assert!(f
        .run_log
        .contains("streaming setpoints that follow the vehicle"));
    assert_eq!(
        f.sitl_code,
        Some(1),
        "the goal is not reached: nobody flies"
    );
    assert_eq!(f.run_code, Some(0), "{}", f.run_log);
}
