//! `morphoplan plan PROBLEM.json` from the outside, on the problems in tests/data: exit codes,
//! the JSON shape, the status, and the planned inputs and joint angle inside their bounds.
//! A config with a 10 s budget makes the status independent of this machine's load.

use morphoplan::config::Config;
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// A folder of its own for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("morphoplan-cli-plan-{}-{test}", std::process::id()));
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

fn plan(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .arg("plan")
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

fn unbounded_config(dir: &Scratch) -> PathBuf {
    let p = dir.path("budget.toml");
    std::fs::write(&p, "[mpc]\ntime_budget_ms = 10000.0\n").unwrap();
    p
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("number: {x}")))
        .collect()
}

fn problem(file: &str) -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(file);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Solves `file` and checks what every plan must satisfy; returns the output.
fn solve(dir: &Scratch, file: &str, repeat: usize) -> Value {
    let cfg = unbounded_config(dir);
    let (code, out, err) = plan(&[
        file,
        "--config",
        cfg.to_str().unwrap(),
        "--repeat",
        &repeat.to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "clearance_slack_m",
            "cost",
            "iterations",
            "plan",
            "qp_iterations",
            "repeats",
            "solve_ms",
            "status"
        ],
        "{out}"
    );
    // Converged, or settled: the nodes flown before the next cycle stopped changing (the
    // equivalence with a fully converged plan is checked in tests/mpc.rs).
    assert!(
        v["status"] == "Converged" || v["status"] == "Settled",
        "{file}: {}",
        v["status"]
    );
    let iterations = v["iterations"].as_u64().unwrap();
    assert!(iterations >= 1);
    // Every SQP iteration solves one QP of at least one interior-point iteration.
    assert!(v["qp_iterations"].as_u64().unwrap() >= iterations, "{out}");
    let slack = v["clearance_slack_m"].as_f64().unwrap();
    assert!((0.0..1.0).contains(&slack), "{out}");
    assert_eq!(v["repeats"].as_u64(), Some(repeat as u64));
    let t = &v["solve_ms"];
    let (p50, p99, max) = (
        t["p50"].as_f64().unwrap(),
        t["p99"].as_f64().unwrap(),
        t["max"].as_f64().unwrap(),
    );
    assert!(0.0 < p50 && p50 <= p99 && p99 <= max, "{t}");
    for k in ["tracking", "control", "obstacle"] {
        assert!(
            v["cost"][k].as_f64().unwrap() >= 0.0,
            "cost.{k}: {}",
            v["cost"]
        );
    }

    // N = 25 stages of 0.1 s (the defaults): 26 states, 25 inputs.
    let d = Config::default();
    let p = &v["plan"];
    let n = d.mpc.horizon_steps;
    let t_s = numbers(&p["t_s"]);
    assert_eq!(t_s.len(), n + 1);
    for (k, t) in t_s.iter().enumerate() {
        assert!((t - k as f64 * d.mpc.dt_s).abs() < 1e-9, "t_s[{k}] = {t}");
    }
    let pos = p["position_ned_m"].as_array().unwrap();
    assert_eq!(pos.len(), n + 1);
    assert!(pos.iter().all(|x| numbers(x).len() == 3));
    assert_eq!(numbers(&p["yaw_rad"]).len(), n + 1);
    let joint = numbers(&p["joint_rad"]);
    assert_eq!(joint.len(), n + 1);
    let thrust = p["thrust_n"].as_array().unwrap();
    assert_eq!(thrust.len(), n);
    let torque = numbers(&p["joint_torque_nm"]);
    assert_eq!(torque.len(), n);

    // Stage 0 is the problem's state (an equality the QP meets to its tolerance).
    let s = &problem(file)["state"];
    let near = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
    assert!(
        near(&numbers(&pos[0]), &numbers(&s["position_ned_m"])),
        "{file}: {}",
        pos[0]
    );
    assert!(
        near(&joint[..1], &[s["joint_rad"].as_f64().unwrap()]),
        "{file}: {}",
        joint[0]
    );

    // Bounds: per-rotor thrust, joint torque, joint angle.
    let (v_cfg, eps) = (&d.vehicle, 1e-6);
    for (k, u) in thrust.iter().enumerate() {
        let u = numbers(u);
        assert_eq!(u.len(), 4);
        for f in u {
            assert!(
                f >= v_cfg.thrust_min_n - eps && f <= v_cfg.thrust_max_n + eps,
                "{file}: stage {k} thrust {f} N outside [{}, {}]",
                v_cfg.thrust_min_n,
                v_cfg.thrust_max_n
            );
        }
    }
    for (k, tau) in torque.iter().enumerate() {
        assert!(
            tau.abs() <= v_cfg.joint_torque_max_nm + eps,
            "{file}: stage {k} torque {tau}"
        );
    }
    for (k, a) in joint.iter().enumerate() {
        assert!(
            *a >= -eps && *a <= v_cfg.joint_max_rad + eps,
            "{file}: stage {k} joint {a}"
        );
    }
    v
}

