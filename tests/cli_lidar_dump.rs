//! `morphoplan lidar-dump` end to end: a capture file made by the device emulator, a scan
//! CSV, a live device (the emulator on a pty), and bad source strings.

use morphoplan::lidar::emulator::pty::PtyEmulator;
use morphoplan::lidar::emulator::{Emulator, EmulatorConfig};
use morphoplan::lidar::rplidar::Request;
use morphoplan::perception::Scan;
use std::process::Command;

fn dump(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .arg("lidar-dump")
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn revolution(beams: usize) -> Scan {
    Scan {
        stamp_s: 0.0,
        angles_rad: (0..beams)
            .map(|i| i as f64 * std::f64::consts::TAU / beams as f64)
            .collect(),
        ranges_m: (0..beams)
            .map(|i| {
                if i % 10 == 0 {
                    0.0
                } else {
                    0.25 * (1 + i % 13) as f64
                }
            })
            .collect(),
        quality: None,
    }
}

fn rows(csv: &str) -> Vec<(usize, f64, f64, String)> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].to_string(),
            )
        })
        .collect()
}

/// Valid returns of `sent` match the rows of revolution `k`.
fn check(sent: &Scan, got: &[(usize, f64, f64, String)], k: usize, angle_tol_rad: f64) {
    let want: Vec<(f64, f64)> = sent
        .angles_rad
        .iter()
        .zip(&sent.ranges_m)
        .filter(|(_, r)| **r > 0.0)
        .map(|(a, r)| (*a, *r))
        .collect();
    let rev: Vec<_> = got.iter().filter(|r| r.0 == k).collect();
    assert_eq!(rev.len(), want.len(), "revolution {k}");
    for (g, w) in rev.iter().zip(&want) {
        assert!(
            (g.1 - w.0).abs() < angle_tol_rad && (g.2 - w.1).abs() < 0.001,
            "{g:?} vs {w:?}"
        );
    }
}

#[test]
fn dumps_a_capture_made_by_the_emulator() {
    let sent = revolution(360);
    let mut emu = Emulator::new(EmulatorConfig::default());
    emu.push_revolution(&sent);
    emu.receive(&Request::Scan.to_bytes());
    emu.stream(3 * 360 + 1);
    let path = std::env::temp_dir().join(format!("morphoplan-capture-{}.bin", std::process::id()));
    std::fs::write(&path, emu.take_output()).expect("write");
    let (code, out, err) = dump(&[
        "--lidar",
        &format!("rplidar-capture:{}", path.display()),
        "--revolutions",
        "2",
    ]);
    let _ = std::fs::remove_file(&path);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("revolution,angle_rad,range_m,quality\n"));
    let got = rows(&out);
    assert_eq!(got.iter().map(|r| r.0).max(), Some(1));
    // Standard nodes: Q6 degrees.
    check(&sent, &got, 0, 2e-4);
    check(&sent, &got, 1, 2e-4);
    assert!(
        got.iter().all(|r| r.3 == "47"),
        "standard nodes carry the emulator's quality"
    );
}

#[test]
fn dump_output_reads_back_as_a_csv_source() {
    let path = std::env::temp_dir().join(format!("morphoplan-scan-{}.csv", std::process::id()));
    std::fs::write(&path, "angle_rad,range_m\n0.0,1.5\n0.5,0\n1.0,2.25\n").expect("write");
    let (code, out, err) = dump(&["--lidar", &format!("csv:{}", path.display())]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out,
        "revolution,angle_rad,range_m,quality\n0,0,1.5,\n0,1,2.25,\n"
    );
    std::fs::write(&path, &out).expect("write");
    let (code, again, err) = dump(&["--lidar", &format!("csv:{}", path.display())]);
    let _ = std::fs::remove_file(&path);
    assert_eq!(code, 0, "{err}");
    assert_eq!(again, out);
}

#[test]
fn dumps_a_live_device() {
    let sent = revolution(400);
    let emu = PtyEmulator::spawn(EmulatorConfig::default(), std::slice::from_ref(&sent), 4.0)
        .expect("pty");
    let (code, out, err) = dump(&[
        "--lidar",
        &format!("rplidar:{}:115200", emu.path()),
        "--revolutions",
        "2",
    ]);
    emu.stop().expect("emulator");
    assert_eq!(code, 0, "{err}");
    let got = rows(&out);
    // `auto` picks the emulator's typical mode, express: dθ is in Q3 degrees (±0.0011 rad).
    check(&sent, &got, 0, 0.0013);
    check(&sent, &got, 1, 0.0013);
}

#[test]
fn bad_sources_are_clear_errors() {
    let (code, _, err) = dump(&["--lidar", "ttyUSB0"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad LiDAR source \"ttyUSB0\": no scheme"),
        "{err}"
    );
    let (code, _, err) = dump(&["--lidar", "csv:/nonexistent/x.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/x.csv"), "{err}");
}
