//! `morphoplan run`, the tokio daemon, as a real process: clear errors at start (exit 2) for a
//! bad endpoint, a port in use and a LiDAR device that is not there; and one flight over a
//! serial MAVLink line (a pseudo-terminal) against the simulated autopilot served by this
//! test in real time, with the RPLIDAR emulator on another pty. The flight opts in
//! (`request_offboard`, `arm`), reaches OFFBOARD and flies plans; then the LiDAR is unplugged
//! (its pty closed) — the daemon must brake to a hold — and plugged back under the same path —
//! it must reconnect and fly plans again; SIGTERM then stops it cleanly, releasing the
//! autopilot to AUTO.LOITER. The test follows the daemon's log line by line, so it waits for
//! events, not for time; `--duration 90` bounds it if an event never comes. Times are printed,
//! not asserted. Then the serial transport alone: a line whose far end closes is an error,
//! and a dropped transport lets its line go. Last, a second signal while the daemon is stopping
//! ends it at once, even when its flight record cannot be written.

use mavlink::dialects::common::MavMessage;
use morphoplan::config::Config;
use morphoplan::lidar::emulator::pty::PtyEmulator;
use morphoplan::lidar::emulator::EmulatorConfig;
use morphoplan::lidar::rplidar::Request;
use morphoplan::link::codec::{self, Framer};
use morphoplan::link::stream::StreamDecoder;
use morphoplan::model::hover_state;
use morphoplan::perception::Scan;
use morphoplan::sim::autopilot::{self, SimAutopilot};
use serialport::{SerialPort, TTYPort};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_morphoplan"))
}

const SCAN: &str = concat!(
    "csv:",
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/scan_wall.csv"
);

fn run_err(args: &[&str]) -> (Option<i32>, String) {
    let out = bin().arg("run").args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_bad_endpoint_is_named_and_the_old_words_say_what_replaced_them() {
    for (ep, want) in [
        ("udpin:nowhere", "bad MAVLink endpoint \"udpin:nowhere\""),
        ("udp-listen:0.0.0.0:14540", "now udpin:/udpout:"),
        ("serial:/dev/ttyS1", "has no :BAUD"),
    ] {
        let (code, err) = run_err(&["--lidar", SCAN, "--mavlink", ep, "--duration", "1"]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(want), "{ep}: {err}");
    }
}

#[test]
fn a_port_in_use_is_named() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap();
    let ep = format!("udpin:{addr}");
    let (code, err) = run_err(&["--lidar", SCAN, "--mavlink", &ep, "--duration", "1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!("UDP address {addr} is already in use")),
        "{err}"
    );
}

#[test]
fn a_missing_lidar_or_serial_device_is_an_error_at_start() {
    let (code, err) = run_err(&[
        "--lidar",
        "rplidar:/dev/nonexistent-lidar",
        "--duration",
        "1",
        "--mavlink",
        "udpin:127.0.0.1:0",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/dev/nonexistent-lidar"), "{err}");
    let (code, err) = run_err(&[
        "--lidar",
        SCAN,
        "--mavlink",
        "serial:/dev/nonexistent-tty:921600",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("cannot open /dev/nonexistent-tty at 921600"),
        "{err}"
    );
}

/// A 3 m × 2 m room, 400 beams: the emulator's revolution.
fn room() -> Scan {
    let angles_rad: Vec<f64> = (0..400)
        .map(|i| f64::from(i) * std::f64::consts::TAU / 400.0)
        .collect();
    let ranges_m = angles_rad
        .iter()
        .map(|a| {
            let (s, c) = a.sin_cos();
            (1.5 / c.abs()).min(1.0 / s.abs())
        })
        .collect();
    Scan {
        stamp_s: 0.0,
        angles_rad,
        ranges_m,
        quality: None,
    }
}

/// What the served autopilot saw.
#[derive(Default)]
struct Seen {
    /// (wall time s, vx, x) of each setpoint received.
    setpoints: Vec<(f64, f32, f32)>,
    /// Wall times of the companion's HOLD STATUSTEXTs.
    holds: Vec<f64>,
    main_mode: u8,
    armed: bool,
}

/// Serves the simulated autopilot on the pty master in real time until `stop`.
fn serve(mut port: TTYPort, stop: Arc<AtomicBool>, seen: Arc<Mutex<Seen>>, t0: Instant) {
    let cfg = Config::default();
    let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.2], 0.0));
    let mut framer = Framer::new(autopilot::SYSTEM_ID, codec::AUTOPILOT_COMPONENT_ID);
    let mut dec = StreamDecoder::new();
    port.set_timeout(Duration::from_millis(1)).unwrap();
    let mut buf = [0u8; 4096];
    let mut msgs = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        if let Ok(n) = port.read(&mut buf) {
            dec.feed(&buf[..n], &mut msgs);
        }
        for (h, m) in msgs.drain(..) {
            let t = t0.elapsed().as_secs_f64();
            match &m {
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => {
                    seen.lock().unwrap().setpoints.push((t, p.vx, p.x));
                }
                MavMessage::STATUSTEXT(s) if s.text.to_str().is_ok_and(|t| t.contains("HOLD")) => {
                    seen.lock().unwrap().holds.push(t);
                }
                _ => {}
            }
            ap.handle(&h, &m);
        }
        while ap.time_s() < t0.elapsed().as_secs_f64() {
            ap.advance();
        }
        for m in ap.drain_outbox() {
            let _ = port.write_all(&framer.frame(&m));
        }
        let mut s = seen.lock().unwrap();
        (s.main_mode, s.armed) = (ap.main_mode(), ap.armed());
    }
}

