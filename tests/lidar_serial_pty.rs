//! The serial transport against the device emulator on a pseudo-terminal: the revolutions
//! the emulator streams come out of the transport's channel, in every scan mode, and again
//! after the device disappears and comes back. Waits are bounded; nothing asserts timing.

use morphoplan::config::ScanMode;
use morphoplan::lidar::emulator::frames::StreamKind;
use morphoplan::lidar::emulator::pty::PtyEmulator;
use morphoplan::lidar::emulator::EmulatorConfig;
use morphoplan::lidar::serial::{SerialConfig, SerialLidar};
use morphoplan::perception::Scan;
use std::time::{Duration, Instant};

/// A ray-cast-like revolution: a 2 m × 3 m room seen from off-centre, every 23rd beam lost.
fn room(beams: usize, shift_m: f64) -> Scan {
    let angles_rad: Vec<f64> = (0..beams)
        .map(|i| i as f64 * std::f64::consts::TAU / beams as f64)
        .collect();
    let ranges_m = angles_rad
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (s, c) = a.sin_cos();
            // Walls at x = 1.5 + shift, x = −1.5 + shift, y = ±1 (the sensor at the origin).
            let tx = if c > 0.0 {
                (1.5 + shift_m) / c
            } else {
                (1.5 - shift_m) / -c
            };
            let ty = 1.0 / s.abs();
            if i % 23 == 5 {
                0.0
            } else {
                tx.min(ty)
            }
        })
        .collect();
    Scan {
        stamp_s: 0.0,
        angles_rad,
        ranges_m,
        quality: None,
    }
}

fn same(a: &Scan, b: &Scan) -> bool {
    a.ranges_m.len() == b.ranges_m.len()
        && a.ranges_m
            .iter()
            .zip(&b.ranges_m)
            .all(|(x, y)| (x - y).abs() < 0.001)
        && a.angles_rad
            .iter()
            .zip(&b.angles_rad)
            .all(|(x, y)| (x - y).abs() < 0.002)
}

fn config(path: &str, mode: ScanMode) -> SerialConfig {
    let mut cfg = SerialConfig::new(path, 115_200, mode);
    cfg.backoff_min = Duration::from_millis(20);
    cfg.backoff_max = Duration::from_millis(200);
    cfg
}

/// Receives until a revolution equal to `want` arrives; at most `n` tries of 5 s each.
fn receive_until(lidar: &SerialLidar, want: &Scan, n: usize) -> Vec<Scan> {
    let mut got = Vec::new();
    for _ in 0..n {
        match lidar.recv_timeout(Duration::from_secs(5)) {
            Ok(s) => {
                let done = same(&s, want);
                got.push(s);
                if done {
                    break;
                }
            }
            Err(_) => break,
        }
    }
    got
}

#[test]
fn transport_delivers_the_emulated_revolutions_in_every_mode() {
    for (mode, kind) in [
        (ScanMode::Standard, StreamKind::Standard),
        (ScanMode::Express, StreamKind::Express),
        (ScanMode::Dense, StreamKind::Dense),
        (ScanMode::Auto, StreamKind::Dense),
    ] {
        let sent = [room(640, 0.0), room(640, 0.2), room(640, 0.4)];
        let cfg = EmulatorConfig {
            typical: kind,
            ..EmulatorConfig::default()
        };
        let emu = PtyEmulator::spawn(cfg, &sent, 4.0).expect("pty");
        let lidar = SerialLidar::spawn(config(emu.path(), mode), Instant::now()).expect("thread");
        let got = receive_until(&lidar, &sent[2], 12);
        lidar.stop();
        let log = emu.stop().expect("emulator");
        assert!(
            got.iter().any(|s| same(s, &sent[2])),
            "{mode:?}: last revolution never arrived ({} got)",
            got.len()
        );
        // Every revolution delivered is one of those streamed, whole.
        for s in &got {
            assert!(
                sent.iter().any(|t| same(s, t)),
                "{mode:?}: a revolution that was not sent"
            );
        }
        assert!(got.windows(2).all(|w| w[0].stamp_s <= w[1].stamp_s));
        assert!(log
            .iter()
            .any(|r| matches!(r, morphoplan::lidar::rplidar::Request::GetHealth)));
    }
}

