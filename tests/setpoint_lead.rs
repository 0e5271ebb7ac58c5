//! The setpoint lead through the simulator's follower and plant: plans that back away from an
//! obstacle before coming forward again are flown backwards, not into the obstacle.

use morphoplan::config::Config;
use morphoplan::link::setpoint::Lead;
use morphoplan::model::{hover_state, ix, VehicleParams};
use morphoplan::mpc::Plan;
use morphoplan::sim::follower::Follower;
use morphoplan::sim::plant::Plant;

/// A plan from north position `p` and velocity `v`, as a planner cornered in front of an
/// obstacle to the north makes it: brake at 2 m/s² and back away for 0.3 s, then come
/// forward at 2 m/s² (to pass the obstacle later). 0.1 s stages from `t0`.
fn backing_away(t0: f64, p: f64, v: f64) -> Plan {
    let (mut t_s, mut x) = (Vec::new(), Vec::new());
    let (mut p, mut v) = (p, v);
    for k in 0..=10 {
        let mut s = hover_state([p, 0.0, -1.2], 0.0);
        s[ix::VN] = v;
        t_s.push(t0 + 0.1 * k as f64);
        x.push(s);
        let a = if k < 3 { -2.0 } else { 2.0 };
        p += v * 0.1 + 0.5 * a * 0.01;
        v += a * 0.1;
    }
    let n = x.len();
    Plan {
        t_s,
        x,
        u: vec![[0.0; 5]; n - 1],
        feedforward_ned_mps2: [0.0; 3],
    }
}

/// Flies 1 s from rest at the origin, replanning [`backing_away`] from the measured state
/// every 0.1 s and streaming with `lead`; the farthest north the vehicle got, m.
fn farthest_north(lead: Lead) -> f64 {
    let cfg = Config::default();
    let prm = VehicleParams::from(&cfg.vehicle);
    let mut plant = Plant::new(&prm, &cfg.sim, hover_state([0.0, 0.0, -1.2], 0.0));
    let mut follower = Follower::new(&prm, &cfg.sim);
    let dt = 1.0 / cfg.sim.plant_rate_hz;
    let fol_every = (cfg.sim.plant_rate_hz / cfg.sim.follower_rate_hz).round() as usize;
    let plan_every = (cfg.sim.plant_rate_hz / 10.0).round() as usize;
    let mut u = [prm.hover_thrust_n(); 4];
    let mut plan = backing_away(0.0, 0.0, 0.0);
    let mut north = f64::NEG_INFINITY;
    for step in 0..(1.0 / dt).round() as usize {
        let t = step as f64 * dt;
        if step % plan_every == 0 {
            plan = backing_away(t, plant.x[ix::PN], plant.x[ix::VN]);
        }
        if step % fol_every == 0 {
            u = follower.update(&plant.x, &lead.sample(&plan, t), fol_every as f64 * dt);
        }
        plant.step(u, 0.0, [0.0; 2], dt);
        north = north.max(plant.x[ix::PN]);
    }
    north
}

#[test]
fn a_plan_that_backs_away_is_flown_backwards_with_the_reversal_guard() {
    let lead_s = Config::default().link.setpoint_lead_s;
    let guarded = farthest_north(Lead {
        lead_s,
        reversal_guard: true,
    });
    let unguarded = farthest_north(Lead {
        lead_s,
        reversal_guard: false,
    });
    // GIVEN plans whose every node lies south of where they start (from rest)
    let p = backing_away(0.0, 0.0, 0.0);
    assert!(p.x.iter().all(|x| x[ix::PN] <= 1e-12));
    // THEN, guarded, the vehicle never moves north of its start; unguarded, the acceleration
    // of the plan's return, fed forward 0.35 s early in every cycle, walks it north, towards
    // the obstacle, as in the random-forest contacts
    assert!(guarded < 0.005, "guarded: {guarded:.3} m north");
    assert!(unguarded > 0.1, "unguarded: {unguarded:.3} m north");
}
