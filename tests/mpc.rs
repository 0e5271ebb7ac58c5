//! The MPC end to end through `Planner::step` (run with `cargo test --release`).
//! No test here depends on this machine's speed: budgets are generous or the clock is fake.

use morphoplan::config::Config;
use morphoplan::model::footprint::Footprint;
use morphoplan::model::{hover_state, ix, State, VehicleParams};
use morphoplan::mpc::{Clock, PlanStatus, Planner, PlannerError, PlannerInput, PlannerOutput};
use morphoplan::perception::Segment;
use std::cell::Cell;
use std::f64::consts::FRAC_PI_2;

/// A clock that advances a fixed amount each time it is read.
struct FakeClock {
    t: Cell<f64>,
    tick_s: f64,
}

impl Clock for FakeClock {
    fn now_s(&self) -> f64 {
        let t = self.t.get();
        self.t.set(t + self.tick_s);
        t
    }
}

fn config(n: usize) -> Config {
    let mut cfg = Config::default();
    cfg.mpc.horizon_steps = n;
    // Never binding: these tests judge solutions, not speed (the caps, the settling rule and
    // the budget of the defaults are judged by the closed-loop suite).
    cfg.mpc.max_sqp_iterations = 50;
    cfg.mpc.warm_sqp_iterations = 50;
    cfg.mpc.settle_tol = 0.0;
    cfg.mpc.time_budget_ms = 10_000.0;
    cfg
}

fn plan(
    planner: &mut Planner,
    x: State,
    segs: &[Segment],
    wps: &[[f64; 3]],
    t: f64,
) -> PlannerOutput {
    let clock = FakeClock {
        t: Cell::new(0.0),
        tick_s: 0.0,
    };
    planner
        .step(&PlannerInput {
            state: x,
            segments: segs,
            reference: wps,
            time_s: t,
            clock: &clock,
        })
        .expect("valid input")
}

/// narrow_window as a LiDAR south of it sees it: the wall faces and the slot's sides.
fn window_segments() -> Vec<Segment> {
    let (s, n) = (1.273, 1.527);
    let (w, e) = (0.15875, 0.4128);
    vec![
        Segment {
            start_m: [s, w],
            end_m: [s, 5.4],
            cluster: 0,
        },
        Segment {
            start_m: [s, -5.4],
            end_m: [s, -w],
            cluster: 1,
        },
        Segment {
            start_m: [s, w],
            end_m: [n, w],
            cluster: 0,
        },
        Segment {
            start_m: [s, -w],
            end_m: [n, -w],
            cluster: 1,
        },
        Segment {
            start_m: [n, w],
            end_m: [n, e],
            cluster: 0,
        },
        Segment {
            start_m: [n, -e],
            end_m: [n, -w],
            cluster: 1,
        },
    ]
}

