//! Independent reader: Slamtec's own SDK (PyPI `pyrplidarsdk`, in its own process) reads the
//! project's device emulator through a pty and must get the points the emulator streamed.
//! Skips with a printed note when python3 or the package is missing; fails instead when `CI`
//! is set.

#[path = "common/peer.rs"]
mod peer;

use morphoplan::lidar::emulator::frames::StreamKind;
use morphoplan::lidar::emulator::pty::PtyEmulator;
use morphoplan::lidar::emulator::EmulatorConfig;
use morphoplan::lidar::rplidar::Request;
use morphoplan::perception::Scan;
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn revolution(beams: usize) -> Scan {
    Scan {
        stamp_s: 0.0,
        angles_rad: (0..beams)
            .map(|i| i as f64 * std::f64::consts::TAU / beams as f64)
            .collect(),
        ranges_m: (0..beams).map(|i| 0.5 + (i % 97) as f64 * 0.031).collect(),
        quality: None,
    }
}

fn python_has_sdk() -> bool {
    Command::new("python3")
        .args(["-c", "import pyrplidarsdk"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Runs the reader with a hard 30 s limit; returns success, stdout and stderr. The pipes
/// are drained on threads so the child never blocks on a full pipe.
fn run_reader(path: &str, revs: usize) -> (bool, String, String) {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/rplidar_sdk_reader.py"
    );
    let mut child = Command::new("python3")
        .args([script, path, "115200", &revs.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("stdout")));
    let err = drain(Box::new(child.stderr.take().expect("stderr")));
    let deadline = Instant::now() + Duration::from_secs(30);
    let ok = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status.success();
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break false;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    (
        ok,
        out.join().unwrap_or_default(),
        err.join().unwrap_or_default(),
    )
}

fn sdk_reads(kind: StreamKind) {
    if !python_has_sdk() {
        peer::missing("python3 with pyrplidarsdk");
        return;
    }
    let sent = revolution(640);
    let cfg = EmulatorConfig {
        typical: kind,
        ..EmulatorConfig::default()
    };
    let emu = PtyEmulator::spawn(cfg, std::slice::from_ref(&sent), 4.0).expect("pty");
    let (ok, stdout, stderr) = run_reader(emu.path(), 3);
    let log: Vec<Request> = emu.stop().expect("emulator thread");
    eprintln!("requests seen by the emulator: {log:?}\nreader stderr: {stderr}");
    assert!(ok, "the SDK reader failed: {stderr}");
    let points: Vec<(usize, f64, f64)> = stdout
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((
                f.first()?.parse().ok()?,
                f.get(1)?.parse().ok()?,
                f.get(2)?.parse().ok()?,
            ))
        })
        .collect();
    // The last revolution is whole (the first may start mid-turn in the SDK's buffer).
    let last = points.iter().map(|p| p.0).max().expect("points");
    let rev: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0 == last)
        .map(|p| (p.1, p.2))
        .collect();
    assert!(
        rev.len() >= sent.ranges_m.len() - 2,
        "{} points in the last revolution",
        rev.len()
    );
    for (a, r) in rev {
        let a = a.rem_euclid(std::f64::consts::TAU);
        let i = ((a / std::f64::consts::TAU * 640.0).round() as usize) % 640;
        let da = (a - sent.angles_rad[i]).abs().to_degrees();
        let da = da.min(360.0 - da);
        assert!(da < 0.1, "angle {a} is {da}° from beam {i}");
        assert!(
            (r - sent.ranges_m[i]).abs() < 0.0011,
            "beam {i}: SDK {r} m, sent {} m",
            sent.ranges_m[i]
        );
    }
}

#[test]
fn slamtec_sdk_reads_the_emulator_in_its_typical_modes() {
    for kind in [StreamKind::Express, StreamKind::Standard, StreamKind::Dense] {
        sdk_reads(kind);
    }
}
