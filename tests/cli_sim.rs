//! `morphoplan sim` and `morphoplan replay` from the outside: exit codes 0 / 1 / 2 for met /
//! unmet `[expect]` / bad input, the `--json` metrics, a flight record replayed with its own
//! config (identical plans) and with another (`--config`), and a record write error in
//! mid-flight: reported at once, the flight finishes, exit 2, the file readable to the error.
//!
//! The worlds are short legs written here (a second or a few of flight each), so the whole
//! file runs in seconds.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A folder of its own for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("morphoplan-cli-sim-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_morphoplan"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(c: &mut Command) -> (i32, String, String) {
    let out = c.output().expect("run morphoplan");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

/// A level leg north from the origin to `goal_n` m at 1.2 m, with a wall whose face is at
/// east 2.0 (north −1 … 2), and the given `[expect]` lines.
fn leg(dir: &Scratch, name: &str, goal_n: f64, duration_s: f64, expect: &str) -> PathBuf {
    let text = format!(
        "name = \"{name}\"\ndescription = \"a short leg beside a wall\"\n\
         duration_s = {duration_s}\n\
         [start]\nposition_m = [0.0, 0.0]\naltitude_m = 1.2\nyaw_rad = 0.0\n\
         [goal]\nposition_m = [{goal_n}, 0.0]\naltitude_m = 1.2\ntolerance_m = 0.3\n\
         [reference]\nwaypoints_m = [[0.0, 0.0, 1.2], [{goal_n}, 0.0, 1.2]]\n\
         [expect]\n{expect}\n\
         [[obstacles]]\nshape = \"box\"\ncenter_m = [0.5, 2.1]\nsize_m = [3.0, 0.2]\n\
         height_m = [0.0, 2.5]\n"
    );
    let path = dir.path(&format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The `--json -` document, which follows the summary on stdout: from the first line that
/// opens an object or an array.
/// The `--json -` document: stdout carries it alone (the summary goes to stderr).
fn metrics(stdout: &str) -> Value {
    serde_json::from_str(stdout)
        .unwrap_or_else(|e| panic!("stdout is not one JSON document: {e}: {stdout}"))
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key}: {v}"))
}

#[test]
fn met_expectations_exit_0_with_the_json_metrics() {
    let dir = Scratch::new("met");
    let s = leg(
        &dir,
        "met",
        0.5,
        4.0,
        "reach_goal = true\nmax_joint_angle_rad = 0.05",
    );
    let (code, out, err) = run(bin().args(["sim", p(&s), "--seed", "7", "--json", "-"]));
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(err.contains("expectations: PASS"), "{err}");
    let m = metrics(&out);
    let keys: Vec<&str> = m.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "collided",
            "crf",
            "expect_failures",
            "expect_met",
            "first_contact",
            "guard_active_s",
            "max_deviation_m",
            "max_joint_angle_rad",
            "mean_deviation_m",
            "min_clearance_m",
            "min_planned_clearance_m",
            "min_planned_seen_clearance_m",
            "planner",
            "reached_goal",
            "scenario",
            "seed",
            "success",
            "time_to_goal_s"
        ]
    );
    assert_eq!(
        (m["scenario"].as_str(), m["seed"].as_u64()),
        (Some("met"), Some(7))
    );
    assert_eq!(m["crf"], true);
    assert_eq!(
        (
            m["reached_goal"].clone(),
            m["collided"].clone(),
            m["success"].clone()
        ),
        (true.into(), false.into(), true.into())
    );
    assert_eq!(
        (m["expect_met"].clone(), m["expect_failures"].clone()),
        (true.into(), serde_json::json!([]))
    );
    // 0.2 m of the 0.5 m leg is inside the goal's 0.3 m: at the nominal 0.2 m/s, about 1 s.
    let t = f(&m, "time_to_goal_s");
    assert!(t > 0.5 && t < 3.0, "time to goal {t}");
    // The wall's face is 2.0 m east; the unfolded footprint reaches l sin 45° + r_prop =
    // 0.228 · 0.7071 + 0.08 = 0.2412 m east of the centre, which flies within max_deviation
    // of east 0.
    let (clr, dev) = (f(&m, "min_clearance_m"), f(&m, "max_deviation_m"));
    assert!(
        (clr - (2.0 - 0.2412)).abs() <= dev + 1e-3,
        "clearance {clr}, deviation {dev}"
    );
    assert!(f(&m, "mean_deviation_m") <= dev && dev < 0.1);
    // No contact; every plan handed out stayed at least as clear as a node of the flight can
    // be from a wall 2 m away (within the same deviation).
    assert!(m["first_contact"].is_null(), "{m}");
    let planned = f(&m, "min_planned_clearance_m");
    assert!(
        planned > 1.5 && planned < 2.0,
        "planned clearance {planned}"
    );
    // Against the segments the LiDAR gave the planner, the wall's face as seen, the same
    // plans are as clear to within the range noise and the segments' fit.
    let seen = f(&m, "min_planned_seen_clearance_m");
    assert!((seen - planned).abs() < 0.05, "seen {seen}, true {planned}");
    assert!(f(&m, "max_joint_angle_rad") < 0.05);
    let pl = &m["planner"];
    let cycles = pl["cycles"].as_u64().unwrap();
    // One planner cycle per 0.1 s until the goal.
    assert!(
        (cycles as f64 - t / 0.1).abs() <= 1.5,
        "{cycles} cycles for {t} s"
    );
    assert_eq!(
        (pl["failures"].as_u64(), pl["deadline_misses"].is_u64()),
        (Some(0), true)
    );
    let (p50, p99, max) = (
        f(pl, "solve_ms_p50"),
        f(pl, "solve_ms_p99"),
        f(pl, "solve_ms_max"),
    );
    assert!(0.0 < p50 && p50 <= p99 && p99 <= max, "{pl}");
    assert!(f(pl, "sqp_iterations_mean") >= 1.0);

    // --json FILE writes the same document; --no-crf says so.
    let j = dir.path("met.json");
    let (code, out, err) = run(bin().args(["sim", p(&s), "--no-crf", "--json", p(&j)]));
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains('{'), "the JSON went to the file: {out}");
    let m: Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    assert_eq!(
        (m["crf"].clone(), m["success"].clone()),
        (false.into(), true.into())
    );
}