fn point_seg(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

/// Smallest clearance of the footprint (prop discs, and the arm bars sampled) to the segments.
fn footprint_clearance(x: &State, segs: &[Segment]) -> f64 {
    let prm = VehicleParams::default();
    let fp = Footprint::at(&prm, [x[ix::PN], x[ix::PE]], x[ix::YAW], x[ix::ALPHA]);
    let mut best = f64::INFINITY;
    for s in segs {
        for r in fp.rotors_m {
            best = best.min(point_seg(r, s.start_m, s.end_m) - prm.prop_radius_m);
        }
        for arm in fp.arms_m {
            for i in 0..=20 {
                let t = i as f64 / 20.0;
                let p = [
                    arm[0][0] + t * (arm[1][0] - arm[0][0]),
                    arm[0][1] + t * (arm[1][1] - arm[0][1]),
                ];
                best = best.min(point_seg(p, s.start_m, s.end_m));
            }
        }
    }
    best
}

fn assert_within_bounds(out: &PlannerOutput, cfg: &Config) {
    let v = &cfg.vehicle;
    let tilt = cfg.mpc.tilt_max_deg.to_radians() + 1e-6;
    for u in &out.plan.u {
        for t in &u[..4] {
            assert!(
                *t >= v.thrust_min_n - 1e-6 && *t <= v.thrust_max_n + 1e-6,
                "thrust {t}"
            );
        }
        assert!(u[4].abs() <= v.joint_torque_max_nm + 1e-6);
    }
    for x in &out.plan.x[1..] {
        assert!(x[ix::ROLL].abs() <= tilt && x[ix::PITCH].abs() <= tilt);
        assert!(x[ix::ALPHA] >= -1e-6 && x[ix::ALPHA] <= v.joint_max_rad + 1e-6);
        assert!(x[ix::ALPHA_DOT].abs() <= v.servo_rate_max_radps + 1e-6);
        let r_max = cfg.mpc.yaw_rate_max_radps;
        assert!(
            r_max == 0.0 || x[ix::R].abs() <= r_max + 1e-6,
            "yaw rate {}",
            x[ix::R]
        );
    }
}

#[test]
fn a_turn_is_planned_within_the_yaw_rate_bound_and_would_be_faster_without_it() {
    // A reference that leaves east from a vehicle facing north: the travel yaw turns by π/2.
    let fastest = |r_max: f64| {
        let mut cfg = config(25);
        cfg.mpc.yaw_rate_max_radps = r_max;
        let mut p = Planner::new(&cfg);
        let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
        let out = plan(&mut p, x0, &[], &[[0.0, 0.0, 1.2], [0.0, 2.0, 1.2]], 0.0);
        assert!(out.status.is_success(), "{:?}", out.status);
        assert_within_bounds(&out, &cfg);
        let r = out.plan.x[1..]
            .iter()
            .map(|x| x[ix::R].abs())
            .fold(0.0, f64::max);
        (r, out.plan.x[5][ix::YAW], out.plan.x[25][ix::YAW])
    };
    let (free, early_free, _) = fastest(0.0);
    let (bounded, early, end) = fastest(0.6);
    assert!(
        free > 0.6 + 0.1,
        "test set-up: the free turn peaks at {free} rad/s"
    );
    assert!(bounded <= 0.6 + 1e-6, "{bounded}");
    // Bounded, it turns slower and still ends facing the path. (The bound is on the body
    // rate r: tilted, dψ/dt = (q sin φ + r cos φ)/cos θ differs from it.)
    assert!(early < early_free - 0.1, "{early} vs {early_free}");
    assert!(end > 1.2, "{end}");
}

#[test]
fn hover_stays_hover() {
    let cfg = config(25);
    let mut p = Planner::new(&cfg);
    let x0 = hover_state([0.5, -0.3, -1.2], 0.4);
    let out = plan(&mut p, x0, &[], &[[0.5, -0.3, 1.2]], 0.0);
    assert_eq!(out.status, PlanStatus::Converged, "{out:?}");
    for x in &out.plan.x {
        assert!(
            (x[0] - 0.5).abs() < 1e-3 && (x[1] + 0.3).abs() < 1e-3 && (x[2] + 1.2).abs() < 1e-3
        );
        assert!(x[ix::ALPHA].abs() < 1e-3);
    }
}

#[test]
fn position_step_converges_within_bounds_and_tolerance() {
    let cfg = config(25);
    let mut p = Planner::new(&cfg);
    let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    let out = plan(&mut p, x0, &[], &[[0.0, 0.0, 1.2], [1.0, 0.5, 1.5]], 0.0);
    assert_eq!(
        out.status,
        PlanStatus::Converged,
        "{:?} after {} iterations",
        out.status,
        out.iterations
    );
    assert!(
        out.stationarity <= cfg.mpc.stationarity_tol && out.feasibility <= cfg.mpc.feasibility_tol
    );
    assert_within_bounds(&out, &cfg);
    // It moves towards the reference: north and up.
    let end = out.plan.x[25];
    assert!(end[0] > 0.1 && end[2] < -1.2, "{end:?}");
}

#[test]
fn horizon_of_fifty_works() {
    let cfg = config(50);
    let mut p = Planner::new(&cfg);
    let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    let out = plan(&mut p, x0, &[], &[[0.0, 0.0, 1.2], [2.0, 0.0, 1.2]], 0.0);
    assert_eq!(out.status, PlanStatus::Converged);
    assert_eq!(
        (out.plan.x.len(), out.plan.u.len(), out.plan.t_s.len()),
        (51, 50, 51)
    );
    assert_within_bounds(&out, &cfg);
}

/// Closed loop on the model itself (perfect prediction): fly the first stage of each plan.
fn fly_window(crf: bool, cycles: usize) -> (Vec<PlannerOutput>, Vec<State>) {
    let mut cfg = config(25);
    cfg.cost.crf = crf;
    let mut p = Planner::new(&cfg);
    let wps = [[-1.5, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let segs = window_segments();
    let mut x = hover_state([0.6, 0.0, -1.2], 0.0);
    x[ix::VN] = 0.2;
    let mut outs = Vec::new();
    let mut xs = vec![x];
    for c in 0..cycles {
        let out = plan(&mut p, x, &segs, &wps, c as f64 * 0.1);
        x = out.plan.x[1];
        xs.push(x);
        outs.push(out);
    }
    (outs, xs)
}

#[test]
fn window_plan_folds_and_threads_the_slot_without_touching() {
    let (outs, xs) = fly_window(true, 60);
    let segs = window_segments();
    for (c, out) in outs.iter().enumerate() {
        assert!(out.status.is_success(), "cycle {c}: {:?}", out.status);
        for x in &out.plan.x {
            let clr = footprint_clearance(x, &segs);
            assert!(
                clr > 0.0,
                "cycle {c}: planned footprint touches the wall ({clr:.4} m) at {x:?}"
            );
        }
    }
    // The flown states pass the slot folded.
    let inside: Vec<&State> = xs
        .iter()
        .filter(|x| x[0] > 1.273 - 0.05 && x[0] < 1.527 + 0.05)
        .collect();
    assert!(
        !inside.is_empty(),
        "never reached the slot: last {:?}",
        xs.last()
    );
    for x in inside {
        assert!(
            x[ix::ALPHA] > FRAC_PI_2 - 0.15,
            "not folded in the slot: {x:?}"
        );
        assert!(x[1].abs() < 0.08);
    }
}

#[test]
fn baseline_cost_does_not_enter_the_slot() {
    let (outs, _) = fly_window(false, 30);
    for out in &outs {
        for x in &out.plan.x {
            assert!(x[0] < 1.273, "baseline planned into the slot: {x:?}");
        }
    }
}

#[test]
fn invalid_input_is_rejected_and_the_next_is_planned() {
    let cfg = config(25);
    let mut p = Planner::new(&cfg);
    let clock = FakeClock {
        t: Cell::new(0.0),
        tick_s: 0.0,
    };
    let mut bad = hover_state([0.0, 0.0, -1.2], 0.0);
    bad[ix::VE] = f64::NAN;
    let wps = [[0.0, 0.0, 1.2], [1.0, 0.0, 1.2]];
    let e = p.step(&PlannerInput {
        state: bad,
        segments: &[],
        reference: &wps,
        time_s: 0.0,
        clock: &clock,
    });
    assert_eq!(
        e.unwrap_err(),
        PlannerError::NonFiniteState { index: ix::VE }
    );
    let e = p.step(&PlannerInput {
        state: hover_state([0.0; 3], 0.0),
        segments: &[],
        reference: &[],
        time_s: 0.0,
        clock: &clock,
    });
    assert!(matches!(e, Err(PlannerError::Reference(_))));
    let out = plan(&mut p, hover_state([0.0, 0.0, -1.2], 0.0), &[], &wps, 0.1);
    assert_eq!(out.status, PlanStatus::Converged);
}

#[test]
fn unsolvable_qp_falls_back_without_crashing() {
    // GIVEN a QP iteration cap too small for Clarabel to finish: every QP fails
    let mut cfg = config(25);
    cfg.mpc.qp_max_iterations = 5;
    let mut p = Planner::new(&cfg);
    let wps = [[0.0, 0.0, 1.2], [3.0, 1.0, 1.2]];
    let mut x = hover_state([0.0, 0.0, -1.2], 0.0);
    x[ix::VN] = 0.5;
    let mut statuses = Vec::new();
    for c in 0..5 {
        let out = plan(&mut p, x, &window_segments(), &wps, c as f64 * 0.1);
        assert!(out.plan.x.iter().flatten().all(|v| v.is_finite()));
        statuses.push(out.status.clone());
        x = out.plan.x[1];
    }
    // THEN no plan was optimized, and the planner flew a fallback (braking/hold) plan
    assert!(statuses.iter().all(|s| !s.is_success()), "{statuses:?}");
    assert!(
        matches!(statuses[0], PlanStatus::Fallback { .. }),
        "{statuses:?}"
    );
    assert!(p.take_failed_qp().is_some());
}

#[test]
fn time_budget_stops_the_loop_with_the_best_iterate() {
    // GIVEN a clock that advances 10 ms per reading and a 60 ms budget
    let mut cfg = config(25);
    cfg.mpc.time_budget_ms = 60.0;
    let mut p = Planner::new(&cfg);
    let clock = FakeClock {
        t: Cell::new(0.0),
        tick_s: 0.010,
    };
    let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    let wps = [[0.0, 0.0, 1.2], [2.0, 1.0, 2.0]];
    let out = p
        .step(&PlannerInput {
            state: x0,
            segments: &window_segments(),
            reference: &wps,
            time_s: 0.0,
            clock: &clock,
        })
        .unwrap();
    // THEN the loop stopped on the budget after a few iterations, never the cap
    assert!(
        out.iterations >= 1 && out.iterations < cfg.mpc.max_sqp_iterations,
        "{}",
        out.iterations
    );
    assert!(
        matches!(
            out.status,
            PlanStatus::TimeBudget | PlanStatus::Fallback { .. } | PlanStatus::Converged
        ),
        "{:?}",
        out.status
    );
    assert!(out.plan.x.iter().flatten().all(|v| v.is_finite()));
}

/// A planning problem file of tests/data (the `plan` command's format, read here by hand).
fn data_problem(name: &str) -> (State, Vec<Segment>, Vec<[f64; 3]>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let arr = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_f64().unwrap())
            .collect()
    };
    let s = &v["state"];
    let mut x = [0.0; 14];
    x[0..3].copy_from_slice(&arr(&s["position_ned_m"]));
    x[3..6].copy_from_slice(&arr(&s["velocity_ned_mps"]));
    x[6..9].copy_from_slice(&arr(&s["euler_rad"]));
    x[9..12].copy_from_slice(&arr(&s["body_rates_radps"]));
    x[ix::ALPHA] = s["joint_rad"].as_f64().unwrap();
    x[ix::ALPHA_DOT] = s["joint_rate_radps"].as_f64().unwrap();
    let segs = serde_json::from_value(v["segments"].clone()).unwrap();
    let wps = v["reference"]["waypoints_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| {
            let a = arr(w);
            [a[0], a[1], a[2]]
        })
        .collect();
    (x, segs, wps)
}

