//! The planner's failsafes through `Planner::step` alone (the public API): a failed solve
//! flies the previous plan shifted by the elapsed stages, K consecutive failures fly a
//! braking/hold plan that keeps the joint where it is, the next good solve recovers and
//! resets the count, and the SQP stops on a fake clock's deadline.
//!
//! Failures are forced through inputs alone: a measured roll of 2.5 rad cannot be brought
//! inside the 30° tilt bound in one 0.1 s stage (full differential thrust turns the vehicle
//! by about 1 rad per stage from rest), so the QP on x_1's bounds is infeasible and Clarabel
//! reports it.

use morphoplan::config::Config;
use morphoplan::model::footprint::Footprint;
use morphoplan::model::{hover_input, hover_state, ix, Discretizer, State, VehicleParams};
use morphoplan::mpc::{Clock, PlanStatus, Planner, PlannerInput, PlannerOutput};
use morphoplan::perception::Segment;
use std::cell::Cell;

/// A clock that advances `tick_s` each time it is read (0: time stands still).
struct FakeClock {
    t: Cell<f64>,
    tick_s: f64,
    reads: Cell<usize>,
}

impl FakeClock {
    fn new(tick_s: f64) -> Self {
        Self {
            t: Cell::new(0.0),
            tick_s,
            reads: Cell::new(0),
        }
    }
}

impl Clock for FakeClock {
    fn now_s(&self) -> f64 {
        let t = self.t.get();
        self.t.set(t + self.tick_s);
        self.reads.set(self.reads.get() + 1);
        t
    }
}

/// K = 4 and 0.8 m/s², not the defaults (3, 1.0), so a hard-coded constant shows.
const K: usize = 4;
const DECEL_MPS2: f64 = 0.8;
const FOLDED_RAD: f64 = 1.2;
const WAYPOINTS: [[f64; 3]; 2] = [[0.0, 0.0, 1.2], [5.0, 0.0, 1.2]];

fn config() -> Config {
    let mut cfg = Config::default();
    cfg.mpc.max_sqp_iterations = 50;
    cfg.mpc.warm_sqp_iterations = 50;
    // Good cycles converge to the KKT tolerances (the settling rule is tested in tests/mpc.rs).
    cfg.mpc.settle_tol = 0.0;
    cfg.mpc.time_budget_ms = 10_000.0; // never binding on a clock that stands still
    cfg.safety.fallback_after_failures = K;
    cfg.safety.brake_decel_mps2 = DECEL_MPS2;
    cfg
}

fn step(p: &mut Planner, x: State, t_s: f64) -> PlannerOutput {
    step_among(p, x, t_s, &[])
}

/// One cycle with `segments` seen.
fn step_among(p: &mut Planner, x: State, t_s: f64, segments: &[Segment]) -> PlannerOutput {
    let clock = FakeClock::new(0.0);
    p.step(&PlannerInput {
        state: x,
        segments,
        reference: &WAYPOINTS,
        time_s: t_s,
        clock: &clock,
    })
    .expect("valid input")
}

/// A state no plan can recover within the tilt bound in one stage: rolled 2.5 rad, folded,
/// moving at `v` m/s.
fn unrecoverable(at: &State, v: [f64; 3]) -> State {
    let mut x = *at;
    x[ix::VN..=ix::VD].copy_from_slice(&v);
    x[ix::ROLL] = 2.5;
    x[ix::PITCH] = 0.0;
    x[ix::P..=ix::R].fill(0.0);
    x[ix::ALPHA] = FOLDED_RAD;
    x[ix::ALPHA_DOT] = 0.0;
    x
}

fn is_qp_failed(s: &PlanStatus) -> bool {
    matches!(s, PlanStatus::QpFailed { .. })
}

fn is_fallback(s: &PlanStatus) -> bool {
    matches!(s, PlanStatus::Fallback { .. })
}

/// Why a fallback fell back ("" for any other status).
fn fallback_reason(s: &PlanStatus) -> &str {
    match s {
        PlanStatus::Fallback { reason } => reason,
        _ => "",
    }
}

/// Three good cycles in closed loop on the model (each flies the first stage of its plan);
/// returns the last output and its time.
fn good_cycles(p: &mut Planner) -> (PlannerOutput, f64) {
    let mut x = hover_state([0.0, 0.0, -1.2], 0.0);
    x[ix::VN] = 0.2;
    let mut last = None;
    for c in 0..3 {
        let out = step(p, x, c as f64 * 0.1);
        assert_eq!(out.status, PlanStatus::Converged, "good cycle {c}");
        x = out.plan.x[1];
        last = Some(out);
    }
    (last.expect("three cycles"), 0.2)
}

