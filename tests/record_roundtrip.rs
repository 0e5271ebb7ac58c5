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
        quality: if k % 2 == 0 {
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

/// What the reader gives back, without the LaserScan viewer copies.
fn exact(reader: RecordReader) -> Vec<Record> {
    reader
        .map(|r| r.expect("well-formed"))
        .filter(|r| !matches!(r, Record::LaserScan { .. }))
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
    let reader = RecordReader::open(&path).expect("open");
    assert!(!reader.truncated());
    let got = exact(reader);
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

#[test]
fn a_file_cut_anywhere_reads_back_up_to_the_cut() {
    let path = record_file("cut.mcap");
    let bytes = std::fs::read(&path).expect("read");
    let full = exact(RecordReader::from_bytes(bytes.clone()).expect("full"));
    let mut previous = 0;
    for cut in (8..bytes.len()).step_by(997).chain([bytes.len() - 1]) {
        let reader = RecordReader::from_bytes(bytes[..cut].to_vec()).expect("magic present");
        assert!(reader.truncated());
        let part = exact(reader);
        assert_eq!(part[..], full[..part.len()], "cut at {cut}");
        assert!(
            part.len() >= previous,
            "more bytes never give fewer records"
        );
        previous = part.len();
    }
    assert!(previous >= full.len() - 1);
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_crashed_run_is_readable_up_to_the_last_flush() {
    let path = tmp("crash.mcap");
    let mut rec = Recorder::create(&path, &Config::default()).expect("create");
    let records = run_records();
    for r in &records {
        write(&mut rec, r);
    }
    // No finish: read the file as a crash would leave it (the recorder still holds its buffer).
    let got = exact(RecordReader::open(&path).expect("open"));
    std::mem::forget(rec);
    // Flushes when log time has advanced 0.5 s since the last flush: at 10 Hz at most the
    // last 0.5 s + one step (6 scans) can still be in the buffer.
    let on_disk = got
        .iter()
        .filter(|r| matches!(r, Record::Scan { .. }))
        .count();
    assert!((14..20).contains(&on_disk), "{on_disk} scans on disk");
    assert_eq!(got[1..], records[..got.len() - 1]);
    let _ = std::fs::remove_file(path);
}

#[test]
fn independent_mcap_reader_opens_the_record() {
    let have = Command::new("python3")
        .args(["-c", "import mcap, mcap_ros2"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        peer::missing("python3 with mcap and mcap-ros2-support");
        return;
    }
    let path = record_file("peer.mcap");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/mcap_reader.py");
    let out = Command::new("python3")
        .args([script, path.to_str().expect("utf-8")])
        .output()
        .expect("python3");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scans: Vec<&str> = text.lines().filter(|l| l.starts_with("/scan,")).collect();
    assert_eq!(scans.len(), 20);
    // Scan 0 reversed for REP 103: the first LaserScan range is the last clockwise beam.
    let first: Vec<&str> = scans[0].split(',').collect();
    assert_eq!(first[1], "3000000");
    assert_eq!(first[2], "502");
    let want = scan(0).ranges_m[501] as f32;
    assert_eq!(first[3].parse::<f32>().expect("range"), want);
    assert_eq!(first[4], "lidar");
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with("/morphoplan/plan,"))
            .count(),
        20
    );
    assert!(text.contains("metadata,config,toml"), "{text}");
    let _ = std::fs::remove_file(path);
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
