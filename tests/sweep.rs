//! `morphoplan sweep`: the pool size changes nothing but wall-clock columns, shards merge to
//! the unsharded table, and bad input is refused naming what was wrong. Short flights (2 s of
//! open_field and of the narrow window's approach) keep it to a few seconds.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("morphoplan-sweep-{}-{name}", std::process::id()))
}

/// `name`'s scenario with a 2 s flight, under a temporary file.
fn short(name: &str, tag: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/scenarios/{name}.toml"));
    let text = std::fs::read_to_string(src).expect("scenario");
    let text: String = text
        .lines()
        .map(|l| match l.starts_with("duration_s") {
            true => "duration_s = 2.0\n".to_string(),
            false => format!("{l}\n"),
        })
        .collect();
    let path = tmp(&format!("{tag}-{name}.toml"));
    std::fs::write(&path, text).expect("write");
    path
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

/// Rows of a CSV without the wall-clock columns (the last two: solve p50 and p99).
fn deterministic(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).expect("csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    assert!(header.ends_with(",solve_p50_ms,solve_p99_ms"), "{header}");
    lines
        .map(|l| l.rsplitn(3, ',').nth(2).expect("columns").to_string())
        .collect()
}

fn sweep(scenarios: &[&str], extra: &[&str], out: &Path) -> String {
    let mut args = vec!["sweep"];
    args.extend(scenarios);
    args.extend([
        "--seeds",
        "1..2",
        "--set",
        "",
        "--set",
        "sim.lidar_noise_std_m=0.02",
    ]);
    args.extend(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    let (code, stdout, err) = morphoplan(&args);
    assert_eq!(code, 0, "{err}");
    stdout
}

#[test]
fn one_or_two_jobs_and_shards_give_the_same_rows() {
    let (a, b) = (short("open_field", "rows"), short("narrow_window", "rows"));
    let s = [a.to_str().unwrap(), b.to_str().unwrap()];
    let outs: Vec<PathBuf> = ["j1", "j2", "s1", "s2", "merged"]
        .iter()
        .map(|n| tmp(&format!("{n}.csv")))
        .collect();
    let table = sweep(&s, &["--jobs", "1"], &outs[0]);
    sweep(&s, &["--jobs", "2"], &outs[1]);
    sweep(&s, &["--jobs", "2", "--shard", "1/2"], &outs[2]);
    sweep(&s, &["--jobs", "1", "--shard", "2/2"], &outs[3]);
    let (o2, o3, o4) = (
        outs[2].to_str().unwrap(),
        outs[3].to_str().unwrap(),
        outs[4].to_str().unwrap(),
    );
    // The second shard first: merge orders by flight.
    let (code, _, err) = morphoplan(&["sweep", "--merge", o3, o2, "--out", o4]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Vec<String>> = [0, 1, 4].iter().map(|&i| deterministic(&outs[i])).collect();
    let shard_rows = (deterministic(&outs[2]).len(), deterministic(&outs[3]).len());
    for p in outs.iter().chain([&a, &b]) {
        let _ = std::fs::remove_file(p);
    }
    // 2 scenarios × 2 settings × 2 seeds, split 4 + 4.
    assert_eq!(rows[0].len(), 8, "{:?}", rows[0]);
    assert_eq!(shard_rows, (4, 4));
    assert_eq!(rows[0], rows[1], "--jobs 1 and --jobs 2");
    assert_eq!(rows[0], rows[2], "shards merged");
    assert!(rows[0][0].starts_with("0,open_field,1,,"), "{}", rows[0][0]);
    assert!(
        rows[0][3].starts_with("3,open_field,2,sim.lidar_noise_std_m=0.02,"),
        "{}",
        rows[0][3]
    );
    assert!(
        table.contains("| narrow_window | sim.lidar_noise_std_m=0.02 | 2 |"),
        "{table}"
    );
}

#[test]
fn merge_refuses_other_headers_and_overlapping_shards() {
    let (a, b, out) = (tmp("m-a.csv"), tmp("m-b.csv"), tmp("m-out.csv"));
    let s = short("open_field", "merge");
    let sp = s.to_str().unwrap();
    let (code, _, err) = morphoplan(&["sweep", sp, "--seeds", "3", "--out", a.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (ap, bp, op) = (
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let (code, _, dup) = morphoplan(&["sweep", "--merge", ap, ap, "--out", op]);
    std::fs::write(&b, "scenario,seed\nx,1\n").expect("write");
    let (code2, _, hdr) = morphoplan(&["sweep", "--merge", ap, bp, "--out", op]);
    for p in [&a, &b, &out, &s] {
        let _ = std::fs::remove_file(p);
    }
    assert_eq!(code, 2, "{dup}");
    assert!(dup.contains("also in") && dup.contains("seed 3"), "{dup}");
    assert_eq!(code2, 2, "{hdr}");
    assert!(hdr.contains(bp) && hdr.contains("header"), "{hdr}");
}

#[test]
fn bad_settings_seeds_and_shards_are_errors_naming_them() {
    let s = short("open_field", "bad");
    let sp = s.to_str().unwrap();
    let out = tmp("bad.csv");
    let o = out.to_str().unwrap();
    for (args, names) in [
        (
            vec!["--seeds", "1..2", "--set", "sim.no_such_key=1"],
            "no_such_key",
        ),
        (
            vec!["--seeds", "1..2", "--set", "sim.lidar_noise_std_m=-3"],
            "lidar_noise_std_m",
        ),
        (vec!["--seeds", "2..1"], "--seeds"),
        (vec!["--seeds", "1", "--shard", "3/2"], "--shard"),
    ] {
        let mut a = vec!["sweep", sp];
        a.extend(args);
        a.extend(["--out", o]);
        let (code, _, err) = morphoplan(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains(names), "{a:?}: {err}");
    }
    let _ = std::fs::remove_file(&s);
    assert!(!out.exists(), "nothing written on bad input");
}

#[test]
fn sim_all_flies_a_folder_through_the_same_engine() {
    let dir = tmp("suite");
    std::fs::create_dir_all(&dir).expect("dir");
    for name in ["open_field", "narrow_window"] {
        let p = short(name, "suite");
        std::fs::rename(&p, dir.join(format!("{name}.toml"))).expect("move");
    }
    let d = dir.to_str().unwrap();
    let (code, out, err) = morphoplan(&["sim", "--all", d, "--jobs", "2", "--json", "-"]);
    let _ = std::fs::remove_dir_all(&dir);
    // 2 s is too short to arrive: the expectations are not met (exit 1), the table is there.
    assert_eq!(code, 1, "{err}");
    // --json -: the table on stderr, the rows as JSON on stdout, in the same order.
    let names: Vec<&str> = err
        .lines()
        .filter_map(|l| l.strip_prefix("| "))
        .filter_map(|l| l.split(" |").next())
        .collect();
    assert_eq!(names, ["scenario", "narrow_window", "open_field"], "{err}");
    let rows: serde_json::Value =
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let json_names: Vec<&str> = rows
        .as_array()
        .expect("rows")
        .iter()
        .filter_map(|r| r["scenario"].as_str())
        .collect();
    assert_eq!(json_names, names[1..], "{out}");
}