/// The previous plan shifted by `s` stages as the warm start lays it: stage k is
/// the old stage k + s, the measured state at stage 0, and past the old horizon the last
/// input held and the model integrated (the same integrator as the planner's), the states
/// after stage 0 kept inside the bounds (tilt, joint angle and rate) as every SQP iterate is.
fn shifted(
    cfg: &Config,
    prev: &PlannerOutput,
    s: usize,
    x0: &State,
) -> (Vec<State>, Vec<[f64; 5]>) {
    let n = prev.plan.u.len();
    let disc = Discretizer::new(
        VehicleParams::from(&cfg.vehicle),
        cfg.mpc.dt_s,
        cfg.mpc.rk4_substeps,
    );
    let last_u = prev.plan.u[n - 1];
    let mut x: Vec<State> = (0..=n).map(|k| prev.plan.x[(k + s).min(n)]).collect();
    for k in (n + 1 - s)..=n {
        x[k] = disc.step(&x[k - 1], &last_u);
    }
    x[0] = *x0;
    let v = &cfg.vehicle;
    let tilt = cfg.mpc.tilt_max_deg.to_radians();
    for xk in &mut x[1..] {
        for i in [ix::ROLL, ix::PITCH] {
            xk[i] = xk[i].clamp(-tilt, tilt);
        }
        xk[ix::ALPHA] = xk[ix::ALPHA].clamp(0.0, v.joint_max_rad);
        let rate = v.servo_rate_max_radps;
        xk[ix::ALPHA_DOT] = xk[ix::ALPHA_DOT].clamp(-rate, rate);
    }
    let u = (0..n).map(|k| prev.plan.u[(k + s).min(n - 1)]).collect();
    (x, u)
}

fn assert_flies_shifted(
    cfg: &Config,
    out: &PlannerOutput,
    prev: &PlannerOutput,
    s: usize,
    x0: &State,
    t_s: f64,
) {
    let (x, u) = shifted(cfg, prev, s, x0);
    assert_eq!(out.plan.x.len(), x.len());
    for (k, (got, want)) in out.plan.x.iter().zip(&x).enumerate() {
        let err = got
            .iter()
            .zip(want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            err <= 1e-12,
            "stage {k} is not the previous plan shifted by {s}: {got:?} vs {want:?}"
        );
    }
    assert_eq!(out.plan.u, u, "inputs: the previous plan's shifted by {s}");
    for (k, t) in out.plan.t_s.iter().enumerate() {
        assert!(
            (t - (t_s + k as f64 * cfg.mpc.dt_s)).abs() < 1e-12,
            "t_s[{k}] = {t}"
        );
    }
}

/// The braking/hold plan from `x0`: speed falls at `DECEL_MPS2` along the measured velocity
/// to zero, then holds; level, yaw and joint angle held, hover inputs.
fn assert_brakes_and_holds(cfg: &Config, out: &PlannerOutput, x0: &State) {
    let dt = cfg.mpc.dt_s;
    let v0 = [x0[ix::VN], x0[ix::VE], x0[ix::VD]];
    let speed0 = v0.iter().map(|v| v * v).sum::<f64>().sqrt();
    let t_stop = speed0 / DECEL_MPS2;
    assert!(
        t_stop > 2.0 * dt && t_stop < 0.5 * out.plan.u.len() as f64 * dt,
        "test set-up"
    );
    assert_eq!(out.plan.x[0], *x0, "stage 0 is the measured state");
    let mut stopped = 0;
    for (k, x) in out.plan.x.iter().enumerate().skip(1) {
        let t = (k as f64 * dt).min(t_stop);
        // Speed speed0 − a t; distance speed0 t − a t²/2, both along the measured velocity.
        let speed = speed0 - DECEL_MPS2 * t;
        let dist = speed0 * t - 0.5 * DECEL_MPS2 * t * t;
        for i in 0..3 {
            let dir = v0[i] / speed0;
            let (v_want, p_want) = (dir * speed, x0[i] + dir * dist);
            assert!(
                (x[ix::VN + i] - v_want).abs() < 1e-9,
                "stage {k}: velocity[{i}] {} m/s, braking at {DECEL_MPS2} m/s² gives {v_want}",
                x[ix::VN + i]
            );
            assert!(
                (x[i] - p_want).abs() < 1e-9,
                "stage {k}: position[{i}] {} m, braking gives {p_want}",
                x[i]
            );
        }
        if k as f64 * dt >= t_stop {
            stopped += 1;
        }
        assert_eq!(
            x[ix::ALPHA],
            FOLDED_RAD,
            "stage {k}: the joint must hold its angle"
        );
        assert_eq!(x[ix::ALPHA_DOT], 0.0, "stage {k}");
        assert_eq!(x[ix::YAW], x0[ix::YAW], "stage {k}: yaw held");
        assert_eq!([x[ix::ROLL], x[ix::PITCH]], [0.0, 0.0], "stage {k}: level");
        assert_eq!(
            [x[ix::P], x[ix::Q], x[ix::R]],
            [0.0; 3],
            "stage {k}: no rates"
        );
    }
    assert!(
        stopped > 0,
        "the plan never comes to a stop within its horizon"
    );
    let hover = hover_input(&VehicleParams::from(&cfg.vehicle));
    assert!(out.plan.u.iter().all(|u| *u == hover), "hover inputs");
}