fn lidar_on(link: &PathBuf) -> PtyEmulator {
    let emu = PtyEmulator::spawn(EmulatorConfig::default(), &[room()], 1.0).expect("pty");
    let _ = std::fs::remove_file(link);
    std::os::unix::fs::symlink(emu.path(), link).expect("symlink");
    emu
}

/// The setpoint rate of a status line, `setpoints R Hz`.
fn setpoint_rate(line: &str) -> Option<f64> {
    let rest = &line[line.find("  setpoints ")? + 12..];
    rest.split_whitespace().next()?.parse().ok()
}

/// The LiDAR counts of a status line, `lidar N ok / M rejected / S sessions`: (N, S).
fn lidar_counts(line: &str) -> Option<(u64, u64)> {
    let rest = &line[line.find("  lidar ")? + 8..];
    let words: Vec<&str> = rest.split_whitespace().collect();
    match words.as_slice() {
        [ok, "ok", "/", _, "rejected", "/", sessions, "sessions", ..] => {
            Some((ok.parse().ok()?, sessions.parse().ok()?))
        }
        _ => None,
    }
}

#[test]
fn over_a_serial_line_it_flies_holds_when_the_lidar_is_unplugged_and_resumes() {
    let dir = std::env::temp_dir().join(format!("morphoplan-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lidar_path = dir.join("ttyLIDAR");
    let conf = dir.join("optin.toml");
    std::fs::write(&conf, "[link]\nrequest_offboard = true\narm = true\n").unwrap();
    let mut emu = Some(lidar_on(&lidar_path));
    let (master, slave) = TTYPort::pair().expect("pty");
    let tty = slave.name().expect("pty path");
    let (stop, seen, t0) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(Mutex::new(Seen::default())),
        Instant::now(),
    );
    let server = {
        let (stop, seen) = (stop.clone(), seen.clone());
        std::thread::spawn(move || serve(master, stop, seen, t0))
    };
    let mut child = bin()
        .args([
            "run",
            "--lidar",
            &format!("rplidar:{}", lidar_path.display()),
        ])
        .args([
            "--mavlink",
            &format!("serial:{tty}:921600"),
            "--duration",
            "90",
        ])
        .args(["--config", conf.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id().to_string();
    let mut log = String::new();
    let (mut unplugged_at, mut held_at, mut stop_sent) = (None, None, None);
    let mut resumed = false;
    let mut silence_warnings = Vec::new();
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        log.push_str(&line);
        log.push('\n');
        let t = t0.elapsed().as_secs_f64();
        if line.contains("flying plans from the measured state") && unplugged_at.is_none() {
            // Let a few plans fly, then pull the LiDAR out.
            std::thread::sleep(Duration::from_millis(500));
            emu.take().unwrap().stop().expect("emulator");
            unplugged_at = Some(t0.elapsed().as_secs_f64());
        }
        if line.contains("HOLD (LiDAR scan stale)") && held_at.is_none() {
            held_at = Some(t);
        }
        // Plugged in again once the LiDAR thread has warned of the silence (after 1 s).
        if line.contains("holding until it is back") && held_at.is_some() && emu.is_none() {
            silence_warnings.push(line.clone());
            emu = Some(lidar_on(&lidar_path));
        }
        if line.contains("planning from where the vehicle is") && held_at.is_some() && !resumed {
            resumed = true;
        }
        // Stop once a status line counts the second LiDAR session (the re-plugged device)
        // with revolutions delivered: the counts the daemon reads from its LiDAR thread.
        let counted = lidar_counts(&line).is_some_and(|(ok, sessions)| ok > 0 && sessions >= 2);
        if resumed && counted && stop_sent.is_none() {
            let ok = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
            assert!(ok.success());
            stop_sent = Some(Instant::now());
        }
    }
    let out = child.wait_with_output().unwrap();
    let exit_s = stop_sent.map(|t| t.elapsed().as_secs_f64());
    stop.store(true, Ordering::Relaxed);
    server.join().unwrap();
    drop(slave);
    // What the re-plugged device was last told, after the daemon exited: its scan stopped
    // and its motor off (the LiDAR thread was told to stop and closed its session).
    let requests = emu
        .take()
        .expect("the LiDAR is plugged in")
        .stop()
        .expect("emulator");
    let tail: Vec<_> = requests.iter().rev().take(2).rev().cloned().collect();
    let _ = std::fs::remove_dir_all(&dir);
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{log}\n{text}");
    assert_eq!(out.status.code(), Some(0), "{log}");
    let at = |s: &str| log.find(s).unwrap_or_else(|| panic!("no {s:?} in:\n{log}"));
    assert!(at("autopilot found") < at("streaming setpoints that follow"));
    assert!(at("OFFBOARD requested (try 1)") < at("OFFBOARD confirmed"));
    assert!(at("arming (try 1)") < at("flying plans from the measured state"));
    assert!(at("flying plans from the measured state") < at("HOLD (LiDAR scan stale)"));
    let (unplugged, held) = (
        unplugged_at.expect("never unplugged"),
        held_at.expect("never held"),
    );
    // The hold's STATUSTEXT goes out with its first held setpoint; the setpoints after it
    // are at rest.
    let s = seen.lock().unwrap();
    let first_hold = s
        .holds
        .iter()
        .find(|t| **t > unplugged)
        .map(|t| t - unplugged);
    let hold_t = unplugged + first_hold.expect("no HOLD STATUSTEXT at the autopilot");
    assert!(s
        .setpoints
        .iter()
        .filter(|(t, _, _)| *t > hold_t + 0.01 && *t < hold_t + 0.5)
        .all(|(_, vx, _)| *vx == 0.0));
    eprintln!(
        "LiDAR unplugged → HOLD logged after {:.3} s, first held setpoint at the autopilot after \
         {first_hold:?} s; SIGTERM → exit {exit_s:?} s",
        held - unplugged
    );
    assert!(resumed, "never resumed after the LiDAR came back");
    // The silence was warned of once, after a second of it, and its end was logged.
    let unplugged_log = &log[at("HOLD (LiDAR scan stale)")..];
    assert_eq!(
        unplugged_log.matches("holding until it is back").count(),
        1,
        "{unplugged_log}"
    );
    let warned_s: f64 = silence_warnings[0]
        .split("no revolution for ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .expect("the silence's length");
    assert!(warned_s >= 1.0, "{}", silence_warnings[0]);
    assert!(at("no revolution for") < at("revolutions again"));
    assert!(
        stop_sent.is_some(),
        "no status line counted two LiDAR sessions with revolutions:\n{log}"
    );
    assert_eq!(
        s.main_mode,
        codec::PX4_MAIN_MODE_AUTO,
        "released to AUTO.LOITER on exit"
    );
    assert_eq!(
        log.matches("asking the autopilot to hold (AUTO.LOITER)")
            .count(),
        1,
        "{log}"
    );
    // The banner names the serial line; the status lines say the autopilot's mode, where the
    // vehicle is, and how many cycles the planner finished, the last one's solve time.
    assert!(log.contains(&format!("MAVLink serial {tty} (")), "{log}");
    let status: Vec<&str> = log.lines().filter(|l| l.contains("  setpoints ")).collect();
    assert!(
        status.iter().any(|l| l.contains("  OFFBOARD armed")),
        "{log}"
    );
    assert!(status.iter().any(|l| l.contains("  north ")), "{log}");
    let cycles: Vec<u64> = status
        .iter()
        .filter_map(|l| l.split("  cycles ").nth(1)?.split(' ').next()?.parse().ok())
        .collect();
    assert_eq!(cycles.len(), status.len(), "{log}");
    assert!(
        cycles.windows(2).all(|w| w[0] <= w[1]) && cycles[cycles.len() - 1] >= 5,
        "{cycles:?}"
    );
    assert!(status.iter().any(|l| l.contains(" ms  peer ")), "{log}");
    assert!(text.contains("scan-to-setpoint p50"), "{text}");
    // The status line's setpoint rate is the last second's, at most the stream's rate
    // (link.setpoint_rate_hz, 30 Hz) give or take a period's jitter, and it was streaming.
    let rates: Vec<f64> = log.lines().filter_map(setpoint_rate).collect();
    assert!(rates.len() >= 5, "{} status lines:\n{log}", rates.len());
    assert!(rates.iter().all(|r| *r <= 40.0), "{rates:?}");
    assert!(rates.iter().any(|r| *r >= 20.0), "{rates:?}");
    assert_eq!(
        tail,
        [Request::Stop, Request::SetMotorPwm { pwm: 0 }],
        "the daemon left the LiDAR scanning: {requests:?}"
    );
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
    // --json -: stdout is the document alone, the summary is on stderr.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("expectations: PASS"), "{err}");
    assert!(err.contains("link: OFFBOARD at 1.50 s"), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(v["link"]["final_phase"], "Active");
    assert_eq!(v["metrics"]["reached_goal"], true);
}

/// A serial MAVLink line whose far end goes away (the pty's master closed, as a USB adapter
/// pulled out) is an error of the transport, which the daemon turns into a fault, not a
/// silence it would wait on for ever; a quiet line is not an error, and what was sent before
/// the end is delivered.
#[test]
fn a_serial_line_whose_far_end_closes_is_a_transport_error() {
    use morphoplan::daemon::transport::{Incoming, Transport};
    use morphoplan::link::Endpoint;
    let (mut master, slave) = TTYPort::pair().expect("pty");
    let path = slave.name().expect("pty path");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let ep = Endpoint::Serial {
        path: path.clone(),
        baud: 921_600,
    };
    let (mut transport, _) = rt.block_on(Transport::open(&ep)).expect("open");
    assert_eq!(transport.describe(), format!("serial {path}"));
    // A silent line is not a closed one: quiet for four of the reader's 50 ms timeouts first.
    std::thread::sleep(Duration::from_millis(200));
    master.write_all(b"\xfd\x09hello").unwrap();
    let first = rt
        .block_on(async { tokio::time::timeout(Duration::from_secs(10), transport.recv()).await });
    match first {
        Ok(Ok(Incoming::Bytes(b))) => assert_eq!(b, b"\xfd\x09hello"),
        _ => panic!("the bytes were not delivered"),
    }
    drop(master);
    drop(slave);
    let next = rt
        .block_on(async { tokio::time::timeout(Duration::from_secs(10), transport.recv()).await });
    match next {
        Ok(Err(e)) => assert!(e.to_string().contains(&path), "{e}"),
        Ok(Ok(_)) => panic!("bytes from a closed line"),
        Err(_) => panic!("no error within 10 s of the line closing"),
    }
}

/// Dropping the serial transport (the daemon's exit, or a test's end) releases the line: its
/// reader thread stops and closes the device, so the far end sees it go.
#[test]
fn dropping_the_serial_transport_releases_the_line() {
    use morphoplan::daemon::transport::Transport;
    use morphoplan::link::Endpoint;
    let (mut master, slave) = TTYPort::pair().expect("pty");
    let ep = Endpoint::Serial {
        path: slave.name().expect("pty path"),
        baud: 921_600,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (transport, _) = rt.block_on(Transport::open(&ep)).expect("open");
    drop(slave);
    drop(transport);
    master.set_timeout(Duration::from_millis(100)).unwrap();
    let until = Instant::now() + Duration::from_secs(10);
    let mut buf = [0u8; 64];
    let closed = loop {
        match master.read(&mut buf) {
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut && Instant::now() < until => {}
            Ok(n) if n > 0 && Instant::now() < until => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => break false,
            Ok(0) | Err(_) => break true,
            Ok(_) => break false,
        }
    };
    assert!(
        closed,
        "the line is still held open 10 s after the transport was dropped"
    );
}

/// A stop that cannot finish: the flight record is a FIFO whose buffer this test fills and
/// never reads, so closing the record blocks for ever. The first SIGINT starts the stop; the
/// second must end the process at once with exit 130. A watchdog kills it after 60 s, which
/// fails the test: the signal was swallowed.
#[test]
fn a_second_signal_while_stopping_exits_at_once_even_with_the_record_stuck() {
    use std::ffi::CString;
    use std::os::unix::fs::OpenOptionsExt;
    let dir = std::env::temp_dir().join(format!("morphoplan-sig2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("record.mcap");
    let c_path = CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0, "mkfifo");
    // Read and write, non-blocking: a reader is there, so the daemon's open for writing does
    // not wait, and this end can fill the buffer without blocking.
    let mut pipe = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(&fifo)
        .unwrap();
    let mut child = bin()
        .args(["run", "--lidar", SCAN, "--mavlink", "udpin:127.0.0.1:0"])
        .args(["--record", fifo.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // Told when the child has been reaped, so it never signals a process that reused the id.
    let (reaped, reaped_rx) = std::sync::mpsc::channel::<()>();
    let watchdog = std::thread::spawn(move || {
        if reaped_rx.recv_timeout(Duration::from_secs(60)).is_err() {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
    });
    let sigint = || {
        let ok = Command::new("kill")
            .args(["-INT", &pid.to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
    };
    let mut log = String::new();
    let mut filled = 0usize;
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        log.push_str(&line);
        log.push('\n');
        // The record's header was written before the banner, and the signal handlers are in
        // place once the loop prints its first status line: fill the FIFO, then stop.
        if line.contains("  setpoints ") && filled == 0 {
            let chunk = [0u8; 4096];
            loop {
                match pipe.write(&chunk) {
                    Ok(n) => filled += n,
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                    Err(e) => panic!("filling the FIFO: {e}"),
                }
            }
            sigint();
        }
        if line.contains("stopping (SIGINT)") {
            sigint();
        }
    }
    let status = child.wait().unwrap();
    let _ = reaped.send(());
    watchdog.join().unwrap();
    drop(pipe);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(filled > 0, "the FIFO took nothing:\n{log}");
    assert!(log.contains("stopping (SIGINT)"), "{log}");
    assert_eq!(status.code(), Some(130), "{status:?}\n{log}");
    assert!(log.contains("second signal: exiting now"), "{log}");
}
