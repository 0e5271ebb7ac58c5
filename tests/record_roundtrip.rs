//! Flight records: write → read gives the same records; a file cut anywhere reads back up to
//! the cut; an independent reader (PyPI `mcap`, `mcap-ros2-support`) opens the file (skipped
//! with a note when missing, failing instead when `CI` is set).

#[path = "common/peer.rs"]
mod peer;

use morphoplan::config::Config;
use morphoplan::perception::{Scan, Segment};
use morphoplan::record::{
    PlanRecord, Record, RecordReader, Recorder, SegmentsRecord, SetpointRecord, StateRecord,
};
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("morphoplan-{}-{name}", std::process::id()))
}

fn scan(k: usize) -> Scan {
    let n = 502;
    Scan {
        stamp_s: 0.1 * k as f64,
        angles_rad: (0..n)
            .map(|i| i as f64 * std::f64::consts::TAU / n as f64)
            .collect(),
        ranges_m: (0..n)
            .map(|i| 1.0 + ((i + k) as f64 * 0.37).sin() * 0.3)
            .collect(),
        quality: if k.is_multiple_of(2) {
            Some((0..n).map(|i| (i % 64) as u8).collect())
        } else {
            None
        },
    }
}

/// The records of a 2 s run, in write order (metadata first, as the recorder writes it).
fn run_records() -> Vec<Record> {
    let mut out = Vec::new();
    for k in 0..20 {
        // Log times are stored in whole nanoseconds.
        let t = ((0.1 * k as f64 + 0.003) * 1e9).round() as u64 as f64 * 1e-9;
        out.push(Record::Scan {
            log_time_s: t,
            scan: scan(k),
        });
        let state = StateRecord {
            t_s: t,
            position_ned_m: [k as f64 * 0.02, 0.1, -1.0],
            velocity_ned_mps: [0.2, 0.0, 0.0],
            euler_rad: [0.01, -0.02, 0.3],
            body_rates_radps: [0.0; 3],
            joint_rad: 0.1 * k as f64 / 3.0,
            joint_rate_radps: 0.0,
        };
        out.push(Record::State {
            log_time_s: t,
            state,
        });
        let segments = SegmentsRecord {
            t_s: t,
            segments: vec![Segment {
                start_m: [1.0 / 3.0, 2.0],
                end_m: [1.5, -0.7],
                cluster: k,
            }],
        };
        out.push(Record::Segments {
            log_time_s: t,
            segments,
        });
        let plan = PlanRecord {
            t_s: t,
            dt_s: 0.1,
            position_ned_m: vec![[0.0, 0.1, -1.0]; 26],
            yaw_rad: vec![0.3; 26],
            joint_rad: vec![0.7; 26],
            status: "Converged".into(),
            solve_time_s: 0.004,
            feedforward_ned_mps2: [-0.2, 0.1, 0.0],
        };
        out.push(Record::Plan {
            log_time_s: t,
            plan,
        });
        let setpoint = SetpointRecord {
            t_s: t,
            position_ned_m: [0.1, 0.2, -1.0],
            velocity_ned_mps: [0.2, 0.0, 0.0],
            acceleration_ned_mps2: [0.0; 3],
            yaw_rad: 0.3,
            joint_rad: 0.7,
            yaw_rate_radps: -0.4,
        };
        out.push(Record::Setpoint {
            log_time_s: t,
            setpoint,
        });
    }
    out
}

fn write(rec: &mut Recorder, r: &Record) {
    match r {
        Record::Scan { log_time_s, scan } => rec.write_scan(*log_time_s, scan),
        Record::State { log_time_s, state } => rec.write_state(*log_time_s, state),
        Record::Segments {
            log_time_s,
            segments,
        } => rec.write_segments(*log_time_s, segments),
        Record::Plan { log_time_s, plan } => rec.write_plan(*log_time_s, plan),
        Record::Setpoint {
            log_time_s,
            setpoint,
        } => rec.write_setpoint(*log_time_s, setpoint),
        _ => unreachable!("not written by this test"),
    }
    .expect("write");
}

/// What the reader gives back, without the viewer copies (LaserScans, Foxglove channels).
fn exact<R: std::io::Read>(reader: &mut RecordReader<R>) -> Vec<Record> {
    reader
        .map(|r| r.expect("well-formed"))
        .filter(|r| !matches!(r, Record::LaserScan { .. } | Record::Other { .. }))
        .collect()
}