#[test]
fn failures_fly_the_shifted_plan_then_brake_holding_the_joint_then_recover() {
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let (mut prev, mut t) = good_cycles(&mut p);

    // WHEN K − 1 cycles fail, 1, 2 and 1 stages apart
    for (i, s) in [1usize, 2, 1].into_iter().enumerate() {
        t += s as f64 * cfg.mpc.dt_s;
        let x0 = unrecoverable(&prev.plan.x[s], [0.5, -0.3, 0.1]);
        let out = step(&mut p, x0, t);
        // THEN each flies the previous plan (the last one flown) shifted by the elapsed stages
        assert!(
            is_qp_failed(&out.status),
            "failure {}: {:?}",
            i + 1,
            out.status
        );
        assert_flies_shifted(&cfg, &out, &prev, s, &x0, t);
        prev = out;
    }

    // WHEN the K-th consecutive cycle fails
    t += cfg.mpc.dt_s;
    let x0 = unrecoverable(&prev.plan.x[1], [0.5, -0.3, 0.1]);
    let out = step(&mut p, x0, t);
    // THEN the braking plan: speed falls at brake_decel_mps2, the joint stays folded
    assert!(is_fallback(&out.status), "failure {K}: {:?}", out.status);
    let why = fallback_reason(&out.status);
    assert!(
        why.starts_with(&format!("{K} consecutive failures")),
        "{why}"
    );
    assert!(!out.status.is_success());
    assert_brakes_and_holds(&cfg, &out, &x0);

    // WHEN the next cycle's state is fine THEN it plans normally again
    t += cfg.mpc.dt_s;
    let mut x = hover_state([out.plan.x[1][0], out.plan.x[1][1], -1.2], 0.0);
    x[ix::ALPHA] = FOLDED_RAD;
    let rec = step(&mut p, x, t);
    assert_eq!(rec.status, PlanStatus::Converged, "recovery");

    // AND the failure count restarted: K − 1 failures are QpFailed again, the K-th brakes
    let mut prev = rec;
    for i in 1..=K {
        t += cfg.mpc.dt_s;
        let x0 = unrecoverable(&prev.plan.x[1], [-0.4, 0.2, 0.0]);
        let out = step(&mut p, x0, t);
        if i < K {
            assert!(
                is_qp_failed(&out.status),
                "after recovery, failure {i}: {:?}",
                out.status
            );
            assert_flies_shifted(&cfg, &out, &prev, 1, &x0, t);
        } else {
            assert!(
                is_fallback(&out.status),
                "after recovery, failure {i}: {:?}",
                out.status
            );
            assert_brakes_and_holds(&cfg, &out, &x0);
        }
        prev = out;
    }
}

#[test]
fn a_failure_without_a_previous_plan_brakes_at_once() {
    // GIVEN a fresh planner (no plan to shift) WHEN the first solve fails
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let x0 = unrecoverable(&hover_state([1.0, -2.0, -1.5], 0.7), [0.3, 0.4, -0.1]);
    let out = step(&mut p, x0, 0.0);
    // THEN it brakes and holds, joint folded, and says why
    assert!(is_fallback(&out.status), "{:?}", out.status);
    let why = fallback_reason(&out.status);
    assert!(why.starts_with("no previous plan"), "{why}");
    assert_brakes_and_holds(&cfg, &out, &x0);
    assert!(
        p.take_failed_qp().is_some(),
        "the failed QP is kept for writing out"
    );
}

#[test]
fn after_a_reset_the_first_failure_brakes_instead_of_flying_a_stale_plan() {
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let (prev, t) = good_cycles(&mut p);
    let t = t + cfg.mpc.dt_s;
    p.reset();
    let x0 = unrecoverable(&prev.plan.x[1], [0.5, 0.0, 0.0]);
    let out = step(&mut p, x0, t);
    assert!(is_fallback(&out.status), "{:?}", out.status);
    assert_brakes_and_holds(&cfg, &out, &x0);
}

#[test]
fn later_failures_fly_the_first_braking_plan_on_to_its_stop_point() {
    // GIVEN a braking plan started at the first fallback
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let x0 = unrecoverable(&hover_state([1.0, 0.0, -1.2], 0.0), [0.4, 0.0, 0.0]);
    let first = step(&mut p, x0, 0.0);
    assert!(is_fallback(&first.status), "{:?}", first.status);
    // WHEN the next cycles fail too while the vehicle has drifted 0.2 m east of the plan (a
    // follower's integrator pushing it)
    for c in 1..=3 {
        let mut drifted = first.plan.x[c];
        drifted[ix::PE] += 0.2;
        let x = unrecoverable(&drifted, [0.4 - 0.1 * c as f64, 0.1, 0.0]);
        let out = step(&mut p, x, c as f64 * cfg.mpc.dt_s);
        assert!(is_fallback(&out.status), "cycle {c}: {:?}", out.status);
        // THEN it flies the first braking plan on, shifted by the elapsed stages, towards the
        // same stopping point — not a new one re-anchored at the drifted vehicle
        assert_eq!(out.plan.x[0], x, "node 0 is the measured state");
        for k in 1..=first.plan.x.len() - 1 - c {
            for i in [ix::PN, ix::PE, ix::VN, ix::VE, ix::ALPHA] {
                assert!(
                    (out.plan.x[k][i] - first.plan.x[k + c][i]).abs() < 1e-9,
                    "cycle {c} node {k} state {i}"
                );
            }
        }
        let stop = first.plan.x.last().unwrap();
        let end = out.plan.x.last().unwrap();
        assert!((end[ix::PN] - stop[ix::PN]).hypot(end[ix::PE] - stop[ix::PE]) < 1e-9);
    }
    // AND a good cycle ends the hold: the next failure brakes anew from where it is
    let ok = step(&mut p, hover_state([1.5, 0.3, -1.2], 0.0), 0.4);
    assert!(ok.status.is_success(), "{:?}", ok.status);
}

/// The SQP's clock reads (src/mpc/sqp.rs, src/mpc/planner.rs): `step` reads the start (which
/// sets the deadline, start + budget) and the end of the reference phase; each SQP iteration
/// reads t0 before linearizing, t1 after, t2 after the QP and t3 after the line search. Before
/// the QP of iteration i ≥ 1 the loop stops when t1 + (t3 − t0 of the last iteration) passes
/// the deadline. With every read advancing τ, t1 of iteration i is (3 + 4i)·τ and the last
/// iteration took 3τ: it stops before iteration i when (6 + 4i)·τ > budget, having done i.
fn iterations_the_clock_allows(tick_s: f64, budget_s: f64) -> usize {
    (1..)
        .find(|&i| (6 + 4 * i) as f64 * tick_s > budget_s)
        .expect("finite")
}

