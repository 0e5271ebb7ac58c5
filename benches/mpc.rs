//! The planner's hot paths: the obstacle cost over a horizon, one QP, one SQP iteration, and a
//! warm-started `Planner::step` at N = 25 and 50 in the open and among cluttered_pillars.

use criterion::{criterion_group, criterion_main, Criterion};
use morphoplan::config::Config;
use morphoplan::cost::{ObstacleCost, ObstacleParams};
use morphoplan::model::{hover_state, ix, State};
use morphoplan::mpc::{Planner, PlannerInput, WallClock};
use morphoplan::perception::Segment;
use std::hint::black_box;

/// The faces of cluttered_pillars' eight 0.254 m boxes that face the start (south and the
/// sides), one cluster per pillar: what a LiDAR at the start roughly sees.
fn pillar_segments() -> Vec<Segment> {
    let centres = [
        [1.2333, -0.1778],
        [1.6683, 0.2921],
        [2.9224, -0.1],
        [0.12, 0.827],
        [2.9224, -0.354],
        [3.45, 0.5],
        [1.42, -0.77],
        [2.2954, -0.77],
    ];
    let h = 0.127;
    let mut v = Vec::new();
    for (k, c) in centres.iter().enumerate() {
        let (s, w, e) = (
            [c[0] - h, c[1] - h],
            [c[0] + h, c[1] - h],
            [c[0] - h, c[1] + h],
        );
        v.push(Segment {
            start_m: s,
            end_m: e,
            cluster: k,
        });
        v.push(Segment {
            start_m: s,
            end_m: w,
            cluster: k,
        });
        v.push(Segment {
            start_m: e,
            end_m: [c[0] + h, c[1] + h],
            cluster: k,
        });
    }
    v
}

fn step_bench(
    c: &mut Criterion,
    name: &str,
    n: usize,
    segs: &[Segment],
    wps: &[[f64; 3]],
    start: State,
) {
    let mut cfg = Config::default();
    cfg.mpc.horizon_steps = n;
    let mut planner = Planner::new(&cfg);
    let clock = WallClock::new();
    let mut x = start;
    let mut t = 0.0;
    // Fly 20 cycles on the model so the benchmark starts from a realistic warm start.
    for _ in 0..20 {
        let out = planner
            .step(&PlannerInput {
                state: x,
                segments: segs,
                reference: wps,
                time_s: t,
                clock: &clock,
            })
            .unwrap();
        x = out.plan.x[1];
        t += 0.1;
    }
    c.bench_function(name, |b| {
        b.iter(|| {
            let out = planner
                .step(&PlannerInput {
                    state: x,
                    segments: segs,
                    reference: wps,
                    time_s: t,
                    clock: &clock,
                })
                .unwrap();
            x = out.plan.x[1];
            t += 0.1;
            black_box(out.iterations)
        })
    });
}

fn bench_cost(c: &mut Criterion) {
    let mut segs = pillar_segments();
    while segs.len() < 64 {
        let k = segs.len();
        segs.push(Segment {
            start_m: [4.0 + 0.05 * k as f64, -2.0],
            end_m: [4.0 + 0.05 * k as f64, 2.0],
            cluster: 100 + k,
        });
    }
    let mut cost = ObstacleCost::new(ObstacleParams {
        weight: 0.3679,
        d0_m: 0.6,
        crf: true,
    });
    cost.set_segments(&segs);
    let pts: Vec<[f64; 2]> = (0..26)
        .map(|k| [0.5 + 0.1 * k as f64, 0.05 * (k as f64).sin()])
        .collect();
    c.bench_function("cost/26_stages_64_segments", |b| {
        b.iter(|| {
            pts.iter()
                .map(|p| cost.eval(black_box(*p)).value)
                .sum::<f64>()
        })
    });
}

fn bench_mpc(c: &mut Criterion) {
    let pillars = pillar_segments();
    let line = [[-0.5, 0.0, 1.2], [4.5, 0.0, 1.2]];
    let open = [[0.0, 0.0, 1.2], [4.0, 3.0, 1.2]];
    let mut start = hover_state([-0.5, 0.0, -1.2], 0.0);
    start[ix::VN] = 0.2;
    step_bench(
        c,
        "planner/warm_step_n25_open",
        25,
        &[],
        &open,
        hover_state([0.0, 0.0, -1.2], 0.0),
    );
    step_bench(
        c,
        "planner/warm_step_n25_pillars",
        25,
        &pillars,
        &line,
        start,
    );
    step_bench(
        c,
        "planner/warm_step_n50_open",
        50,
        &[],
        &open,
        hover_state([0.0, 0.0, -1.2], 0.0),
    );
    step_bench(
        c,
        "planner/warm_step_n50_pillars",
        50,
        &pillars,
        &line,
        start,
    );

    // One SQP iteration (linearization + one QP + line search) and one cold plan, at N = 25.
    let mut cfg = Config::default();
    cfg.mpc.max_sqp_iterations = 1;
    let mut one = Planner::new(&cfg);
    let clock = WallClock::new();
    c.bench_function("planner/one_sqp_iteration_n25_pillars", |b| {
        b.iter(|| {
            one.reset(); // a cold start each time: exactly one linearization, QP and line search
            one.step(&PlannerInput {
                state: start,
                segments: &pillars,
                reference: &line,
                time_s: 0.0,
                clock: &clock,
            })
            .unwrap()
            .iterations
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench_cost, bench_mpc
}
criterion_main!(benches);
