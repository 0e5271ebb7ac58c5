//! Closed-loop flights of the bundled scenarios (run with `cargo test --release`). The
//! simulator plans under the iteration cap, not the wall clock (`sim.wall_clock_budget =
//! false`), so every result here is the same on a loaded or an idle machine.

use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::sim::metrics::Metrics;
use morphoplan::sim::{runner, World};
use std::path::Path;

fn world(name: &str) -> World {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/scenarios/{name}.toml"));
    World::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

fn fly(name: &str, cfg: &Config) -> Metrics {
    let clock = WallClock::new();
    runner::run(&world(name), cfg, &clock, &mut |_| {}).metrics
}

fn assert_passes(m: &Metrics) {
    assert!(
        m.expect_met,
        "{}: {:?}\n{m:#?}",
        m.scenario, m.expect_failures
    );
    assert!(
        m.min_clearance_m > 0.02,
        "{}: min clearance {:.3} m",
        m.scenario,
        m.min_clearance_m
    );
    assert!(
        m.first_contact.is_none(),
        "{}: {:?}",
        m.scenario,
        m.first_contact
    );
}

/// The metrics that must not depend on the machine (everything but solve times).
fn outcome(m: &Metrics) -> String {
    format!(
        "{} {} {:?} {:.9} {:.9} {:.9} {:.9} {} {} {:.9}",
        m.reached_goal,
        m.collided,
        m.time_to_goal_s,
        m.min_clearance_m,
        m.mean_deviation_m,
        m.max_deviation_m,
        m.max_joint_angle_rad,
        m.planner.cycles,
        m.planner.failures,
        m.planner.sqp_iterations_mean
    )
}

macro_rules! scenario_test {
    ($name:ident) => {
        #[test]
        fn $name() {
            assert_passes(&fly(stringify!($name), &Config::default()));
        }
    };
}

scenario_test!(narrow_window);
scenario_test!(cluttered_pillars);
scenario_test!(convex_gap);
scenario_test!(curved_passage);
scenario_test!(inclined_passage);
scenario_test!(open_field);
scenario_test!(forest_5);

#[test]
fn ablation_without_the_reduction_factor_deviates_more_or_fails() {
    let with = fly("cluttered_pillars", &Config::default());
    let mut cfg = Config::default();
    cfg.cost.crf = false;
    let without = fly("cluttered_pillars", &cfg);
    assert!(
        !without.success || without.mean_deviation_m > with.mean_deviation_m,
        "with {:.3} m, without {:.3} m (success {})",
        with.mean_deviation_m,
        without.mean_deviation_m,
        without.success
    );
}

#[test]
fn same_seed_same_flight_and_another_seed_still_succeeds() {
    let mut cfg = Config::default();
    cfg.sim.seed = 7;
    let (a, b) = (fly("narrow_window", &cfg), fly("narrow_window", &cfg));
    assert_eq!(outcome(&a), outcome(&b));
    cfg.sim.seed = 8;
    let c = fly("narrow_window", &cfg);
    assert_ne!(outcome(&a), outcome(&c), "the seed must change the noise");
    assert_passes(&c);
}

fn degraded() -> Config {
    let mut cfg = Config::default();
    cfg.sim.lidar_dropout_prob = 0.2;
    cfg.sim.lidar_noise_std_m = 0.02;
    cfg.sim.mass_scale = 1.1;
    cfg
}

/// 0.5 m/s² gusts (1 s correlation), `seed`.
fn gusty(seed: u64) -> Config {
    let mut cfg = Config::default();
    cfg.sim.gust_std_mps2 = 0.5;
    cfg.sim.gust_time_constant_s = 1.0;
    cfg.sim.seed = seed;
    cfg
}

/// 3 cm range noise, `seed`.
fn noisy(seed: u64) -> Config {
    let mut cfg = Config::default();
    cfg.sim.lidar_noise_std_m = 0.03;
    cfg.sim.seed = seed;
    cfg
}

/// Each degradation on both scenarios, two seeds each: no contact and `[expect]` met.
macro_rules! degraded_test {
    ($(#[$attr:meta])* $name:ident, $make:expr) => {
        #[test]
        $(#[$attr])*
        fn $name() {
            for scenario in ["narrow_window", "cluttered_pillars"] {
                for seed in [2, 3] {
                    let cfg: Config = $make(seed);
                    let m = fly(scenario, &cfg);
                    assert!(m.first_contact.is_none(), "{scenario} seed {seed}: {m:#?}");
                    assert!(
                        m.expect_met,
                        "{scenario} seed {seed}: {:?}",
                        m.expect_failures
                    );
                }
            }
        }
    };
}

// Without the disturbance feed-forward (`mpc.disturbance_feedforward = false`) seed 3 drifts
// into narrow_window's slot side, 0.16 m deep: this test guards the estimate and its sign.
degraded_test!(
    gusts_of_half_a_metre_per_second_squared_touch_nothing,
    gusty
);
degraded_test!(three_centimetres_of_range_noise_touch_nothing, noisy);
degraded_test!(dropouts_noise_and_mass_mismatch_touch_nothing, |seed| {
    let mut cfg = degraded();
    cfg.sim.seed = seed;
    cfg
});

#[test]
fn narrow_window_survives_dropouts_noise_and_mass_mismatch() {
    assert_passes(&fly("narrow_window", &degraded()));
}

#[test]
fn cluttered_pillars_survives_dropouts_noise_and_mass_mismatch() {
    assert_passes(&fly("cluttered_pillars", &degraded()));
}
