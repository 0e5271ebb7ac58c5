//! MCAP files not written by morphoplan: a ros2-style bag with a `sensor_msgs/msg/LaserScan`
//! channel (written here on the `mcap` crate, zstd chunks as `ros2 bag record` writes them)
//! feeds the `replay:` source and `morphoplan replay`; a file without any LaserScan channel
//! is refused with an error naming the channels it has.

use morphoplan::config::Config;
use morphoplan::lidar::source::LidarSource;
use morphoplan::perception::Scan;
use morphoplan::record::{encode_laser_scan, LaserScanInfo, LASER_SCAN_SCHEMA};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("morphoplan-foreign-{}-{name}", std::process::id()))
}

/// 360 beams clockwise over a turn; a wall 1.5 m ahead (|bearing| < 40°), 4 m elsewhere.
fn scan(k: usize) -> Scan {
    let n = 360;
    let angles: Vec<f64> = (0..n).map(|i| (i as f64).to_radians()).collect();
    let ranges = angles
        .iter()
        .map(|a| {
            let off = a.sin().atan2(a.cos()).abs();
            if off < 40f64.to_radians() {
                1.5 / off.cos()
            } else {
                4.0
            }
        })
        .collect();
    Scan {
        stamp_s: 1_700_000_000.0 + 0.1 * k as f64,
        angles_rad: angles,
        ranges_m: ranges,
        quality: None,
    }
}

/// A bag with a LaserScan on `/ros_scan` (or none) and an unrelated `/chatter` channel.
fn bag(path: &Path, with_scan: bool, n: usize) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(file)
        .expect("writer");
    let none = BTreeMap::new();
    let s = w
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        .unwrap();
    let chatter = w.add_channel(s, "/chatter", "cdr", &none).unwrap();
    let ros_scan = with_scan.then(|| {
        let s = w
            .add_schema(
                "sensor_msgs/msg/LaserScan",
                "ros2msg",
                LASER_SCAN_SCHEMA.as_bytes(),
            )
            .unwrap();
        w.add_channel(s, "/ros_scan", "cdr", &none).unwrap()
    });
    let info = LaserScanInfo {
        range_min_m: 0.02,
        range_max_m: 12.0,
        scan_time_s: 0.1,
    };
    for k in 0..n {
        let t = (1_700_000_000.0 + 0.1 * k as f64) * 1e9;
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: t as u64,
            publish_time: t as u64,
        };
        let hello = [0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0];
        w.write_to_known_channel(&header(chatter, k as u32), &hello)
            .unwrap();
        if let Some(id) = ros_scan {
            let data = encode_laser_scan(&scan(k), &info);
            w.write_to_known_channel(&header(id, k as u32), &data)
                .unwrap();
        }
    }
    w.finish().expect("finish");
}

fn morphoplan(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .args(args)
        .output()
        .expect("run morphoplan");
    let s = |b: Vec<u8>| String::from_utf8_lossy(&b).into_owned();
    (
        out.status.code().unwrap_or(-1),
        s(out.stdout),
        s(out.stderr),
    )
}

#[test]
fn a_ros2_laser_scan_bag_feeds_the_replay_source() {
    let path = tmp("bag.mcap");
    bag(&path, true, 12);
    let src: LidarSource = format!("replay:{}", path.display()).parse().unwrap();
    let mut stream = src
        .open(&Config::default().lidar, std::time::Instant::now())
        .expect("open");
    let mut got = Vec::new();
    while let Some(s) = stream.next_scan().expect("scan") {
        got.push(s);
    }
    let _ = std::fs::remove_file(&path);
    assert_eq!(got.len(), 12);
    for (k, s) in got.iter().enumerate() {
        let want = scan(k);
        assert!((s.stamp_s - want.stamp_s).abs() < 1e-6);
        assert_eq!(s.ranges_m.len(), 360);
        for (a, b) in s.ranges_m.iter().zip(&want.ranges_m) {
            assert_eq!(*a, f64::from(*b as f32), "f32 ranges");
        }
        for (a, b) in s.angles_rad.iter().zip(&want.angles_rad) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }
}

#[test]
fn morphoplan_replay_runs_perception_and_the_planner_on_a_ros2_bag() {
    let path = tmp("bag-cli.mcap");
    bag(&path, true, 5);
    let (code, out, err) = morphoplan(&["replay", path.to_str().unwrap(), "--json", "-"]);
    let _ = std::fs::remove_file(&path);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("replayed 5 cycles"), "{err}");
    assert!(
        err.contains("/ros_scan") && err.contains("hovering"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let cycles = v["cycles"].as_array().expect("cycles");
    assert_eq!(cycles.len(), 5);
    assert!(
        cycles.iter().all(|c| c["segments"].as_u64() > Some(0)),
        "the wall ahead is seen: {out:.400}"
    );
}

#[test]
fn a_file_without_a_laser_scan_is_refused_naming_its_channels() {
    let path = tmp("chatter.mcap");
    bag(&path, false, 3);
    let p = path.to_str().unwrap();
    let (code, _, err) = morphoplan(&["replay", p]);
    let (code2, _, err2) = morphoplan(&["lidar-dump", "--lidar", &format!("replay:{p}")]);
    let _ = std::fs::remove_file(&path);
    for (code, err) in [(code, err), (code2, err2)] {
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(p), "{err}");
        assert!(err.contains("no LaserScan channel"), "{err}");
        assert!(err.contains("/chatter [std_msgs/msg/String, cdr]"), "{err}");
    }
}
