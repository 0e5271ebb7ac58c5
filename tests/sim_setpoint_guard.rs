//! The setpoint guard in closed loop (run with `cargo test --release`): on a random forest from
//! outside the repository, a vehicle cornered in front of a pillar, inside its clearance margin,
//! is walked into it by the setpoint lead when the guard is off (the plans back away and return,
//! and the sample at t + lead carries the return's push); with the guard it touches nothing.

use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::sim::metrics::Metrics;
use morphoplan::sim::{runner, World};
use std::path::Path;

fn fly(guard: bool) -> Metrics {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/forest_creep.toml");
    let world = World::load(&p).unwrap_or_else(|e| panic!("{e}"));
    let mut cfg = Config::default();
    cfg.sim.seed = 5;
    cfg.link.setpoint_guard = guard;
    runner::run(&world, &cfg, &WallClock::new(), &mut |_| {}).metrics
}

#[test]
fn the_guard_keeps_a_cornered_vehicle_out_of_the_pillar_the_lead_walks_it_into() {
    let off = fly(false);
    // Without the guard this flight touches: if it no longer does, it no longer shows what
    // the guard is for, and the world or seed should be replaced by one that does.
    assert!(
        off.collided && off.guard_active_s == 0.0,
        "guard off: {:?}, clearance {:.3} m",
        off.first_contact,
        off.min_clearance_m
    );
    let on = fly(true);
    assert!(
        on.success && on.first_contact.is_none() && on.min_clearance_m > 0.0,
        "guard on: {:?}, clearance {:.3} m",
        on.first_contact,
        on.min_clearance_m
    );
    assert!(on.guard_active_s > 0.0, "the guard never acted");
}