#[test]
fn unmet_expectations_exit_1_naming_them() {
    let dir = Scratch::new("unmet");
    // 1.5 m at 0.2 m/s takes longer than the 1 s allowed, and nothing here makes it fold.
    let s = leg(
        &dir,
        "unmet",
        1.5,
        1.0,
        "reach_goal = true\nmust_fold = true",
    );
    let (code, out, err) = run(bin().args(["sim", p(&s), "--json", "-"]));
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("expectations: FAIL ("), "{err}");
    let m = metrics(&out);
    assert_eq!(
        (
            m["reached_goal"].clone(),
            m["success"].clone(),
            m["expect_met"].clone()
        ),
        (false.into(), false.into(), false.into())
    );
    assert!(m["time_to_goal_s"].is_null(), "{m}");
    assert_eq!(
        m["expect_failures"].as_array().map(Vec::len),
        Some(2),
        "{m}"
    );
    // The whole second is flown: 10 cycles of 0.1 s.
    let cycles = m["planner"]["cycles"].as_u64().unwrap();
    assert!((10..=11).contains(&cycles), "{cycles}");
}

#[test]
fn all_exits_1_when_one_scenario_fails_and_0_when_all_pass() {
    let dir = Scratch::new("all");
    let all = dir.path("all");
    std::fs::create_dir_all(&all).unwrap();
    let met = leg(&dir, "all_met", 0.5, 4.0, "reach_goal = true");
    std::fs::copy(&met, all.join("a.toml")).unwrap();
    let (code, out, err) = run(bin().args(["sim", "--all", p(&all), "--json", "-"]));
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(err.contains("| all_met | on | yes |"), "{err}");
    assert_eq!(metrics(&out).as_array().map(Vec::len), Some(1), "{out}");
    let unmet = leg(&dir, "all_unmet", 1.5, 1.0, "reach_goal = true");
    std::fs::copy(&unmet, all.join("b.toml")).unwrap();
    let (code, out, err) = run(bin().args(["sim", "--all", p(&all), "--json", "-"]));
    assert_eq!(code, 1, "{out}\n{err}");
    let rows = metrics(&out);
    let names: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["all_met", "all_unmet"]);
    assert!(err.contains("| all_unmet | on | no |"), "{err}");
}

