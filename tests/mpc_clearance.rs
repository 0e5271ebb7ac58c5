//! The footprint clearance constraints through `Planner::step`: plans go round a pillar the
//! reference runs through, fold for a slot only a folded vehicle fits, and move away from a
//! wall the vehicle is already too close to. Distances are measured here, independently of
//! the planner's own rows: prop-disc centres to the segments, point to segment.

use morphoplan::config::Config;
use morphoplan::model::footprint::rotor_positions_body_m;
use morphoplan::model::{hover_state, ix, State, VehicleParams};
use morphoplan::mpc::{Clock, PlanStatus, Planner, PlannerInput, PlannerOutput};
use morphoplan::perception::Segment;

struct StillClock;

impl Clock for StillClock {
    fn now_s(&self) -> f64 {
        0.0
    }
}

/// Generous caps: these tests judge solutions, not speed.
fn config(constraints: bool) -> Config {
    let mut cfg = Config::default();
    cfg.mpc.clearance_constraints = constraints;
    cfg.mpc.max_sqp_iterations = 60;
    cfg.mpc.warm_sqp_iterations = 60;
    cfg.mpc.settle_tol = 0.0;
    cfg.mpc.time_budget_ms = 10_000.0;
    cfg
}

fn step(p: &mut Planner, x: State, segs: &[Segment], wps: &[[f64; 3]], t: f64) -> PlannerOutput {
    p.step(&PlannerInput {
        state: x,
        segments: segs,
        reference: wps,
        time_s: t,
        clock: &StillClock,
    })
    .expect("valid input")
}

fn seg(a: [f64; 2], b: [f64; 2]) -> Segment {
    seg_of(0, a, b)
}

fn seg_of(cluster: usize, a: [f64; 2], b: [f64; 2]) -> Segment {
    Segment {
        start_m: a,
        end_m: b,
        cluster,
    }
}

fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
        .clamp(0.0, 1.0);
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

/// Smallest distance from a prop-disc centre of state `x` to any segment, m.
fn disc_distance(x: &State, segs: &[Segment]) -> f64 {
    let prm = VehicleParams::default();
    let (s, c) = x[ix::YAW].sin_cos();
    rotor_positions_body_m(&prm, x[ix::ALPHA])
        .iter()
        .map(|b| {
            [
                x[ix::PN] + c * b[0] - s * b[1],
                x[ix::PE] + s * b[0] + c * b[1],
            ]
        })
        .flat_map(|r| {
            segs.iter()
                .map(move |g| point_segment(r, g.start_m, g.end_m))
        })
        .fold(f64::INFINITY, f64::min)
}

/// r_prop + margin: what every disc centre of a plan must keep.
fn required(cfg: &Config) -> f64 {
    cfg.vehicle.prop_radius_m + cfg.safety.clearance_margin_m
}

/// A 0.3 m square pillar at north 1.5 on the reference, as seen from the south: its front face
/// and its two sides.
fn pillar() -> Vec<Segment> {
    let (s, n, w, e) = (1.35, 1.65, -0.15, 0.15);
    vec![
        seg([s, w], [s, e]),
        seg([s, w], [n, w]),
        seg([s, e], [n, e]),
    ]
}