fn record_file(name: &str) -> PathBuf {
    let path = tmp(name);
    let mut rec = Recorder::create(&path, &Config::default()).expect("create");
    for r in &run_records() {
        write(&mut rec, r);
    }
    rec.finish().expect("finish");
    path
}

#[test]
fn record_then_read_gives_identical_records_and_the_config() {
    let path = record_file("roundtrip.mcap");
    let mut reader = RecordReader::open(&path).expect("open");
    let got = exact(&mut reader);
    assert!(!reader.truncated(), "{:?}", reader.stop_reason());
    let Record::Metadata { name, entries } = &got[0] else {
        panic!("metadata first: {:?}", got[0])
    };
    assert_eq!(name, "config");
    let cfg: Config = toml::from_str(&entries[0].1).expect("config toml");
    assert_eq!(cfg, Config::default());
    let want = run_records();
    assert_eq!(got.len(), want.len() + 1);
    for (i, (g, w)) in got[1..].iter().zip(&want).enumerate() {
        assert!(
            g == w,
            "record {i} differs:\n{:.300}\n{:.300}",
            format!("{g:?}"),
            format!("{w:?}")
        );
    }
    let _ = std::fs::remove_file(path);
}

/// A deterministic stream of offsets in [lo, hi) (a 64-bit LCG), so a failure reproduces.
fn offsets(lo: usize, hi: usize, n: usize) -> Vec<usize> {
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut v: Vec<usize> = (0..n)
        .map(|_| {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            lo + (x >> 33) as usize % (hi - lo)
        })
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn a_file_cut_anywhere_reads_back_up_to_the_cut() {
    let path = record_file("cut.mcap");
    let bytes = std::fs::read(&path).expect("read");
    let full = exact(&mut RecordReader::from_bytes(bytes.clone()).expect("full"));
    let mut previous = 0;
    for cut in offsets(8, bytes.len(), 60)
        .into_iter()
        .chain([bytes.len() - 1])
    {
        let mut reader = RecordReader::from_bytes(bytes[..cut].to_vec()).expect("magic present");
        let part = exact(&mut reader);
        assert!(reader.truncated(), "cut at {cut}");
        assert_eq!(part[..], full[..part.len()], "cut at {cut}");
        assert!(
            part.len() >= previous,
            "more bytes never give fewer records (cut at {cut})"
        );
        previous = part.len();
    }
    assert_eq!(
        previous,
        full.len(),
        "only the closing magic missing: all records"
    );
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_damaged_chunk_ends_the_readable_data_without_a_panic() {
    let path = record_file("damaged.mcap");
    let mut bytes = std::fs::read(&path).expect("read");
    let _ = std::fs::remove_file(path);
    let full = exact(&mut RecordReader::from_bytes(bytes.clone()).expect("full"));
    // Flip a byte in the middle of the data section (inside a compressed chunk).
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    let mut reader = RecordReader::from_bytes(bytes).expect("magic");
    let part: Vec<Record> = reader
        .by_ref()
        .filter_map(Result::ok)
        .filter(|r| !matches!(r, Record::LaserScan { .. } | Record::Other { .. }))
        .collect();
    assert!(reader.truncated(), "the damage stops the reading");
    assert!(reader.stop_reason().is_some(), "and says why");
    assert!(part.len() < full.len());
    assert_eq!(part[..], full[..part.len()], "what was read is undamaged");
}

#[test]
fn a_crashed_run_is_readable_up_to_the_last_flush() {
    let path = tmp("crash.mcap");
    let mut rec = Recorder::create(&path, &Config::default()).expect("create");
    let records = run_records();
    for r in &records {
        write(&mut rec, r);
    }
    // No finish: read the file as a crash would leave it (the recorder still holds its open
    // chunk in memory).
    let mut reader = RecordReader::open(&path).expect("open");
    let got = exact(&mut reader);
    assert!(reader.truncated());
    std::mem::forget(rec);
    // The chunk is closed and flushed once log time has advanced 1 s since the last flush:
    // at 10 Hz at most the last 1 s + one step (11 scans) can still be in memory.
    let on_disk = got
        .iter()
        .filter(|r| matches!(r, Record::Scan { .. }))
        .count();
    assert!((9..20).contains(&on_disk), "{on_disk} scans on disk");
    assert_eq!(got[1..], records[..got.len() - 1]);
    let _ = std::fs::remove_file(path);
}

/// Whether the Python peers are installed; under CI their absence fails ([`peer::missing`]).
fn python_peers() -> bool {
    let have = Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        peer::missing("python3 with mcap and mcap-ros2-support");
    }
    have
}

fn peer(args: &[&str]) -> String {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/mcap_reader.py");
    let out = Command::new("python3")
        .arg(script)
        .args(args)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn independent_mcap_reader_opens_the_record_with_foxglove_schemas() {
    if !python_peers() {
        return;
    }
    let path = record_file("peer.mcap");
    let text = peer(&["read", path.to_str().expect("utf-8")]);
    let scans: Vec<&str> = text.lines().filter(|l| l.starts_with("/scan,")).collect();
    assert_eq!(scans.len(), 20);
    // Scan 0 reversed for REP 103: the first LaserScan range is the last clockwise beam.
    let first: Vec<&str> = scans[0].split(',').collect();
    assert_eq!(first[1], "3000000");
    assert_eq!(first[2], "502");
    let want = scan(0).ranges_m[501] as f32;
    assert_eq!(first[3].parse::<f32>().expect("range"), want);
    assert_eq!(first[4], "lidar");
    let count = |prefix: &str| text.lines().filter(|l| l.starts_with(prefix)).count();
    assert_eq!(count("/morphoplan/plan,"), 20);
    assert_eq!(count("/foxglove/scan,"), 20);
    assert_eq!(count("/foxglove/plan,"), 20);
    assert_eq!(
        count("/foxglove/tf,"),
        60,
        "map→ned, ned→body, body→lidar per state"
    );
    for schema in [
        "schema,foxglove.LaserScan,jsonschema",
        "schema,foxglove.SceneUpdate,jsonschema",
        "schema,foxglove.PosesInFrame,jsonschema",
        "schema,foxglove.FrameTransform,jsonschema",
        "schema,sensor_msgs/msg/LaserScan,ros2msg",
    ] {
        assert!(
            text.lines().any(|l| l == schema),
            "{schema} missing:\n{text}"
        );
    }
    let summary = text
        .lines()
        .find(|l| l.starts_with("summary,"))
        .expect("summary");
    let f: Vec<usize> = summary[8..]
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(f[0] >= 2, "chunked and indexed: {summary}");
    assert_eq!(f[2], 12, "{summary}");
    assert!(text.contains("metadata,config,toml"), "{text}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_ros2_bag_written_by_mcap_ros2_support_feeds_the_replay_source() {
    use morphoplan::lidar::source::LidarSource;
    if !python_peers() {
        return;
    }
    let path = tmp("ros2_peer.mcap");
    peer(&["write-ros2", path.to_str().expect("utf-8"), "15"]);
    let src: LidarSource = format!("replay:{}", path.display())
        .parse()
        .expect("source");
    let mut stream = src
        .open(&Config::default().lidar, std::time::Instant::now())
        .expect("open");
    let mut got = Vec::new();
    while let Some(s) = stream.next_scan().expect("scan") {
        got.push(s);
    }
    let _ = std::fs::remove_file(path);
    assert_eq!(got.len(), 15);
    // The last counter-clockwise beam (range 1.359) is the first clockwise one, at bearing
    // −(angle_max) = π/180 − π.
    let s = &got[3];
    assert_eq!(s.ranges_m.len(), 360);
    assert_eq!(s.ranges_m[0], f64::from(1.359f32));
    let want = std::f64::consts::PI / 180.0 - std::f64::consts::PI;
    assert!((s.angles_rad[0] - want).abs() < 1e-5, "{}", s.angles_rad[0]);
    assert!((s.stamp_s - 1_700_000_000.3).abs() < 1e-6, "{}", s.stamp_s);
}

#[test]
fn replay_source_gives_back_the_recorded_scans_exactly() {
    use morphoplan::lidar::source::LidarSource;
    let path = record_file("replay.mcap");
    let src: LidarSource = format!("replay:{}", path.display())
        .parse()
        .expect("source");
    let mut stream = src
        .open(&Config::default().lidar, std::time::Instant::now())
        .expect("open");
    let mut got = Vec::new();
    while let Some(s) = stream.next_scan().expect("scan") {
        got.push(s);
    }
    let _ = std::fs::remove_file(path);
    let want: Vec<Scan> = (0..20).map(scan).collect();
    assert_eq!(
        got, want,
        "bit-identical, so perception on replay sees what it saw in flight"
    );
}