#[test]
fn transport_reconnects_when_the_device_comes_back() {
    let dir = std::env::temp_dir().join(format!("morphoplan-lidar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let link = dir.join("ttyLIDAR");
    let first = room(400, 0.0);
    let second = room(400, 0.3);
    let emu = PtyEmulator::spawn(EmulatorConfig::default(), std::slice::from_ref(&first), 4.0)
        .expect("pty");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(emu.path(), &link).expect("symlink");
    let lidar = SerialLidar::spawn(
        config(link.to_str().expect("utf-8"), ScanMode::Express),
        Instant::now(),
    )
    .expect("thread");
    assert!(receive_until(&lidar, &first, 12)
        .iter()
        .any(|s| same(s, &first)));

    // The device disappears, then another one shows up under the same name.
    emu.stop().expect("emulator");
    std::fs::remove_file(&link).expect("unlink");
    let emu2 = PtyEmulator::spawn(
        EmulatorConfig::default(),
        std::slice::from_ref(&second),
        4.0,
    )
    .expect("pty");
    std::os::unix::fs::symlink(emu2.path(), &link).expect("symlink");
    let got = receive_until(&lidar, &second, 40);
    lidar.stop();
    emu2.stop().expect("emulator");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        got.iter().any(|s| same(s, &second)),
        "no revolution from the second device ({} got)",
        got.len()
    );
}

#[test]
fn ld19_transport_delivers_revolutions_from_a_pty() {
    use morphoplan::lidar::ld19::{Packet, POINTS};
    use serialport::{SerialPort, TTYPort};
    use std::io::Write;
    // 36 packets of 12 points a turn: packet k starts at k·10°, points 0.83° apart.
    let turn: Vec<u8> = (0..36u16)
        .flat_map(|k| {
            let points = std::array::from_fn(|i| (1000 + 10 * k + i as u16, 200));
            let p = Packet {
                speed_dps: 3600,
                start_cdeg: k * 1000,
                end_cdeg: k * 1000 + 11 * 83,
                timestamp_ms: k,
                points,
            };
            p.encode()
        })
        .collect();
    let (mut master, slave) = TTYPort::pair().expect("pty");
    let path = slave.name().expect("path");
    let lidar =
        morphoplan::lidar::ld19_serial::spawn(config(&path, ScanMode::Auto), Instant::now())
            .expect("thread");
    let mut got = Vec::new();
    for _ in 0..200 {
        let _ = master.write_all(&turn);
        if let Ok(s) = lidar.recv_timeout(Duration::from_millis(50)) {
            got.push(s);
        }
        if got.len() == 2 {
            break;
        }
    }
    lidar.stop();
    drop(slave);
    assert_eq!(got.len(), 2, "two revolutions");
    for s in &got {
        assert_eq!(s.ranges_m.len(), 36 * POINTS);
        assert!((s.ranges_m[13] - 1.011).abs() < 1e-9, "{}", s.ranges_m[13]);
        assert!((s.angles_rad[13].to_degrees() - 10.83).abs() < 0.01);
    }
}

#[test]
fn a_scan_without_revolutions_is_restarted() {
    // GIVEN a device that answers but streams nothing (no revolution queued yet)
    let emu = PtyEmulator::spawn(EmulatorConfig::default(), &[], 4.0).expect("pty");
    let mut cfg = config(emu.path(), ScanMode::Standard);
    cfg.stall_timeout = Duration::from_millis(100);
    let lidar = SerialLidar::spawn(cfg, Instant::now()).expect("thread");
    // 3 s of nothing: ~30 stall periods, so at least one restart even on a loaded machine.
    assert!(
        lidar.recv_timeout(Duration::from_secs(3)).is_err(),
        "nothing to deliver yet"
    );
    // WHEN revolutions start coming THEN the restarted scan delivers them
    let want = room(300, 0.1);
    emu.push_revolution(want.clone());
    let got = receive_until(&lidar, &want, 6);
    lidar.stop();
    let log = emu.stop().expect("emulator");
    assert!(got.iter().any(|s| same(s, &want)));
    let scans = log
        .iter()
        .filter(|r| matches!(r, morphoplan::lidar::rplidar::Request::Scan))
        .count();
    assert!(
        scans >= 2,
        "the stalled scan was restarted ({scans} SCAN requests)"
    );
}