/// A problem that never converges: tolerances no iterate meets, the position step of
/// tests/mpc.rs towards (2, 1, 2), iteration cap 50.
fn never_converging() -> (Config, State, [[f64; 3]; 2]) {
    let mut cfg = config();
    cfg.mpc.stationarity_tol = 1e-300;
    cfg.mpc.feasibility_tol = 1e-300;
    (
        cfg,
        hover_state([0.0, 0.0, -1.2], 0.0),
        [[0.0, 0.0, 1.2], [2.0, 1.0, 2.0]],
    )
}

fn solve_on(cfg: &Config, x0: State, wps: &[[f64; 3]], clock: &FakeClock) -> PlannerOutput {
    Planner::new(cfg)
        .step(&PlannerInput {
            state: x0,
            segments: &[],
            reference: wps,
            time_s: 0.0,
            clock,
        })
        .expect("valid input")
}

#[test]
fn the_time_budget_stops_the_sqp_after_the_iterations_the_clock_allows() {
    // The premise: on a clock that stands still the problem does not converge, and it
    // iterates longer than any budget below allows.
    let (mut cfg, x0, wps) = never_converging();
    let unbounded = solve_on(&cfg, x0, &wps, &FakeClock::new(0.0));
    assert_ne!(unbounded.status, PlanStatus::Converged);
    assert_ne!(unbounded.status, PlanStatus::TimeBudget);
    // Budgets between ticks: (6 + 4i)·τ never equals the budget, so rounding cannot decide.
    for (tick_ms, budget_ms) in [(5.0, 55.0), (5.0, 100.0), (3.0, 100.0), (2.0, 90.0)] {
        cfg.mpc.time_budget_ms = budget_ms;
        let want = iterations_the_clock_allows(tick_ms / 1000.0, budget_ms / 1000.0);
        assert!(
            want < unbounded.iterations,
            "test set-up: {want} iterations allowed"
        );
        let clock = FakeClock::new(tick_ms / 1000.0);
        let out = solve_on(&cfg, x0, &wps, &clock);
        assert_eq!(
            (out.status.clone(), out.iterations),
            (PlanStatus::TimeBudget, want),
            "tick {tick_ms} ms, budget {budget_ms} ms ({} clock reads)",
            clock.reads.get()
        );
        assert!(out.plan.x.iter().flatten().all(|v| v.is_finite()));
    }
    // A budget already spent when the first QP is due (its t1 is 15 ms, the budget 10 ms)
    // still gets that one QP: a cycle never ends on an unsolved start. (Its one-QP iterate is
    // too rough to fly, so the braking plan is flown, naming the budget.)
    cfg.mpc.time_budget_ms = 10.0;
    let out = solve_on(&cfg, x0, &wps, &FakeClock::new(0.005));
    assert_eq!(out.iterations, 1, "{:?}", out.status);
    let reason = fallback_reason(&out.status);
    assert!(reason.contains("TimeBudget"), "{reason}");
}

#[test]
fn an_iterate_stopped_by_the_budget_with_large_defects_is_not_flown() {
    // GIVEN good cycles, then a cycle whose clock allows one SQP iteration (tick 10 ms,
    // budget 60 ms: the loop stops before iteration 1 since (6 + 4)·10 ms > 60 ms) from a
    // state 0.5 m and 1 m/s off the plan: one Gauss–Newton step leaves dynamics defects above
    // acceptable_feasibility_tol
    let mut cfg = config();
    cfg.mpc.time_budget_ms = 60.0;
    cfg.mpc.acceptable_feasibility_tol = 1e-3;
    let mut p = Planner::new(&cfg);
    let (prev, t) = good_cycles(&mut p);
    let t = t + cfg.mpc.dt_s;
    let mut x0 = prev.plan.x[1];
    x0[ix::PE] += 0.5;
    x0[ix::VE] -= 1.0;
    let clock = FakeClock::new(0.010);
    let out = p
        .step(&PlannerInput {
            state: x0,
            segments: &[],
            reference: &WAYPOINTS,
            time_s: t,
            clock: &clock,
        })
        .expect("valid input");
    // THEN that iterate is dropped and the previous plan, shifted, is flown
    assert_eq!(out.iterations, 1);
    assert!(
        out.feasibility > cfg.mpc.acceptable_feasibility_tol,
        "test set-up: defect {:.2e}",
        out.feasibility
    );
    assert!(is_qp_failed(&out.status), "{:?}", out.status);
    assert_flies_shifted(&cfg, &out, &prev, 1, &x0, t);
}

