//! Flight record → open-loop replay (issue 7): a short simulated flight in front of the
//! narrow window is recorded as `sim --record` records it, then replayed.
//!
//! Replay runs with no time budget (as the simulator with `sim.wall_clock_budget = false`),
//! so the planner is deterministic and no assertion depends on timing.

use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::pipeline::Cycle;
use morphoplan::record::replay::{replay, Budget, CycleReport, ReplayReport};
use morphoplan::record::{FlightLog, RecordReader, Recorder};
use morphoplan::sim::runner;
use morphoplan::sim::World;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Two seconds from 0.7 m before the wall, so the slot's segments are in every scan and the
/// obstacle cost shapes the plans.
fn world() -> World {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/narrow_window.toml");
    let mut w = World::load(&p).unwrap_or_else(|e| panic!("{e}"));
    w.duration_s = 2.0;
    w.start.position_m = [-0.7, 0.0];
    w.reference.waypoints_m[0] = [-0.7, 0.0, 1.2];
    w
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("morphoplan-rr-{}-{name}", std::process::id()))
}

/// The recorded flight's bytes, flown once per test binary.
fn recorded() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let (w, cfg, path) = (world(), Config::default(), temp("flight.mcap"));
        let mut rec = Recorder::create(&path, &cfg).expect("create");
        rec.write_reference(&w.reference.waypoints_m).expect("ref");
        let mut obs = |e: &Cycle| rec.write_cycle(e).expect("write");
        runner::run(&w, &cfg, &WallClock::new(), &mut obs);
        rec.finish().expect("finish");
        let bytes = std::fs::read(&path).expect("read");
        let _ = std::fs::remove_file(&path);
        bytes
    })
}

fn log_of(bytes: &[u8]) -> FlightLog {
    let r = RecordReader::from_bytes(bytes.to_vec()).expect("mcap");
    FlightLog::read(r).expect("a scan channel")
}

fn replay_with(log: &FlightLog, cfg: &Config) -> ReplayReport {
    let wps = log.waypoints_m.clone().expect("reference metadata");
    replay(log, cfg, &wps, Budget::Infinite, &WallClock::new())
}

fn recorded_config(log: &FlightLog) -> Config {
    let toml = log.config_toml.as_deref().expect("config metadata");
    Config::from_toml_str(toml, Path::new("recorded")).expect("config")
}

#[test]
fn same_config_reproduces_segments_and_plans() {
    let log = log_of(recorded());
    assert!(!log.truncated && log.skipped == 0, "{:?}", log.notes);
    assert_eq!(log.cycles.len(), 21, "t = 0, 0.1 … 2.0 s");
    let r = replay_with(&log, &recorded_config(&log));
    let s = &r.summary;
    assert_eq!((s.cycles, s.plans_compared), (21, 21));
    assert!(r.cycles.iter().all(|c| c.segments > 0), "the wall is seen");
    assert!(r.cycles.iter().all(|c| c.segments_identical == Some(true)));
    assert_eq!(s.segments_differing_cycles, 0);
    assert!(s.plan_position_diff_max_m < 1e-9, "{s:?}");
    assert!(s.plan_joint_diff_max_rad < 1e-9, "{s:?}");
    assert!(r
        .cycles
        .iter()
        .all(|c| Some(&c.status) == c.recorded_status.as_ref()));
}

/// Cut points spread over the file by a fixed 64-bit LCG (reproducible "random" offsets).
fn cuts(len: usize, n: usize) -> Vec<usize> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            8 + (x >> 33) as usize % (len - 8)
        })
        .collect()
}

#[test]
fn a_record_cut_at_random_offsets_replays_up_to_the_cut() {
    let full = recorded();
    let cfg = recorded_config(&log_of(full));
    let whole = replay_with(&log_of(full), &cfg);
    let same = |c: &CycleReport| (c.status.clone(), c.sqp_iterations, c.segments, c.plan_diff);
    for cut in cuts(full.len(), 4)
        .into_iter()
        .chain([full.len() * 3 / 5, 100])
    {
        let log = log_of(&full[..cut]);
        assert!(log.truncated, "cut at {cut}");
        let n = log.cycles.len();
        assert!(n <= 21, "cut at {cut}: {n} cycles");
        let wps = log_of(full).waypoints_m.expect("reference");
        let r = replay(&log, &cfg, &wps, Budget::Infinite, &WallClock::new());
        assert_eq!(r.summary.cycles, n);
        assert!(r.summary.truncated);
        assert!(r.notes[0].contains("cut short"), "{:?}", r.notes);
        assert!(r.summary.plan_position_diff_max_m < 1e-9);
        let cut_cycles: Vec<_> = r.cycles.iter().map(same).collect();
        let first: Vec<_> = whole.cycles[..n].iter().map(same).collect();
        assert_eq!(
            cut_cycles, first,
            "cut at {cut}: the cycles before the cut replay as in the whole file"
        );
    }
}

#[test]
fn changed_config_reports_plan_differences() {
    let log = log_of(recorded());
    let mut cfg = recorded_config(&log);
    cfg.cost.crf = false;
    let r = replay_with(&log, &cfg);
    assert_eq!(r.summary.plans_compared, 21);
    assert!(r.summary.plan_position_diff_max_m > 1e-4, "{:?}", r.summary);
    assert_eq!(
        r.summary.segments_differing_cycles, 0,
        "perception unchanged"
    );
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
fn cli_sim_record_then_replay_json() {
    let (scenario, log) = (temp("short.toml"), temp("cli.mcap"));
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/open_field.toml");
    let text = std::fs::read_to_string(src).expect("scenario");
    let short: String = text
        .lines()
        .map(|l| match l.starts_with("duration_s") {
            true => "duration_s = 1.0\n".to_string(),
            false => format!("{l}\n"),
        })
        .collect();
    std::fs::write(&scenario, short).expect("write");
    let (s, l) = (scenario.to_str().unwrap(), log.to_str().unwrap());
    let (code, _, err) = morphoplan(&["sim", s, "--record", l]);
    assert!(code == 0 || code == 1, "{err}");
    let (code, out, err) = morphoplan(&["replay", l, "--json", "-"]);
    let _ = (std::fs::remove_file(&scenario), std::fs::remove_file(&log));
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("stdout is JSON");
    let sum = &v["summary"];
    assert_eq!(sum["cycles"], 11, "t = 0 … 1 s");
    for key in [
        "solve_ms_p50",
        "solve_ms_p99",
        "solve_ms_max",
        "sqp_iterations_mean",
    ] {
        assert!(sum[key].is_number(), "{key}: {sum}");
    }
    assert!(sum["statuses"].is_object() && sum["plans_compared"] == 11);
    assert_eq!(v["cycles"].as_array().map(Vec::len), Some(11));
    assert!(err.contains("replayed 11 cycles"), "{err}");
}

#[test]
fn cli_bad_inputs_exit_2_naming_the_file() {
    let garbage = temp("garbage.mcap");
    std::fs::write(&garbage, b"not a flight record at all").expect("write");
    let g = garbage.to_str().unwrap();
    for file in ["/nonexistent/flight.mcap", g] {
        let (code, _, err) = morphoplan(&["replay", file]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(file), "{err}");
    }
    let _ = std::fs::remove_file(&garbage);
    let (code, _, err) = morphoplan(&["sim", "--all", "config/scenarios", "--record", g]);
    assert_eq!(code, 2);
    assert!(err.contains("--record") && err.contains("--all"), "{err}");
    let (code, _, err) = morphoplan(&["sim", "--record", "/nonexistent/dir/x.mcap"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/dir/x.mcap"), "{err}");
}