#[test]
fn bad_input_exits_2_naming_what_is_wrong() {
    let dir = Scratch::new("bad");
    let bad = dir.path("bad_key.toml");
    let text = std::fs::read_to_string(leg(&dir, "bad", 0.5, 1.0, "reach_goal = true")).unwrap();
    std::fs::write(
        &bad,
        text.replace("[expect]\n", "[expect]\nreach_gaol = true\n"),
    )
    .unwrap();
    let empty = dir.path("empty_dir");
    std::fs::create_dir_all(&empty).unwrap();
    let good = leg(&dir, "good", 0.5, 1.0, "reach_goal = true");
    let cases: [(Vec<&str>, &str); 5] = [
        (vec!["sim", p(&bad)], "expect.reach_gaol: unknown field"),
        (
            vec!["sim", "no/such/scenario.toml"],
            "no/such/scenario.toml: cannot read",
        ),
        (
            vec![
                "sim",
                p(&good),
                "--config",
                "tests/data/bad_negative_mass.toml",
            ],
            "vehicle.mass_kg",
        ),
        (vec!["sim", "--all", p(&empty)], "no scenario files"),
        (
            vec!["sim", "--all", p(&empty), "--record", "x.mcap"],
            "cannot be used with",
        ),
    ];
    for (args, says) in cases {
        let (code, _, err) = run(bin().args(&args));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

/// Flies `scenario` with `--record` and returns the record and the flight's metrics.
fn record(dir: &Scratch, scenario: &Path, name: &str) -> (PathBuf, Value) {
    let rec = dir.path(name);
    let (code, out, err) =
        run(bin().args(["sim", p(scenario), "--record", p(&rec), "--json", "-"]));
    assert_eq!(code, 0, "{out}\n{err}");
    (rec, metrics(&out))
}

#[test]
fn replay_with_the_recorded_config_reproduces_the_plans_and_another_config_differs() {
    let dir = Scratch::new("replay");
    let s = leg(&dir, "replayed", 0.5, 4.0, "reach_goal = true");
    let (rec, m) = record(&dir, &s, "replayed.mcap");
    let cycles = m["planner"]["cycles"].as_u64().unwrap();

    // --json -: the report on stdout, the summary on stderr.
    let (code, out, err) = run(bin().args(["replay", p(&rec), "--json", "-"]));
    assert_eq!(code, 0, "{err}");
    assert!(err.contains(&format!("replayed {cycles} cycles")), "{err}");
    let r: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let keys: Vec<&str> = r.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["cycles", "notes", "summary"]);
    let sum = &r["summary"];
    assert_eq!(sum["cycles"].as_u64(), Some(cycles));
    assert_eq!(r["cycles"].as_array().map(Vec::len), Some(cycles as usize));
    assert_eq!(
        (sum["truncated"].clone(), sum["plans_compared"].as_u64()),
        (false.into(), Some(cycles))
    );
    // The recorded config replayed without a time budget gives the recorded plans and segments.
    assert_eq!(f(sum, "plan_position_diff_max_m"), 0.0, "{sum}");
    assert_eq!(f(sum, "plan_joint_diff_max_rad"), 0.0, "{sum}");
    assert_eq!(sum["segments_differing_cycles"].as_u64(), Some(0), "{sum}");
    for c in r["cycles"].as_array().unwrap() {
        assert_eq!(c["status"], c["recorded_status"], "{c}");
        assert_eq!(
            (c["segments"].as_u64(), c["segments_identical"].clone()),
            (Some(1), true.into()),
            "{c}"
        );
    }

    // --config: a 1 m crop hides the wall 2 m away, so every cycle's segments differ;
    // --json FILE writes the report and the summary goes to stdout.
    let crop = dir.path("crop.toml");
    std::fs::write(&crop, "[perception]\nrange_crop_m = 1.0\n").unwrap();
    let j = dir.path("replay.json");
    let (code, out, err) =
        run(bin().args(["replay", p(&rec), "--config", p(&crop), "--json", p(&j)]));
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("segments: {cycles} cycles differ")),
        "{out}"
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    assert_eq!(
        r["summary"]["segments_differing_cycles"].as_u64(),
        Some(cycles)
    );
    assert!(r["cycles"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["segments"] == 0));

    // Bad input: a missing log, a file that is not MCAP, a bad config.
    let cases = [
        (vec!["replay", "no/such.mcap"], "no/such.mcap"),
        (vec!["replay", p(&s)], p(&s)),
        (
            vec![
                "replay",
                p(&rec),
                "--config",
                "tests/data/bad_unknown_key.toml",
            ],
            "bad_unknown_key.toml",
        ),
    ];
    for (args, says) in cases {
        let (code, _, err) = run(bin().args(&args));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn a_record_write_error_in_mid_flight_is_reported_and_the_file_reads_to_it() {
    let dir = Scratch::new("cut");
    // GIVEN a file size limit (RLIMIT_FSIZE, with SIGXFSZ ignored so a write past it fails
    // with EFBIG instead of killing the process) at half of what the full record takes
    let s = leg(&dir, "cut", 1.5, 12.0, "reach_goal = true");
    let (full, m) = record(&dir, &s, "full.mcap");
    let cycles = m["planner"]["cycles"].as_u64().unwrap();
    let limit_kib = std::fs::metadata(&full).unwrap().len() / 2 / 1024;
    assert!(
        cycles >= 20 && limit_kib >= 16,
        "test set-up: {cycles} cycles, {limit_kib} KiB"
    );
    let cut = dir.path("cut.mcap");
    let (code, out, err) = run(Command::new("bash")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "-c",
            &format!("trap '' XFSZ; ulimit -f {limit_kib}; exec \"$0\" \"$@\""),
            env!("CARGO_BIN_EXE_morphoplan"),
        ])
        .args(["sim", p(&s), "--record", p(&cut), "--json", "-"]));

    // THEN the error is reported during the flight, the flight still finishes as before, and
    // the exit is 2 because the record is incomplete
    assert_eq!(code, 2, "{out}\n{err}");
    let line = err
        .lines()
        .find(|l| l.contains("recording stopped at t"))
        .unwrap_or_else(|| panic!("{err}"));
    let t: f64 = line
        .split("recording stopped at t ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    let t_goal = f(&m, "time_to_goal_s");
    assert!(
        t > 0.0 && t < t_goal,
        "stopped at t {t} s of a {t_goal} s flight"
    );
    assert_eq!(
        err.matches("recording stopped").count(),
        1,
        "reported once: {err}"
    );
    assert!(err.contains("the flight record is incomplete"), "{err}");
    // (The summary and --json are written before the record is finished: neither is lost.)
    assert!(
        err.contains(&format!("planner: {cycles} cycles,")),
        "the flight went on: {err}"
    );
    assert!(err.contains("expectations: PASS"), "{err}");
    assert_eq!(
        metrics(&out)["planner"]["cycles"].as_u64(),
        Some(cycles),
        "{out}"
    );
    assert_eq!(std::fs::metadata(&cut).unwrap().len(), limit_kib * 1024);

    // AND the file replays up to the cut, saying it was cut short
    let (code, out, err) = run(bin().args(["replay", p(&cut), "--json", "-"]));
    assert_eq!(code, 0, "{err}");
    let r: Value = serde_json::from_str(&out).unwrap();
    let n = r["summary"]["cycles"].as_u64().unwrap();
    assert_eq!(r["summary"]["truncated"], true);
    assert!(n >= 1 && n < cycles, "{n} of {cycles} cycles replayed");
    assert!(err.contains("cut short"), "{err}");
    assert_eq!(f(&r["summary"], "plan_position_diff_max_m"), 0.0);
}