/// Distance from `p` to the segment a–b, m (independent of the planner's slab geometry).
fn point_segment_m(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// The rotor centres of state `x` (north, east), m.
fn rotors(prm: &VehicleParams, x: &State) -> [[f64; 2]; 4] {
    Footprint::at(prm, [x[0], x[1]], x[ix::YAW], x[ix::ALPHA]).rotors_m
}

/// The smallest prop-disc edge distance of state `x` to the segment a–b, m.
fn prop_clearance_m(prm: &VehicleParams, x: &State, a: [f64; 2], b: [f64; 2]) -> f64 {
    rotors(prm, x)
        .iter()
        .map(|r| point_segment_m(*r, a, b) - prm.prop_radius_m)
        .fold(f64::INFINITY, f64::min)
}

/// The wall a–b as a seen segment.
fn wall_segment(a: [f64; 2], b: [f64; 2]) -> [Segment; 1] {
    [Segment {
        start_m: a,
        end_m: b,
        cluster: 0,
    }]
}

#[test]
fn the_braking_plan_holds_a_point_clear_of_the_wall_it_drifts_towards() {
    // GIVEN a wall 0.05 m east of the folded vehicle's prop discs (at the 0.05 m margin), the
    // vehicle moving east towards it at 0.3 m/s (braking at 0.8 m/s² ends 0.056 m further
    // east, its rotors past the wall), and a solve that fails: no previous plan, so it brakes
    let cfg = config();
    let margin = cfg.safety.clearance_margin_m;
    let prm = VehicleParams::from(&cfg.vehicle);
    let (a, b) = ([-2.0, 0.3], [3.0, 0.3]);
    let mut x0 = unrecoverable(&hover_state([0.0, 0.0, -1.2], 0.0), [0.0, 0.3, 0.0]);
    let east_offset = rotors(&prm, &x0)
        .iter()
        .map(|r| r[1])
        .fold(f64::MIN, f64::max);
    x0[ix::PE] = 0.3 - prm.prop_radius_m - 0.05 - east_offset;
    let out = step_among(&mut Planner::new(&cfg), x0, 0.0, &wall_segment(a, b));
    assert!(is_fallback(&out.status), "{:?}", out.status);
    // THEN every node after the measured state keeps every prop disc prop radius + margin
    // from the wall, north, yaw and joint as braking left them, and it stops and holds
    for (k, x) in out.plan.x.iter().enumerate().skip(1) {
        let clear = prop_clearance_m(&prm, x, a, b);
        assert!(clear >= margin - 1e-6, "stage {k}: clearance {clear}");
        assert_eq!(
            (x[ix::PN], x[ix::YAW], x[ix::ALPHA]),
            (0.0, 0.0, FOLDED_RAD),
            "stage {k}"
        );
    }
    let n = out.plan.x.len() - 1;
    assert_eq!(out.plan.x[n][ix::VE], 0.0, "at rest at the end");
    assert!((out.plan.x[n][ix::PE] - out.plan.x[n - 1][ix::PE]).abs() < 1e-12);
}

/// The first cycle of a planner whose every QP fails (Clarabel's cap of 5 iterations is too
/// few), from `x0` with no segments: the braking plan at once.
fn braking_plan_from(x0: State, reaction_s: f64) -> PlannerOutput {
    let mut cfg = config();
    cfg.mpc.qp_max_iterations = 5;
    cfg.safety.brake_reaction_s = reaction_s;
    let out = step(&mut Planner::new(&cfg), x0, 0.0);
    assert!(is_fallback(&out.status), "{:?}", out.status);
    out
}

/// One dimension of the braking plan: the tilt term a₀(1 − t/τ) and −a_b against the
/// velocity from v₀. It gains speed until the tilt has faded, then brakes to a stop: at τ,
/// v = v₀ − a_b τ + a₀ τ/2 and p = v₀ τ − a_b τ²/2 + a₀ τ²/3, then v²/(2 a_b) more.
/// Returns (v at τ, the stopping distance).
fn tilt_braking(v0: f64, a0: f64, tau: f64) -> (f64, f64) {
    let v_tau = v0 - DECEL_MPS2 * tau + a0 * tau / 2.0;
    let p_tau = v0 * tau - 0.5 * DECEL_MPS2 * tau * tau + a0 * tau * tau / 3.0;
    (v_tau, p_tau + v_tau * v_tau / (2.0 * DECEL_MPS2))
}

/// The tilt tests' vehicle: at V0 m/s along `along` (north or east), tilted about `tilt` (roll
/// or pitch) by `tilt_rad`, hovering 1.2 m up.
fn tilted(along: usize, tilt: usize, tilt_rad: f64) -> State {
    let mut x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    x0[along] = TILT_V0;
    x0[tilt] = tilt_rad;
    x0
}

/// The braking plan's last node stands still at `stop` along `along` and at 0 across it.
fn assert_stops_at(out: &PlannerOutput, along: usize, across: usize, stop: f64, tol: f64) {
    let last = out.plan.x.last().expect("nodes");
    assert!(
        (last[along] - stop).abs() < tol,
        "{} vs {stop}",
        last[along]
    );
    assert!(last[ix::VN + along].abs() < 1e-9 && last[across].abs() < 1e-12);
}

/// The tilt tests' speed (m/s), tilt acceleration (m/s²) and reaction time (s).
const TILT_V0: f64 = 0.6;
const TILT_A0: f64 = 2.2;
const TILT_TAU: f64 = 0.3;

#[test]
fn the_braking_plan_carries_the_tilt_acceleration_through_the_reaction_time() {
    // GIVEN a vehicle at 0.6 m/s east, rolled so its thrust accelerates it east at 2.2 m/s²
    // (g tan φ), when the braking plan takes over
    let g = Config::default().vehicle.gravity_mps2;
    let (v0, a0, tau) = (TILT_V0, TILT_A0, TILT_TAU);
    let x0 = tilted(ix::VE, ix::ROLL, (a0 / g).atan());
    // WHEN it brakes with a reaction time of 0.3 s
    let out = braking_plan_from(x0, tau);
    // THEN it gains speed until the tilt has faded, then brakes to a stop (`tilt_braking`)
    let (v_tau, stop) = tilt_braking(v0, a0, tau);
    assert_stops_at(&out, ix::PE, ix::PN, stop, 1e-4);
    let k = (tau / 0.1).round() as usize;
    assert!(
        (out.plan.x[k][ix::VE] - v_tau).abs() < 1e-4,
        "{:?}",
        out.plan.x[k]
    );
    // AND with no reaction time it stops v₀²/(2 a_b) on, 0.2 m short of that
    let out = braking_plan_from(x0, 0.0);
    let instant = v0 * v0 / (2.0 * DECEL_MPS2);
    assert_stops_at(&out, ix::PE, ix::PN, instant, 1e-9);
    assert!(stop - instant > 0.2);
}

#[test]
fn a_pitched_vehicle_s_braking_plan_carries_its_tilt_north_as_a_rolled_one_s_east() {
    // GIVEN the rolled vehicle of the test above turned a quarter: at 0.6 m/s north, pitched
    // nose down so its thrust accelerates it north at 2.2 m/s²
    let g = Config::default().vehicle.gravity_mps2;
    let x0 = tilted(ix::VN, ix::PITCH, -(TILT_A0 / g).atan());
    let out = braking_plan_from(x0, TILT_TAU);
    // THEN it stops where the rolled one did, north instead of east (the tilt term is
    // −g z_n / z_d, exactly g tan θ)
    let (_, stop) = tilt_braking(TILT_V0, TILT_A0, TILT_TAU);
    assert_stops_at(&out, ix::PN, ix::PE, stop, 1e-4);
}

#[test]
fn the_braking_plan_brakes_harder_where_braking_gently_would_run_into_a_wall() {
    // GIVEN a folded vehicle at 1 m/s north, its front prop discs 0.35 m (plus the margin)
    // short of a wall across its way, and a solve that fails: no previous plan, so it brakes.
    // At 0.8 m/s² it would need 0.625 m; ×1.5 steps give 1.2 (0.417 m) and 1.8 (0.278 m).
    let cfg = config();
    let margin = cfg.safety.clearance_margin_m;
    let prm = VehicleParams::from(&cfg.vehicle);
    let x0 = unrecoverable(&hover_state([0.0, 0.0, -1.2], 0.0), [1.0, 0.0, 0.0]);
    let front = rotors(&prm, &x0)
        .iter()
        .map(|r| r[0])
        .fold(f64::MIN, f64::max);
    let wall_n = front + prm.prop_radius_m + margin + 0.35;
    let (a, b) = ([wall_n, -3.0], [wall_n, 3.0]);
    let out = step_among(&mut Planner::new(&cfg), x0, 0.0, &wall_segment(a, b));
    assert!(is_fallback(&out.status), "{:?}", out.status);
    // THEN it brakes at 1.8 m/s², the first step that stops short of the margin, and every
    // node keeps every prop disc the margin from the wall
    let decel = DECEL_MPS2 * 1.5 * 1.5;
    assert!(
        (out.plan.x[1][ix::VN] - (1.0 - decel * 0.1)).abs() < 1e-9,
        "{:?}",
        out.plan.x[1]
    );
    for (k, x) in out.plan.x.iter().enumerate().skip(1) {
        let clear = prop_clearance_m(&prm, x, a, b);
        assert!(clear >= margin - 1e-6, "stage {k}: clearance {clear}");
    }
    let stop = out.plan.x.last().expect("nodes")[ix::PN];
    assert!((stop - 1.0 / (2.0 * decel)).abs() < 1e-9, "{stop}");
}

#[test]
fn the_plan_is_timed_from_the_cycle_and_its_timings_from_the_clock() {
    // GIVEN a clock that reads 100 s first and advances 1 ms at every read (not 0: a sum
    // for a difference would pass), and a cycle at t = 0.7 s
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let clock = FakeClock::new(1e-3);
    clock.t.set(100.0);
    let x = hover_state([0.0, 0.0, -1.2], 0.0);
    let out = p
        .step(&PlannerInput {
            state: x,
            segments: &[],
            reference: &WAYPOINTS,
            time_s: 0.7,
            clock: &clock,
        })
        .expect("valid input");
    // THEN node k is timed 0.7 + k dt
    assert_eq!(out.plan.t_s.len(), cfg.mpc.horizon_steps + 1);
    for (k, &t) in out.plan.t_s.iter().enumerate() {
        let want = 0.7 + k as f64 * cfg.mpc.dt_s;
        assert!((t - want).abs() < 1e-12, "node {k}: {t} vs {want}");
    }
    // AND the reference took the one tick between the first two reads, and the cycle every
    // tick between its first read and its last
    let ms = |ticks: usize| ticks as f64 * 1e-3 * 1000.0;
    assert!(
        (out.timings.reference_ms - ms(1)).abs() < 1e-9,
        "{:?}",
        out.timings
    );
    let total = ms(clock.reads.get() - 1);
    assert!(
        (out.timings.total_ms - total).abs() < 1e-9,
        "{:?} vs {total}",
        out.timings
    );
    // AND each SQP iteration's QP and line search took one tick each, and the linearizations
    // one each, plus the last one that found the iterate converged
    let it = out.iterations;
    assert!(it >= 1, "test set-up: {it} iterations");
    let t = &out.timings;
    assert!(
        (t.qp_ms - ms(it)).abs() < 1e-9,
        "{t:?} after {it} iterations"
    );
    assert!((t.line_search_ms - ms(it)).abs() < 1e-9, "{t:?}");
    let lin_ok = [it, it + 1]
        .iter()
        .any(|&k| (t.linearize_ms - ms(k)).abs() < 1e-9);
    assert!(lin_ok, "{t:?} after {it} iterations");
}

#[test]
fn a_clock_that_steps_back_starts_a_new_braking_plan_from_the_measured_state() {
    // GIVEN a braking plan started at t = 1 s, moving north
    let cfg = config();
    let mut p = Planner::new(&cfg);
    let x0 = unrecoverable(&hover_state([1.0, 0.0, -1.2], 0.0), [0.4, 0.0, 0.0]);
    assert!(is_fallback(&step(&mut p, x0, 1.0).status));
    // WHEN the next failing cycle is stamped 0.5 s earlier (a clock that jumped back), the
    // vehicle 1 m east and moving east
    let x1 = unrecoverable(&hover_state([1.0, 1.0, -1.2], 0.0), [0.0, 0.4, 0.0]);
    let out = step(&mut p, x1, 0.5);
    // THEN it does not fly the old plan on: it brakes from the state it was given
    assert!(is_fallback(&out.status), "{:?}", out.status);
    assert_brakes_and_holds(&cfg, &out, &x1);
}

/// The deepest any node after the first runs into the margin of the wall a–b, m (0: clear).
fn depth_m(cfg: &Config, x: &[State], a: [f64; 2], b: [f64; 2]) -> f64 {
    let prm = VehicleParams::from(&cfg.vehicle);
    x.iter()
        .skip(1)
        .map(|xk| cfg.safety.clearance_margin_m - prop_clearance_m(&prm, xk, a, b))
        .fold(0.0, f64::max)
}

/// The nodes of a previous plan the link flies before the braking plan would take over: the
/// settling nodes (a stage and the setpoint lead, rounded up, plus one) and K more cycles'.
fn previous_plan_reach(cfg: &Config) -> usize {
    let dt = cfg.mpc.dt_s;
    ((dt + cfg.link.setpoint_lead_s) / dt).ceil() as usize + 1 + K
}

/// A wall across the path (north = w, east ±3 m) that the plan `x` first runs into the margin
/// beyond `acceptable_clearance_violation_m` at node `j`, 4 mm deeper than that there and 4 mm
/// shallower at every node before.
fn wall_first_deep_at(cfg: &Config, x: &[State], j: usize) -> ([f64; 2], [f64; 2]) {
    let acc = cfg.mpc.acceptable_clearance_violation_m;
    let far = x.iter().map(|xk| xk[ix::PN]).fold(f64::MIN, f64::max) + 1.0;
    (0..4000)
        .map(|i| far - 0.0005 * i as f64)
        .map(|w| ([w, -3.0], [w, 3.0]))
        .find(|&(a, b)| {
            depth_m(cfg, &x[..j], a, b) <= acc - 0.004
                && depth_m(cfg, &x[..=j], a, b) >= acc + 0.004
        })
        .expect("test set-up: the plan's nodes are spread enough for a wall between two")
}

#[test]
fn a_failure_flies_the_previous_plan_only_while_its_flown_part_is_clear_of_the_new_scan() {
    let cfg = config();
    let reach = previous_plan_reach(&cfg);
    for (j, flies_previous) in [(reach, false), (reach + 1, true)] {
        // GIVEN good cycles, then a failing one whose scan shows a new wall across the previous
        // plan, first deeper than acceptable at node j of the plan as shifted
        let mut p = Planner::new(&cfg);
        let (prev, t) = good_cycles(&mut p);
        let t = t + cfg.mpc.dt_s;
        let x0 = unrecoverable(&prev.plan.x[1], [0.5, -0.3, 0.1]);
        let (xs, _) = shifted(&cfg, &prev, 1, &x0);
        let (a, b) = wall_first_deep_at(&cfg, &xs, j);
        let out = step_among(&mut p, x0, t, &wall_segment(a, b));
        if flies_previous {
            // THEN past the reach the wall is the next plans' business: the previous plan flies
            assert!(is_qp_failed(&out.status), "node {j}: {:?}", out.status);
            assert_flies_shifted(&cfg, &out, &prev, 1, &x0, t);
        } else {
            // THEN within it the previous plan is not flown: the braking plan is
            assert!(is_fallback(&out.status), "node {j}: {:?}", out.status);
            let why = fallback_reason(&out.status);
            assert!(
                why.starts_with("the previous plan runs into the clearance margin"),
                "{why}"
            );
            assert!(out.plan.x[1][ix::ROLL] == 0.0, "the braking plan is level");
        }
    }
}

#[test]
fn an_iterate_with_large_defects_is_never_flown_as_the_least_deep_plan() {
    // GIVEN a folded vehicle at 0.8 m/s north, its front prop discs at the margin of a wall
    // across its way, braking capped at 0.8 m/s² (0.4 m to stop: the braking plan runs deep
    // into the margin), and a first cycle whose clock allows one SQP iteration (tick 10 ms,
    // budget 60 ms), so no plan of this cycle keeps out of the margin
    let mut cfg = config();
    cfg.safety.brake_decel_max_mps2 = DECEL_MPS2;
    cfg.mpc.time_budget_ms = 60.0;
    let prm = VehicleParams::from(&cfg.vehicle);
    let mut x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    x0[ix::VN] = 0.8;
    x0[ix::ALPHA] = FOLDED_RAD;
    let front = rotors(&prm, &x0)
        .iter()
        .map(|r| r[0])
        .fold(f64::MIN, f64::max);
    let wall_n = front + prm.prop_radius_m + cfg.safety.clearance_margin_m + 0.001;
    let (a, b) = ([wall_n, -3.0], [wall_n, 3.0]);
    let run = |acceptable_defect: f64| {
        let mut c = cfg.clone();
        c.mpc.acceptable_feasibility_tol = acceptable_defect;
        Planner::new(&c)
            .step(&PlannerInput {
                state: x0,
                segments: &wall_segment(a, b),
                reference: &WAYPOINTS,
                time_s: 0.0,
                clock: &FakeClock::new(0.010),
            })
            .expect("valid input")
    };
    // WHEN any defect is acceptable THEN the one-QP iterate, inside the margin but less deep
    // than the braking plan, is flown as the least deep
    let consistent = run(1.0);
    assert_eq!(consistent.iterations, 1);
    assert!(
        matches!(consistent.status, PlanStatus::LeastDeep { .. }),
        "test set-up: {:?}",
        consistent.status
    );
    // WHEN its defect is above the acceptable one THEN it is not flown, however shallow: the
    // braking plan is, deeper as it runs
    let rough = run(0.5 * consistent.feasibility);
    assert_eq!(
        rough.feasibility, consistent.feasibility,
        "the same iterate"
    );
    assert!(is_fallback(&rough.status), "{:?}", rough.status);
    assert!(
        (rough.plan.x[1][ix::VN] - (0.8 - DECEL_MPS2 * cfg.mpc.dt_s)).abs() < 1e-9,
        "brakes at {DECEL_MPS2} m/s²: {:?}",
        rough.plan.x[1]
    );
    let (deep, shallow) = (
        depth_m(&cfg, &rough.plan.x, a, b),
        depth_m(&cfg, &consistent.plan.x, a, b),
    );
    assert!(
        deep > shallow + 0.01,
        "braking {deep} m, iterate {shallow} m"
    );
}

/// The braking law of `tilt_braking` integrated finely (10 µs steps), the tilt a₀ signed
/// along the way: the braking −a_b acts against the velocity and never reverses it by itself;
/// at rest, a tilt stronger than the braking moves the vehicle off again. Position and
/// velocity at every `dt_s` for `n` nodes.
fn fine_braking(v0: f64, a0: f64, tau: f64, dt_s: f64, n: usize) -> Vec<(f64, f64)> {
    let h = 1e-5;
    let steps = (dt_s / h).round() as usize;
    let (mut p, mut v, mut t) = (0.0, v0, 0.0);
    let mut out = vec![(p, v)];
    for _ in 1..n {
        for _ in 0..steps {
            let a_res = a0 * (1.0 - t / tau).max(0.0);
            let pushes_off = a_res.abs() > DECEL_MPS2;
            let a = if v != 0.0 {
                a_res - DECEL_MPS2 * v.signum()
            } else if pushes_off {
                a_res - DECEL_MPS2 * a_res.signum()
            } else {
                0.0
            };
            let mut v1 = v + a * h;
            let reversed = v != 0.0 && v1.signum() != v.signum();
            if reversed && !(pushes_off && a_res.signum() != v.signum()) {
                v1 = 0.0;
            }
            p += 0.5 * (v + v1) * h;
            v = v1;
            t += h;
        }
        out.push((p, v));
    }
    out
}

#[test]
fn a_slow_tilted_vehicle_s_braking_plan_stops_or_turns_back_while_the_tilt_still_acts() {
    // GIVEN a slow vehicle heading east, rolled, braking with a reaction time of 0.3 s:
    // - 0.05 m/s, pushed on east at 0.5 m/s², less than the braking's 0.8: it stops within
    //   the reaction time and stays stopped while the tilt fades;
    // - 0.2 m/s, pushed west at 2.2 m/s², more than the braking: it stops within the
    //   reaction time and the tilt carries it back west, until the braking stops it again
    let g = Config::default().vehicle.gravity_mps2;
    for (v0, a0) in [(0.05, 0.5), (0.2, -TILT_A0)] {
        let mut x0 = tilted(ix::VE, ix::ROLL, (a0 / g).atan());
        x0[ix::VE] = v0;
        let out = braking_plan_from(x0, TILT_TAU);
        // THEN every node follows the fine integration of the same law, across nothing
        let want = fine_braking(v0, a0, TILT_TAU, 0.1, out.plan.x.len());
        for (k, (x, (p, v))) in out.plan.x.iter().zip(&want).enumerate() {
            assert!(
                (x[ix::PE] - p).abs() < 1e-3 && (x[ix::VE] - v).abs() < 1e-2,
                "{v0} m/s, {a0} m/s², node {k}: east {} m at {} m/s, want {p} m at {v} m/s",
                x[ix::PE],
                x[ix::VE]
            );
            assert!(x[ix::PN].abs() < 1e-12 && x[ix::VN].abs() < 1e-12);
        }
        // ... stopping within the reaction time, and at rest at the end
        let k_stop = want.iter().position(|&(_, v)| v <= 0.0).expect("stops");
        assert!(k_stop as f64 * 0.1 <= TILT_TAU, "test set-up: {want:?}");
        let last = out.plan.x.last().expect("nodes");
        assert!(last[ix::VE].abs() < 1e-9, "{last:?}");
    }
}