#[test]
fn window_problem_converges_within_bounds_and_folds_for_the_slot() {
    let dir = Scratch::new("window");
    let v = solve(&dir, "tests/data/window_problem.json", 1);
    // The slot (0.3175 m wide, wall face at north 1.273) is 0.67 m ahead: the plan folds.
    let joint = numbers(&v["plan"]["joint_rad"]);
    let folded = joint.iter().cloned().fold(0.0, f64::max);
    assert!(folded > 1.0, "max joint angle {folded} rad");
}

#[test]
fn pillars_problem_converges_within_bounds_and_repeats() {
    let dir = Scratch::new("pillars");
    let v = solve(&dir, "tests/data/pillars_problem.json", 3);
    // The plan heads along the reference (north) from north 0.3.
    let pos = v["plan"]["position_ned_m"].as_array().unwrap();
    let end = numbers(&pos[pos.len() - 1]);
    assert!(end[0] > 0.5, "plan end {end:?}");
}

#[test]
fn a_vehicle_falling_at_5_mps_brakes_at_full_thrust_and_never_beyond() {
    let dir = Scratch::new("falling");
    // The window problem without obstacles, sinking at 5 m/s: stopping within the horizon
    // needs the thrust bound, so the bound is active and must hold.
    let mut pb = problem("tests/data/window_problem.json");
    pb["state"]["velocity_ned_mps"] = serde_json::json!([0.0, 0.0, 5.0]);
    pb["segments"] = serde_json::json!([]);
    let file = dir.path("falling.json");
    std::fs::write(&file, pb.to_string()).unwrap();
    let v = solve(&dir, file.to_str().unwrap(), 1);
    let max = v["plan"]["thrust_n"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(numbers)
        .fold(0.0, f64::max);
    let bound = Config::default().vehicle.thrust_max_n;
    assert!(
        max > bound - 1e-3,
        "thrust peaks at {max} N, the bound {bound} N is not reached"
    );
}

#[test]
fn bad_problems_exit_2_naming_the_file() {
    let dir = Scratch::new("bad");
    let (code, out, err) = plan(&["tests/data/no_such_problem.json"]);
    assert_eq!((code, out.as_str()), (2, ""));
    assert!(
        err.contains("tests/data/no_such_problem.json: cannot read"),
        "{err}"
    );

    let bad = dir.path("bad.json");
    std::fs::write(&bad, r#"{"state": {}}"#).unwrap();
    let (code, _, err) = plan(&[bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("invalid planning problem") && err.contains("position_ned_m"),
        "{err}"
    );

    // A problem without waypoints is rejected by the planner, not solved.
    let mut v = problem("tests/data/window_problem.json");
    v["reference"]["waypoints_m"] = Value::Array(vec![]);
    let empty = dir.path("no_waypoints.json");
    std::fs::write(&empty, v.to_string()).unwrap();
    let (code, _, err) = plan(&[empty.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("rejected"), "{err}");

    let (code, _, err) = plan(&[
        "tests/data/window_problem.json",
        "--config",
        "tests/data/bad_unknown_key.toml",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("bad_unknown_key.toml"), "{err}");
}
