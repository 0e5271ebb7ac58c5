//! The daemon's link stage taking finished planner cycles (`LinkStage::take_cycle`, shared by
//! `run` and the in-process `sitl`), on the scripted autopilot's fake clock: a plan is offered
//! to the link and flown; the planner's braking fallback is never offered, so the link brakes
//! on its own and the cycle records the setpoint actually being sent.

#[path = "support/script.rs"]
mod script;

use morphoplan::config::Config;
use morphoplan::daemon::companion::LinkStage;
use morphoplan::link::peer::PeerLock;
use morphoplan::link::Setpoint;
use morphoplan::link::{HoldReason, Phase};
use morphoplan::model::{hover_state, ix};
use morphoplan::mpc::{CostSplit, Plan, PlanStatus, PlannerOutput, Timings};
use morphoplan::perception::Scan;
use morphoplan::pipeline::Cycle;
use script::*;

fn cycle(t_s: f64, status: PlanStatus, plan: Plan) -> Cycle {
    let state = hover_state(
        [plan.x[0][ix::PN], plan.x[0][ix::PE], plan.x[0][ix::PD]],
        0.0,
    );
    Cycle {
        t_s,
        state,
        scan: Scan {
            stamp_s: t_s,
            angles_rad: Vec::new(),
            ranges_m: Vec::new(),
            quality: None,
        },
        segments: Vec::new(),
        output: Ok(PlannerOutput {
            status,
            plan,
            iterations: 1,
            qp_iterations: 10,
            timings: Timings::default(),
            cost: CostSplit::default(),
            stationarity: 0.0,
            feasibility: 0.0,
            clearance_slack_m: 0.0,
            references: Vec::new(),
        }),
        // What the cycle held before the link filled it in: never what is sent.
        setpoint: Setpoint {
            p_ned_m: [99.0, 99.0, 99.0],
            ..Setpoint::default()
        },
    }
}

#[test]
fn a_good_plan_is_taken_and_flown_and_the_braking_fallback_is_never_offered() {
    // GIVEN a pilot-engaged session flying north
    let mut stage = LinkStage::new(&Config::default(), PeerLock::learning());
    let mut s = Script::flying();
    engaged(stage.offboard_mut(), &mut s);
    let mut good = cycle(s.t, PlanStatus::Converged, plan_from(s.t, s.position));
    // THEN a good cycle's plan is taken, and the cycle records its setpoint at t + lead
    assert!(stage.take_cycle(&mut good));
    assert!(
        good.setpoint.p_ned_m[0] > s.position[0],
        "{:?}",
        good.setpoint
    );
    assert!(good.setpoint.v_ned_mps[0] > 0.5, "{:?}", good.setpoint);
    s.run(stage.offboard_mut(), 0.3);
    assert_eq!(stage.offboard().phase(), Phase::Active);
    let flying = s.last_setpoint();
    assert!(flying.vx > 0.5, "{flying:?}");
    // WHEN the planner hands out its fallback: a plan that starts now (so the link would fly
    // it if offered) and runs east at 1 m/s, not where the vehicle was going
    let mut east = plan_from(s.t, s.position);
    for x in &mut east.x {
        x[ix::VN] = 0.0;
        x[ix::VE] = 1.0;
    }
    let mut fallback = cycle(
        s.t,
        PlanStatus::Fallback {
            reason: "3 consecutive failures".into(),
        },
        east,
    );
    // THEN it is not taken: the cycle records what the link is sending, not the fallback's
    // setpoint
    assert!(!stage.take_cycle(&mut fallback));
    let sent = stage.offboard().last_sent().expect("a setpoint was sent");
    assert_eq!(fallback.setpoint, sent);
    // AND the link brakes on its own along the vehicle's way (north), never east
    s.run(stage.offboard_mut(), 0.2);
    assert_eq!(
        stage.offboard().phase(),
        Phase::Hold(HoldReason::PlannerFailed)
    );
    for (_, p) in s.setpoints_since(s.t - 0.15) {
        assert!(p.vy.abs() < 1e-6 && p.afy.abs() < 1e-6, "{p:?}");
    }
}
