//! `morphoplan segments` from the outside: JSON output, exit codes and messages.
//!
//! tests/data/scan_wall.csv was written by a few lines of Python: 502 beams, bearing
//! b = 2πk/502, range 2 / cos b where |b| ≤ 50° (a wall 2 m ahead), `inf` elsewhere, with
//! beam 3 set to `nan` and beam 5 to `0`.
//!
//! tests/data/scan_two_walls.csv is an asymmetric scene (so a mirrored bearing cannot pass),
//! also written by a few lines of Python from the hit points, bearing atan2(east, north) in
//! [0, 2π) (clockwise from the nose = east of north at yaw 0), range hypot(north, east):
//! wall A at north 2.0 from east 0.30 to 1.50 every 0.04 m, wall B at east −1.20 from north
//! −0.40 to 0.80 every 0.04 m, 31 returns each, plus `inf` at 0° and 90°, `nan` at 180° and `0`
//! at 200°; sorted by bearing.

use std::process::Command;

fn segments(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .arg("segments")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run morphoplan");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn parse(json: &str) -> Vec<([f64; 2], [f64; 2], usize)> {
    let v: serde_json::Value = serde_json::from_str(json).expect("JSON");
    v["segments"]
        .as_array()
        .expect("segments array")
        .iter()
        .map(|s| {
            let p = |k: &str| [s[k][0].as_f64().unwrap(), s[k][1].as_f64().unwrap()];
            (
                p("start_m"),
                p("end_m"),
                s["cluster"].as_u64().unwrap() as usize,
            )
        })
        .collect()
}

#[test]
fn wall_scan_gives_one_segment_in_the_world_frame() {
    let (code, out, err) = segments(&["tests/data/scan_wall.csv"]);
    assert_eq!(code, 0, "{err}");
    let s = parse(&out);
    assert_eq!(s.len(), 1, "{out}");
    // The 3.75 m crop keeps |b| ≤ acos(2 / 3.75) = 57.8°, so all of the ±50° wall; its
    // outermost beams are k = ±69 (69 · 2π/502 = 49.5°): east ±2 tan 49.5° = ±2.3402 m.
    let (a, b, _) = s[0];
    assert!(
        (a[0] - 2.0).abs() < 1e-6 && (b[0] - 2.0).abs() < 1e-6,
        "{out}"
    );
    let edge = 2.0 * (69.0 * std::f64::consts::TAU / 502.0).tan();
    assert!(
        (a[1] + edge).abs() < 1e-4 && (b[1] - edge).abs() < 1e-4,
        "{out}"
    );
}

#[test]
fn pose_moves_and_turns_the_segments() {
    // Nose east at (1, 2): the wall lies 2 m east, at east 4.
    let (code, out, err) = segments(&[
        "tests/data/scan_wall.csv",
        "--pose",
        "1,2,1.5707963267948966",
    ]);
    assert_eq!(code, 0, "{err}");
    let s = parse(&out);
    assert_eq!(s.len(), 1);
    assert!(
        (s[0].0[1] - 4.0).abs() < 1e-6 && (s[0].1[1] - 4.0).abs() < 1e-6,
        "{out}"
    );
    let (code, out, _) = segments(&["tests/data/scan_wall.csv", "--pose", "-1,-2,0"]);
    assert_eq!(code, 0);
    assert!((parse(&out)[0].0[0] - 1.0).abs() < 1e-6, "{out}");
}

#[test]
fn config_changes_the_thresholds() {
    // A 1 m crop keeps nothing of a wall 2 m away.
    let dir = std::env::temp_dir().join(format!("morphoplan-seg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("crop.toml");
    std::fs::write(&cfg, "[perception]\nrange_crop_m = 1.0\n").unwrap();
    let (code, out, err) = segments(&[
        "tests/data/scan_wall.csv",
        "--config",
        cfg.to_str().unwrap(),
    ]);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), r#"{"segments":[]}"#);
}

#[test]
fn all_invalid_scan_is_no_segments_not_an_error() {
    let (code, out, err) = segments(&["tests/data/scan_all_invalid.csv"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.trim(), r#"{"segments":[]}"#);
}

#[test]
fn malformed_line_exits_2_naming_file_and_line() {
    let (code, _, err) = segments(&["tests/data/scan_malformed.csv"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("tests/data/scan_malformed.csv:4: range_m \"1.0;3\" is not a number"),
        "{err}"
    );
}

#[test]
fn bad_pose_missing_file_and_bad_config_exit_2() {
    let (code, _, err) = segments(&["tests/data/scan_wall.csv", "--pose", "1,2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--pose"), "{err}");
    let (code, _, err) = segments(&["tests/data/nope.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("tests/data/nope.csv: cannot read"), "{err}");
    assert_eq!(
        err.matches("os error").count(),
        1,
        "the OS error once: {err}"
    );
    let (code, _, err) = segments(&[
        "tests/data/scan_wall.csv",
        "--config",
        "tests/data/bad_negative_mass.toml",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad_negative_mass.toml: vehicle.mass_kg"),
        "{err}"
    );
}

/// `out` holds exactly the segments `want`, each in either direction, on distinct clusters.
fn assert_segments(out: &str, want: &[[[f64; 2]; 2]]) {
    let s = parse(out);
    assert_eq!(s.len(), want.len(), "{out}");
    let at = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-6;
    for w in want {
        assert!(
            s.iter()
                .any(|(a, b, _)| (at(*a, w[0]) && at(*b, w[1])) || (at(*a, w[1]) && at(*b, w[0]))),
            "no segment {w:?}: {out}"
        );
    }
    assert_ne!(s[0].2, s[1].2, "two walls, two clusters: {out}");
}

#[test]
fn two_walls_of_an_asymmetric_scan_land_where_drawn() {
    // The points lie exactly on the walls, so each segment runs between its first and last
    // return: wall A (2.0, 0.3)–(2.0, 1.5), wall B (−0.4, −1.2)–(0.8, −1.2). A bearing read
    // counterclockwise would put wall A at east −0.3…−1.5 and wall B at east +1.2.
    let (code, out, err) = segments(&["tests/data/scan_two_walls.csv"]);
    assert_eq!(code, 0, "{err}");
    assert_segments(
        &out,
        &[[[2.0, 0.3], [2.0, 1.5]], [[-0.4, -1.2], [0.8, -1.2]]],
    );
}

#[test]
fn two_walls_seen_nose_east_from_one_north_half_west() {
    // Pose (1.0, −0.5), yaw π/2: body (n, e) lands at world (1.0 − e, −0.5 + n), so wall A
    // runs (0.7, 1.5)–(−0.5, 1.5) and wall B (2.2, −0.9)–(2.2, 0.3). A yaw turned the other
    // way (world (1.0 + e, −0.5 − n)) would put wall A at east −2.5.
    let (code, out, err) = segments(&[
        "tests/data/scan_two_walls.csv",
        "--pose",
        "1.0,-0.5,1.5707963267948966",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_segments(
        &out,
        &[[[0.7, 1.5], [-0.5, 1.5]], [[2.2, -0.9], [2.2, 0.3]]],
    );
}