#[test]
fn a_plan_goes_round_a_pillar_the_reference_runs_through() {
    // GIVEN the vehicle 0.55 m before the pillar at 0.5 m/s, the reference straight through it
    let wps = [[0.0, 0.0, 1.2], [4.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.8, 0.0, -1.2], 0.0);
    x0[ix::VN] = 0.5;
    let segs = pillar();
    let cfg = config(true);
    let out = step(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    // THEN the plan is a success, every node keeps r_prop + margin (to 1 mm) and none is
    // behind the front face within the pillar's width
    assert!(out.status.is_success(), "{:?}", out.status);
    for (k, x) in out.plan.x.iter().enumerate().skip(1) {
        let d = disc_distance(x, &segs);
        assert!(
            d >= required(&cfg) - 1e-3,
            "node {k}: disc centre {d:.4} m from the pillar"
        );
        let inside = x[ix::PN] > 1.35 && x[ix::PN] < 1.65 && x[ix::PE].abs() < 0.15;
        assert!(!inside, "node {k} inside the pillar: {x:?}");
    }
    assert_eq!(out.clearance_slack_m, 0.0);
    // AND the soft cost alone (the paper's planner) does not keep that margin here: the
    // constraint is what holds it
    let soft = step(&mut Planner::new(&config(false)), x0, &segs, &wps, 0.0);
    let worst = soft
        .plan
        .x
        .iter()
        .skip(1)
        .map(|x| disc_distance(x, &segs))
        .fold(f64::INFINITY, f64::min);
    assert!(worst < required(&cfg) - 0.01, "soft cost kept {worst:.4} m");
}

/// A wall across the path at north 1.5–1.8 with a slot of `width` centred on east 0: two
/// obstacles (clusters), one each side of the slot, as perception separates them.
fn slot(width: f64) -> Vec<Segment> {
    let (s, n, h) = (1.5, 1.8, 0.5 * width);
    vec![
        seg_of(0, [s, -2.0], [s, -h]),
        seg_of(1, [s, h], [s, 2.0]),
        seg_of(0, [s, -h], [n, -h]),
        seg_of(1, [s, h], [n, h]),
    ]
}

#[test]
fn a_slot_only_the_folded_vehicle_fits_makes_the_plan_fold() {
    // GIVEN a 0.40 m slot: the unfolded vehicle (0.482 m) plus twice the margin does not fit,
    // folded (0.16 m) it does
    let cfg = config(true);
    let prm = VehicleParams::default();
    let unfolded = 2.0 * (prm.arm_length_m * std::f64::consts::FRAC_1_SQRT_2 + prm.prop_radius_m);
    let width = 0.40;
    assert!(unfolded + 2.0 * cfg.safety.clearance_margin_m > width);
    let segs = slot(width);
    let wps = [[0.0, 0.0, 1.2], [4.0, 0.0, 1.2]];
    let mut p = Planner::new(&cfg);
    let mut x = hover_state([0.5, 0.0, -1.2], 0.0);
    x[ix::VN] = 0.2;
    // WHEN the model flies the first stage of each plan until it is through
    let mut folded_inside = 0;
    for c in 0..120 {
        let out = step(&mut p, x, &segs, &wps, c as f64 * 0.1);
        assert!(out.status.is_success(), "cycle {c}: {:?}", out.status);
        for (k, xk) in out.plan.x.iter().enumerate().skip(1) {
            let d = disc_distance(xk, &segs);
            assert!(d >= required(&cfg) - 1e-3, "cycle {c} node {k}: {d:.4} m");
        }
        x = out.plan.x[1];
        if x[ix::PN] > 1.5 && x[ix::PN] < 1.8 {
            // THEN inside the slot the plan is folded far enough for the margin
            assert!(
                x[ix::ALPHA] > 1.0,
                "cycle {c}: joint {:.2} in the slot",
                x[ix::ALPHA]
            );
            folded_inside += 1;
        }
        if x[ix::PN] > 2.2 {
            break;
        }
    }
    assert!(
        folded_inside > 0 && x[ix::PN] > 2.2,
        "never went through: {x:?}"
    );
}

#[test]
fn a_start_inside_the_margin_is_feasible_and_the_plan_moves_away() {
    // GIVEN a wall 0.25 m east of an unfolded vehicle: its right disc centres are 0.089 m
    // from it, inside r_prop + margin = 0.13
    let cfg = config(true);
    let segs = [seg([-2.0, 0.25], [4.0, 0.25])];
    let wps = [[0.0, 0.0, 1.2], [4.0, 0.0, 1.2]];
    let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    let d0 = disc_distance(&x0, &segs);
    assert!(d0 < required(&cfg) - 0.03, "{d0}");
    let out = step(&mut Planner::new(&cfg), x0, &segs, &wps, 0.0);
    // THEN the QP is feasible (a plan, no fallback), the status says a slack was active, and
    // the plan ends clear of the margin without ever getting closer than the start
    assert!(out.status.is_success(), "{:?}", out.status);
    assert!(out.clearance_slack_m > 0.0);
    let dists: Vec<f64> = out.plan.x.iter().map(|x| disc_distance(x, &segs)).collect();
    assert!(dists.iter().all(|d| *d >= d0 - 1e-3), "{dists:?}");
    let last = *dists.last().unwrap();
    assert!(
        last >= required(&cfg) - 1e-3,
        "ends {last:.4} m from the wall"
    );
}

#[test]
fn a_wall_seen_late_at_speed_flies_the_plan_that_stops_short_not_the_blind_braking_plan() {
    // GIVEN the vehicle at 1.5 m/s north and a wall across its way, first seen 0.54 m ahead:
    // the braking plan (1 m/s²) needs 1.1 m to stop, so it runs into the wall; no plan can
    // keep the margin (the hardest stop the tilt bound allows puts the front props' edge at
    // 0.51 m, the margin begins at 0.49; at 0.6 m the margin is exactly reachable and the
    // solve converges clear of it), and none may go deeper into it than the start (0 m allowed)
    let mut cfg = config(true);
    cfg.mpc.acceptable_clearance_violation_m = 0.0;
    cfg.safety.brake_decel_mps2 = 1.0;
    // No harder braking (by default the braking plan would brake at up to 4 m/s² and stop
    // short): this test is of the branch that flies the iterate when braking cannot.
    cfg.safety.brake_decel_max_mps2 = 1.0;
    let wall_n = 0.54;
    let segs = [seg([wall_n, -3.0], [wall_n, 3.0])];
    let wps = [[0.0, 0.0, 1.2], [5.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    x0[ix::VN] = 1.5;
    let front = |x: &State| {
        let prm = VehicleParams::default();
        rotor_positions_body_m(&prm, x[ix::ALPHA])
            .iter()
            .map(|b| x[ix::PN] + x[ix::YAW].cos() * b[0] - x[ix::YAW].sin() * b[1])
            .fold(f64::NEG_INFINITY, f64::max)
            + prm.prop_radius_m
    };
    assert!(front(&x0) < wall_n, "starts clear of the wall");
    let mut p = Planner::new(&cfg);
    for cycle in 0..2 {
        let out = step(&mut p, x0, &segs, &wps, 0.1 * cycle as f64);
        // THEN the solve's own iterate is flown, as the one least deep in the margin
        assert!(
            matches!(out.status, PlanStatus::LeastDeep { .. }),
            "cycle {cycle}: {:?}",
            out.status
        );
        // AND no prop disc of it reaches the wall (the braking plan's would, by half a metre)
        let reach = out
            .plan
            .x
            .iter()
            .map(front)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            reach < wall_n,
            "cycle {cycle}: props reach north {reach:.3}"
        );
        // AND it stops: the last node is nearly at rest
        // AND it brakes harder than the braking plan: slower at 0.3 s than 1.5 − 0.3·1 m/s
        let v = out.plan.x[3][ix::VN];
        assert!(v < 0.8, "cycle {cycle}: {v:.2} m/s at 0.3 s");
        x0 = out.plan.x[1];
    }
}

#[test]
fn a_wall_seen_late_by_a_failed_solve_flies_the_braking_plan_not_the_failed_iterate() {
    // GIVEN the same wall seen late at 1.5 m/s, braking capped at 1 m/s² so that the braking
    // plan runs into it, but a state no QP can bring inside the tilt bound (rolled 2.5 rad):
    // the solve fails, and its iterate is no plan at all
    let mut cfg = config(true);
    cfg.mpc.acceptable_clearance_violation_m = 0.0;
    cfg.safety.brake_decel_mps2 = 1.0;
    cfg.safety.brake_decel_max_mps2 = 1.0;
    let segs = [seg([0.6, -3.0], [0.6, 3.0])];
    let wps = [[0.0, 0.0, 1.2], [5.0, 0.0, 1.2]];
    let mut x0 = hover_state([0.0, 0.0, -1.2], 0.0);
    x0[ix::VN] = 1.5;
    x0[ix::ROLL] = 2.5;
    let mut p = Planner::new(&cfg);
    let out = step(&mut p, x0, &segs, &wps, 0.0);
    // THEN the braking plan is flown, however deep it runs: only a solve whose dynamics hold
    // may be flown instead of it
    assert!(
        matches!(out.status, PlanStatus::Fallback { .. }),
        "{:?}",
        out.status
    );
    let decel = (out.plan.x[0][ix::VN] - out.plan.x[5][ix::VN]) / 0.5;
    assert!((decel - 1.0).abs() < 1e-6, "braking at {decel} m/s²");
}