#[test]
fn a_settled_solve_flies_the_same_as_a_converged_one() {
    // GIVEN the window and pillars problems solved to the KKT tolerances and with the default
    // settling rule (stop once a step moves no flown node by 1 mm)
    for name in ["window_problem.json", "pillars_problem.json"] {
        let (x0, segs, wps) = data_problem(name);
        let full = plan(&mut Planner::new(&config(25)), x0, &segs, &wps, 0.0);
        let mut cfg = config(25);
        cfg.mpc.settle_tol = 1e-3;
        let settled = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
        assert!(full.status.is_success() && settled.status.is_success());
        // The settling rule is what ended the cycle, on the window one iteration before the
        // KKT tolerances would have (3 against 4; on the pillars both end at the third)
        assert_eq!(settled.status, PlanStatus::Settled, "{name}");
        assert!(settled.iterations <= full.iterations);
        if name == "window_problem.json" {
            assert!(
                settled.iterations < full.iterations,
                "{} vs {}",
                settled.iterations,
                full.iterations
            );
        }
        // THEN the nodes flown before the next cycle (one stage plus the 0.35 s lead, and the
        // node after: 0 … 6) agree within 2 mm and 2 mrad
        for k in 0..=6 {
            let (a, b) = (settled.plan.x[k], full.plan.x[k]);
            for i in [ix::PN, ix::PE, ix::PD, ix::YAW, ix::ALPHA] {
                assert!(
                    (a[i] - b[i]).abs() < 2e-3,
                    "{name} node {k} state {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
        }
    }
}

/// States of a level vehicle at hover thrust drifting under a steady push (north, east),
/// every 0.1 s.
fn pushed_states(push_mps2: [f64; 2], cycles: usize) -> Vec<(f64, State)> {
    (0..cycles)
        .map(|k| {
            let t = 0.1 * k as f64;
            let [n, e] = push_mps2.map(|a| 0.5 * a * t * t);
            let mut x = hover_state([n, e, -1.0], 0.0);
            x[ix::VN] = push_mps2[0] * t;
            x[ix::VE] = push_mps2[1] * t;
            (t, x)
        })
        .collect()
}

#[test]
fn a_steady_push_is_fed_forward_against_itself_and_the_setpoint_carries_it() {
    // GIVEN a level hovering vehicle that accelerates 0.4 m/s² north and 0.6 m/s² east (a
    // push: its thrust points straight up), seen by the planner at 10 Hz for 2 s
    let wps = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    let mut planner = Planner::new(&config(10));
    let mut last = None;
    for (t, x) in pushed_states([0.4, 0.6], 21) {
        last = Some(plan(&mut planner, x, &[], &wps, t));
    }
    let out = last.expect("planned");
    // THEN the plan's feed-forward opposes the push (time constant 0.3 s: settled after 2 s)
    let ff = out.plan.feedforward_ned_mps2;
    assert!(
        (ff[0] + 0.4).abs() < 0.01 && (ff[1] + 0.6).abs() < 0.01 && ff[2] == 0.0,
        "{ff:?}"
    );
    // AND the setpoint sent to the follower is the plan's own slope plus it
    let t = out.plan.t_s[0] + 0.05;
    let sp = morphoplan::link::setpoint::sample(&out.plan, t);
    let slope = (out.plan.x[1][ix::VE] - out.plan.x[0][ix::VE]) / 0.1;
    assert!((sp.a_ned_mps2[1] - (slope + ff[1])).abs() < 1e-9, "{sp:?}");
    let slope_n = (out.plan.x[1][ix::VN] - out.plan.x[0][ix::VN]) / 0.1;
    assert!(
        (sp.a_ned_mps2[0] - (slope_n + ff[0])).abs() < 1e-9,
        "{sp:?}"
    );

    // WHEN the estimate is switched off THEN nothing is fed forward
    let mut cfg = config(10);
    cfg.mpc.disturbance_feedforward = false;
    let mut planner = Planner::new(&cfg);
    for (t, x) in pushed_states([0.0, 0.6], 5) {
        let out = plan(&mut planner, x, &[], &wps, t);
        assert_eq!(out.plan.feedforward_ned_mps2, [0.0; 3]);
    }
}

#[test]
fn reset_forgets_the_push() {
    let wps = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    let mut planner = Planner::new(&config(10));
    for (t, x) in pushed_states([0.0, 0.6], 10) {
        plan(&mut planner, x, &[], &wps, t);
    }
    planner.reset();
    let x = hover_state([0.0, 0.0, -1.0], 0.0);
    let out = plan(&mut planner, x, &[], &wps, 5.0);
    assert_eq!(out.plan.feedforward_ned_mps2, [0.0; 3]);
}

/// One fresh planner's first cycle under `cfg`, the vehicle at rest 0.6 m before a wall across
/// its straight reference, the wall's gap 0.3 … 0.8 m to the right: the plan comes to rest
/// before the wall (stalled).
fn plan_stalled_before_a_wall(cfg: &Config) -> PlannerOutput {
    let wall = |a: [f64; 2], b: [f64; 2], cluster| Segment {
        start_m: a,
        end_m: b,
        cluster,
    };
    let segs = [
        wall([1.0, -3.0], [1.0, 0.3], 0),
        wall([1.0, 0.8], [1.0, 3.0], 1),
    ];
    let wps = [[0.0, 0.0, 1.2], [5.0, 0.0, 1.2]];
    let x0 = hover_state([0.4, 0.0, -1.2], 0.0);
    plan(&mut Planner::new(cfg), x0, &segs, &wps, 0.0)
}

#[test]
fn a_stalled_cycle_tries_a_second_start_and_never_keeps_a_worse_plan() {
    // GIVEN the vehicle at rest 0.6 m before a wall across its straight reference, the wall's
    // gap 0.3 … 0.8 m to the right: the plan comes to rest before the wall (stalled)
    let mut cfg = config(25);
    cfg.mpc.stall_escape = false;
    let off = plan_stalled_before_a_wall(&cfg);
    cfg.mpc.stall_escape = true;
    let on = plan_stalled_before_a_wall(&cfg);
    assert!(off.status.is_success() && on.status.is_success());
    // THEN the second start was solved and its work counted with the first's
    assert!(
        on.iterations > off.iterations,
        "{} vs {}",
        on.iterations,
        off.iterations
    );
    assert!(on.qp_iterations > off.qp_iterations);
    // AND the plan kept is never worse than the first start's (cost plus clearance penalty),
    // and where it is no better it is the first start's own plan
    let penalty = cfg.mpc.clearance_penalty;
    let score = |o: &PlannerOutput| o.cost.total() + penalty * o.clearance_slack_m;
    assert!(
        score(&on) <= score(&off) + 1e-9,
        "{} vs {}",
        score(&on),
        score(&off)
    );
    if score(&on) >= score(&off) - 1e-9 {
        assert_eq!(on.plan.x, off.plan.x);
    }
}

#[test]
fn a_second_start_is_a_warm_solve_on_what_is_left_of_the_cycle_budget() {
    // GIVEN the stalled cycle of the second-start test, and a budget that the first start
    // fits in with 5 interior-point iterations to spare
    let mut cfg = config(25);
    cfg.mpc.stall_escape = false;
    let first = plan_stalled_before_a_wall(&cfg);
    cfg.mpc.stall_escape = true;
    cfg.mpc.cycle_qp_iterations = first.qp_iterations + 5;
    let out = plan_stalled_before_a_wall(&cfg);
    // THEN the second start ran on what was left, and the cycle never spent more than its budget
    assert!(out.iterations >= first.iterations, "{}", out.iterations);
    assert!(
        out.qp_iterations > first.qp_iterations && out.qp_iterations <= first.qp_iterations + 5,
        "{} of {} + 5",
        out.qp_iterations,
        first.qp_iterations
    );
    // AND with nothing left there is no second start
    cfg.mpc.cycle_qp_iterations = first.qp_iterations;
    let spent = plan_stalled_before_a_wall(&cfg);
    assert_eq!(spent.qp_iterations, first.qp_iterations);
    assert_eq!(spent.iterations, first.iterations);
    // AND a second start is a warm solve: its cap is the warm one (1 here), not the cold one
    cfg.mpc.cycle_qp_iterations = 0;
    cfg.mpc.warm_sqp_iterations = 1;
    let capped = plan_stalled_before_a_wall(&cfg);
    assert_eq!(capped.iterations, first.iterations + 1);
}

#[test]
fn a_new_reference_is_planned_from_the_next_cycle() {
    // GIVEN a planner that has planned towards a goal 3 m north
    let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    let north = [[0.0, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let east = [[0.0, 0.0, 1.2], [0.0, 3.0, 1.2]];
    let mut planner = Planner::new(&config(25));
    let first = plan(&mut planner, x0, &[], &north, 0.0);
    let end = |o: &PlannerOutput| *o.plan.x.last().expect("nodes");
    assert!(end(&first)[ix::PN] > 0.3 && end(&first)[ix::PE].abs() < 0.05);
    // WHEN the next cycle brings a reference 3 m east THEN that cycle plans east, AND the
    // one after, with the reference unchanged, keeps planning east
    for (c, t) in [0.1, 0.2].into_iter().enumerate() {
        let out = plan(&mut planner, x0, &[], &east, t);
        let x = end(&out);
        assert!(x[ix::PE] > 0.3 && x[ix::PN].abs() < 0.1, "cycle {c}: {x:?}");
    }
}

#[test]
fn an_unfinished_iterate_warm_starts_the_next_cycle() {
    // GIVEN a cold cap of one SQP iteration, far too few for the window from rest at 0.6 m/s
    // off the slot's axis, and a warm cap of six
    let mut cfg = config(25);
    cfg.mpc.max_sqp_iterations = 1;
    cfg.mpc.warm_sqp_iterations = 6;
    let segs = window_segments();
    let wps = [[-1.5, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.6, 0.1, -1.2], 0.0);
    x0[ix::VN] = 0.6;
    let mut planner = Planner::new(&cfg);
    let first = plan(&mut planner, x0, &segs, &wps, 0.0);
    let second = plan(&mut planner, x0, &segs, &wps, 0.1);
    // THEN the first cycle, unfinished and with no plan before it, flies the braking plan
    assert!(
        matches!(first.status, PlanStatus::Fallback { .. }),
        "{:?}",
        first.status
    );
    assert_eq!(first.iterations, 1);
    // AND the next cycle carries on from the unfinished iterate, a warm solve under the
    // warm cap, not a cold start from scratch under the cold cap of one
    assert!(
        second.iterations > 1,
        "{:?} {}",
        second.status,
        second.iterations
    );
}

#[test]
fn unfinished_iterates_are_not_carried_from_failure_to_failure() {
    // GIVEN a cold cap of one SQP iteration, a warm cap of six, every failure braking
    // (K = 1) and plans accepted only once their dynamics hold to the KKT tolerance
    let mut cfg = config(25);
    cfg.mpc.max_sqp_iterations = 1;
    cfg.mpc.warm_sqp_iterations = 6;
    cfg.mpc.acceptable_feasibility_tol = cfg.mpc.feasibility_tol;
    cfg.safety.fallback_after_failures = 1;
    let segs = window_segments();
    let wps = [[-1.5, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.6, 0.1, -1.2], 0.0);
    x0[ix::VN] = 0.6;
    let mut planner = Planner::new(&cfg);
    let outs: Vec<PlannerOutput> = (0..3)
        .map(|c| plan(&mut planner, x0, &segs, &wps, 0.1 * c as f64))
        .collect();
    let its: Vec<usize> = outs.iter().map(|o| o.iterations).collect();
    // THEN the first two cycles fail unfinished: the first cold, the second warm from the
    // first's iterate
    for (c, o) in outs[..2].iter().enumerate() {
        assert!(
            matches!(o.status, PlanStatus::Fallback { .. }),
            "cycle {c}: {:?}",
            o.status
        );
    }
    assert_eq!(its[0], 1, "{its:?}");
    assert!(its[1] > 1, "{its:?}");
    // AND the third starts cold: an iterate unfinished twice in a row is not carried again
    assert_eq!(its[2], 1, "{its:?}");
}

#[test]
fn the_clearance_qps_start_well_scaled_and_take_about_ten_interior_point_iterations() {
    // GIVEN the window and pillars problems of tests/data, cold, with the clearance rows on
    // (the defaults' settling rule and caps)
    for name in ["window_problem.json", "pillars_problem.json"] {
        let (x0, segs, wps) = data_problem(name);
        let mut cfg = Config::default();
        cfg.mpc.time_budget_ms = 10_000.0;
        let out = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
        assert!(out.status.is_success(), "{name}: {:?}", out.status);
        // THEN each QP takes at most 12 interior-point iterations on average: with the slack's
        // bound row unscaled, or rows without a segment still holding the slack (both pull
        // Clarabel's least-squares start far from the solution), it took 17-19
        let per_qp = f64::from(out.qp_iterations) / out.iterations as f64;
        assert!(
            per_qp <= 12.0,
            "{name}: {} interior-point iterations over {} QPs",
            out.qp_iterations,
            out.iterations
        );
    }
}

#[test]
fn the_cycle_interior_point_budget_stops_the_solve_where_the_next_qp_would_not_fit() {
    // GIVEN the pillars problem, which cold needs three QPs of about ten interior-point
    // iterations each, and budgets that end it after one QP and inside the first
    let (x0, segs, wps) = data_problem("pillars_problem.json");
    let mut cfg = config(25);
    // One QP leaves a defect of 1.03e-2: accepted here, so that the stopped iterate is flown
    // and can be compared.
    cfg.mpc.acceptable_feasibility_tol = 0.05;
    let free = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    assert!(free.iterations >= 3, "{}", free.iterations);
    assert_ne!(free.status, PlanStatus::TimeBudget);
    let first = {
        cfg.mpc.cycle_qp_iterations = 1000;
        cfg.mpc.max_sqp_iterations = 1;
        plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0).qp_iterations
    };
    cfg.mpc.max_sqp_iterations = 50;
    // A budget one short of two QPs at the first one's count: the second does not start.
    cfg.mpc.cycle_qp_iterations = 2 * first - 1;
    let one = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    // THEN the solve stops on the budget after exactly one QP, its step taken
    assert_eq!(one.status, PlanStatus::TimeBudget, "{:?}", one.status);
    assert_eq!(one.iterations, 1);
    assert_eq!(one.qp_iterations, first);
    // AND a budget smaller than the first QP cuts that QP short: the budget is never
    // overspent, and the cut QP's step is not taken (no QP counts as solved; what is left is
    // the cold guess, judged by the same acceptance rule as any stopped iterate)
    cfg.mpc.cycle_qp_iterations = first - 3;
    let cut = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    assert_eq!(cut.qp_iterations, first - 3);
    assert_eq!(cut.iterations, 0);
    assert_eq!(cut.status, PlanStatus::TimeBudget, "{:?}", cut.status);
    // AND no budget leaves every cycle to the caps and the tolerances
    cfg.mpc.cycle_qp_iterations = 0;
    let unbudgeted = plan(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    assert_eq!(unbudgeted.qp_iterations, free.qp_iterations);
}

#[test]
fn the_speed_bound_holds_every_planned_node_to_it_on_each_axis() {
    // GIVEN the vehicle at rest 1.5 m east of a straight reference north, with its goal 3 m
    // ahead: unbounded, the plan hurries back to the path and on to the goal
    let wps = [[0.0, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let x0 = hover_state([0.0, 1.5, -1.2], 0.0);
    let fastest = |o: &PlannerOutput| {
        o.plan.x[1..]
            .iter()
            .map(|x| x[ix::VN].abs().max(x[ix::VE].abs()))
            .fold(0.0, f64::max)
    };
    let mut cfg = config(25);
    let free = plan(&mut Planner::new(&cfg), x0, &[], &wps, 0.0);
    assert!(free.status.is_success(), "{:?}", free.status);
    let bound = 0.5 * fastest(&free);
    assert!(bound > 0.1, "the free plan is slow: {}", fastest(&free));
    // WHEN the speed is bounded at half the free plan's fastest axis speed
    cfg.mpc.speed_max_mps = bound;
    let held = plan(&mut Planner::new(&cfg), x0, &[], &wps, 0.0);
    // THEN the plan is solved and no node exceeds the bound on either axis, and it still
    // heads for the path and the goal
    assert!(held.status.is_success(), "{:?}", held.status);
    assert!(
        fastest(&held) <= bound + 1e-6,
        "{} > {bound}",
        fastest(&held)
    );
    let end = held.plan.x.last().expect("nodes");
    assert!(end[ix::PN] > 0.3 && end[ix::PE] < 1.4, "{end:?}");
}

#[test]
fn a_vehicle_faster_than_the_speed_bound_is_planned_down_to_it_at_the_braking_rate() {
    // GIVEN the vehicle flying north at 1.0 m/s and east at −0.7 m/s, above a 0.4 m/s bound
    let wps = [[0.0, 0.0, 1.2], [3.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    (x0[ix::VN], x0[ix::VE]) = (1.0, -0.7);
    let mut cfg = config(25);
    cfg.mpc.speed_max_mps = 0.4;
    let decel = cfg.safety.brake_decel_mps2;
    let out = plan(&mut Planner::new(&cfg), x0, &[], &wps, 0.0);
    // THEN the plan is solved (a bound of 0.4 m/s on node 1 could not be met), and node k
    // keeps at most what braking at safety.brake_decel_mps2 leaves of each axis by then
    assert!(out.status.is_success(), "{:?}", out.status);
    for (k, x) in out.plan.x.iter().enumerate().skip(1) {
        for i in [ix::VN, ix::VE] {
            let allowed = (x0[i].abs() - decel * k as f64 * cfg.mpc.dt_s).max(0.4);
            assert!(
                x[i].abs() <= allowed + 1e-6,
                "node {k}: {} > {allowed}",
                x[i]
            );
        }
    }
    // AND from the node where braking has reached the bound on, the bound itself holds
    assert!(out.plan.x[7..]
        .iter()
        .all(|x| x[ix::VN].abs() <= 0.4 + 1e-6));
}
