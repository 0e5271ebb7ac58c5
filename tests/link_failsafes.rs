//! The failsafes of the offboard state machine, each driven on a fake clock: a stale scan, a
//! lost autopilot HEARTBEAT, stale telemetry and a daemon fault each stop the plan at once and
//! brake to a hold at the current heading (warned, with a STATUSTEXT); fresh inputs resume
//! from where the vehicle is, without a setpoint jump.

#[path = "support/script.rs"]
mod script;

use morphoplan::config::Config;
use morphoplan::link::codec;
use morphoplan::link::{HoldReason, LinkEvent, Offboard, Phase};
use morphoplan::model::footprint::Footprint;
use morphoplan::model::{ix, VehicleParams};
use morphoplan::perception::Segment;
use script::*;

/// Engaged by the pilot and flying a plan north at 1 m/s from the vehicle.
fn flying_a_plan() -> (Offboard, Script) {
    let mut link = Offboard::new(&Config::default());
    let mut s = Script::flying();
    engaged(&mut link, &mut s);
    assert!(link.offer_plan(&plan_from(s.t, s.position)));
    s.run(&mut link, 0.3);
    assert!(s.last_setpoint().vx > 0.5, "flying the plan");
    (link, s)
}

fn holding(link: &Offboard) -> Option<HoldReason> {
    match link.phase() {
        Phase::Hold(r) => Some(r),
        _ => None,
    }
}

#[test]
fn a_stale_scan_brakes_to_a_hold_at_once_and_resumes_without_a_jump() {
    let (mut link, mut s) = flying_a_plan();
    // The vehicle moves at 0.4 m/s north, yawed 1.0 in the autopilot's frame.
    s.velocity = [0.4, 0.0, 0.0];
    s.yaw_ap = 1.0;
    s.scans = false;
    let last_scan = s.t - 0.01;
    let took = s
        .run_until(&mut link, 1.0, |l| l.phase() != Phase::Active)
        .expect("never held");
    // THEN within safety.scan_timeout_s (0.3 s) of the last revolution, plus one scan period
    assert!(s.t - last_scan <= 0.3 + 0.1 + 0.02, "held after {took} s");
    assert_eq!(holding(&link), Some(HoldReason::StaleScan));
    // Braking at safety.brake_decel_mps2 along a trajectory from where the vehicle was, its
    // deceleration fed forward...
    s.run(&mut link, 0.1);
    let p = s.last_setpoint();
    assert!(p.afx == -1.0 && p.vx > 0.0 && p.vx < 0.4, "{p:?}");
    assert!(p.x > 1.0 && p.x < 1.08, "{p:?}");
    // ...to the stopping point, 0.4²/(2·1.0) = 0.08 m ahead, after 0.4 s; at rest; the
    // vehicle's own heading.
    s.run(&mut link, 0.35);
    let p = s.last_setpoint();
    assert!(
        (p.x - 1.08).abs() < 1e-5 && p.vx == 0.0 && p.afx == 0.0,
        "{p:?}"
    );
    assert!((p.yaw - 1.0).abs() < 1e-6, "heading kept: {}", p.yaw);
    let ev = link.drain_events();
    assert!(
        ev.contains(&LinkEvent::Holding(HoldReason::StaleScan)),
        "{ev:?}"
    );
    assert!(ev.iter().any(|e| e.is_fault()));
    assert!(statustexts(&s)
        .iter()
        .any(|t| t.contains("HOLD, LiDAR scan stale")));
    // An old plan offered now is not flown, even after the scans return.
    link.offer_plan(&plan_from(s.t - 1.0, [1.0, 2.0, -1.5]));
    s.scans = true;
    let t_back = s.t;
    s.run_until(&mut link, 0.5, |l| l.phase() == Phase::Active)
        .expect("never resumed");
    // A plan from a state measured during the hold: not flown.
    assert!(!link.offer_plan(&plan_from(s.t - 0.05, [1.0, 2.0, -1.5])));
    s.run(&mut link, 0.3);
    for (_, q) in s.setpoints_since(t_back) {
        assert_eq!((q.x, q.vx), (p.x, 0.0), "no jump on resume: {q:?}");
    }
}

#[test]
fn a_lost_heartbeat_holds_and_warns() {
    let (mut link, mut s) = flying_a_plan();
    s.heartbeat = false;
    let took = s
        .run_until(&mut link, 5.0, |l| l.phase() != Phase::Active)
        .expect("never held");
    // link.heartbeat_timeout_s is 3 s; HEARTBEAT came every 0.5 s.
    assert!((2.4..=3.1).contains(&took), "{took}");
    assert_eq!(holding(&link), Some(HoldReason::AutopilotLost));
    let ev = link.drain_events();
    assert!(ev.contains(&LinkEvent::AutopilotLost));
    s.run(&mut link, 0.5);
    assert_eq!(s.last_setpoint().vx, 0.0);
    // It comes back, still in OFFBOARD and armed: planning resumes from the vehicle.
    s.heartbeat = true;
    s.run_until(&mut link, 1.0, |l| l.phase() == Phase::Active)
        .expect("resumed");
    assert!(link.drain_events().contains(&LinkEvent::AutopilotBack));
}

#[test]
fn stale_telemetry_holds_the_last_setpoint_and_resumes_without_a_jump() {
    let (mut link, mut s) = flying_a_plan();
    // The plan now carries an acceleration feed-forward (a push to lean into), so the last
    // setpoint sent has one.
    let mut pushed = plan_from(s.t, s.position);
    pushed.feedforward_ned_mps2 = [0.7, -0.4, 0.0];
    assert!(link.offer_plan(&pushed));
    s.run(&mut link, 0.2);
    assert!(s.last_setpoint().afx > 0.5, "{:?}", s.last_setpoint());
    s.telemetry = false;
    s.run_until(&mut link, 1.0, |l| l.phase() != Phase::Active)
        .expect("never held");
    assert_eq!(holding(&link), Some(HoldReason::StaleTelemetry));
    assert!(link.vehicle_state(s.t).is_none());
    let t_hold = s.t - DT;
    let before = s
        .setpoints_since(0.0)
        .into_iter()
        .rfind(|(t, _)| *t < t_hold)
        .unwrap()
        .1;
    s.run(&mut link, 0.5);
    let held = s.last_setpoint();
    // Without a fresh state: the last setpoint sent, at rest, no longer accelerating.
    assert!(before.afx > 0.5, "{before:?}");
    assert_eq!(
        (held.x, held.vx, held.afx, held.afy),
        (before.x, 0.0, 0.0, 0.0)
    );
    // Telemetry returns: the first setpoints equal the hold, not the old plan's.
    s.telemetry = true;
    let t_back = s.t;
    s.run_until(&mut link, 0.5, |l| l.phase() == Phase::Active)
        .expect("resumed");
    s.run(&mut link, 0.5);
    for (_, q) in s.setpoints_since(t_back) {
        assert_eq!((q.x, q.vx), (held.x, 0.0), "jump on resume: {q:?}");
    }
    assert!(link.offer_plan(&plan_from(s.t, s.position)));
}

#[test]
fn a_fault_holds_for_good() {
    let (mut link, mut s) = flying_a_plan();
    link.fault();
    s.run(&mut link, 0.05);
    assert_eq!(holding(&link), Some(HoldReason::Fault));
    s.run(&mut link, 1.0);
    assert_eq!(holding(&link), Some(HoldReason::Fault));
    assert_eq!(s.last_setpoint().vx, 0.0);
    assert!(
        !link.offer_plan(&plan_from(s.t, s.position)),
        "no plan in a fault hold"
    );
}

#[test]
fn a_hold_is_not_left_for_the_pilot_mode_by_the_link() {
    // GIVEN a stale-scan hold WHEN the pilot leaves OFFBOARD THEN following, taken over.
    let (mut link, mut s) = flying_a_plan();
    s.scans = false;
    s.run(&mut link, 0.6);
    assert!(holding(&link).is_some());
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL;
    s.run(&mut link, 0.6);
    assert_eq!(link.phase(), Phase::Following);
    assert!(link.release(s.t).is_empty());
}

#[test]
fn the_planners_braking_fallback_is_not_flown_the_link_brakes_to_a_fixed_point() {
    // GIVEN a flown plan WHEN the planner returns its fallback (consecutive failures) THEN
    // the link brakes along one trajectory, anchored where the vehicle was, to one fixed
    // stopping point (a braking plan re-anchored at the moving vehicle every cycle would
    // start braking afresh each time and never stop), and resumes on a good plan.
    let (mut link, mut s) = flying_a_plan();
    s.velocity = [0.0, 0.0, -1.0]; // climbing at 1 m/s
    s.run(&mut link, 0.1);
    link.note_planner(false);
    s.run(&mut link, 0.05);
    assert_eq!(holding(&link), Some(HoldReason::PlannerFailed));
    let t0 = s.t - 0.05;
    let mut stopped = None;
    for k in 0..20 {
        s.position[2] -= 0.1; // the vehicle keeps rising for a while
        link.note_planner(false);
        s.run(&mut link, 0.1);
        let sp = s.last_setpoint();
        // z(τ) = −1.5 − (τ − ½τ²) from the hold's start (within a poll of t0), the
        // deceleration (1 m/s², downwards against the climb) fed forward, whatever the
        // vehicle does; at rest 1²/(2·1) = 0.5 m up after 1 s.
        let tau = (s.t - t0).min(1.0);
        let z = -1.5 - (tau - 0.5 * tau * tau);
        assert!((f64::from(sp.z) - z).abs() < 0.02, "step {k}: {sp:?}");
        if s.t - t0 < 0.9 {
            assert!(sp.afz == 1.0 && sp.vz < 0.0, "braking at step {k}: {sp:?}");
        }
        if s.t - t0 > 1.1 {
            let held = *stopped.get_or_insert(sp.z);
            assert!((f64::from(held) + 2.0).abs() < 1e-5, "{sp:?}");
            assert!(
                sp.z == held && sp.vz == 0.0 && sp.afz == 0.0,
                "step {k}: {sp:?}"
            );
        }
    }
    assert!(stopped.is_some());
    link.note_planner(true);
    s.run_until(&mut link, 0.5, |l| l.phase() == Phase::Active)
        .expect("resumed");
}

/// A wall across the vehicle's path, `inside` metres into the clearance margin of its
/// footprint as the link estimates it (`inside` < 0: beyond the margin).
fn wall_ahead(link: &mut Offboard, s: &Script, inside: f64) -> Segment {
    let cfg = Config::default();
    let prm = VehicleParams::from(&cfg.vehicle);
    let x = link.vehicle_state(s.t).expect("fresh telemetry");
    let f = Footprint::at(&prm, [x[ix::PN], x[ix::PE]], x[ix::YAW], x[ix::ALPHA]);
    let front = f.rotors_m.iter().map(|r| r[0]).fold(f64::MIN, f64::max);
    let n = front + prm.prop_radius_m + cfg.safety.clearance_margin_m - inside;
    Segment {
        start_m: [n, x[ix::PE] - 3.0],
        end_m: [n, x[ix::PE] + 3.0],
        cluster: 0,
    }
}

#[test]
fn inside_the_margin_of_a_wall_the_plan_s_push_towards_it_is_not_sent() {
    // GIVEN a plan at 1 m/s north and, 2 cm inside the margin, a wall across it
    let (mut link, mut s) = flying_a_plan();
    let wall = wall_ahead(&mut link, &s, 0.02);
    link.offer_segments(&[wall], [s.position[0], s.position[1]]);
    s.run(&mut link, 0.2);
    // THEN the setpoints stop pushing north (position offset, velocity, acceleration), and
    // the rest of the plan (east, down, heading) is kept
    let p = s.last_setpoint();
    assert!(f64::from(p.x) <= s.position[0] + 1e-6, "{p:?}");
    assert!(p.vx.abs() < 1e-6 && p.afx <= 1e-6, "{p:?}");
    assert!((f64::from(p.y) - s.position[1]).abs() < 1e-5, "{p:?}");
    assert!((f64::from(p.z) - s.position[2]).abs() < 1e-5, "{p:?}");
    // AND once the wall is beyond the margin, the plan is flown as planned again
    let wall = wall_ahead(&mut link, &s, -0.01);
    link.offer_segments(&[wall], [s.position[0], s.position[1]]);
    s.run(&mut link, 0.2);
    let p = s.last_setpoint();
    assert!(
        (p.vx - 1.0).abs() < 1e-5 && f64::from(p.x) > s.position[0] + 0.3,
        "{p:?}"
    );
}

#[test]
fn with_the_guard_off_the_plan_is_sent_as_planned_into_the_margin() {
    let mut cfg = Config::default();
    cfg.link.setpoint_guard = false;
    let mut link = Offboard::new(&cfg);
    let mut s = Script::flying();
    engaged(&mut link, &mut s);
    assert!(link.offer_plan(&plan_from(s.t, s.position)));
    s.run(&mut link, 0.3);
    let wall = wall_ahead(&mut link, &s, 0.02);
    link.offer_segments(&[wall], [s.position[0], s.position[1]]);
    s.run(&mut link, 0.2);
    let p = s.last_setpoint();
    assert!((p.vx - 1.0).abs() < 1e-5, "{p:?}");
}

#[test]
fn a_hold_brakes_harder_for_a_wall_its_stopping_point_lies_in() {
    // GIVEN a flown plan north at 1 m/s (its stopping point at 1 m/s² is 0.5 m ahead) and a
    // wall 0.2 m beyond the margin of the footprint ahead
    let (mut link, mut s) = flying_a_plan();
    s.velocity = [1.0, 0.0, 0.0];
    s.run(&mut link, 0.05);
    let wall = wall_ahead(&mut link, &s, -0.2);
    link.offer_segments(&[wall], [s.position[0], s.position[1]]);
    // WHEN the scan goes stale
    let from = s.position[0];
    s.scans = false;
    s.run_until(&mut link, 1.0, |l| l.phase() != Phase::Active)
        .expect("never held");
    s.run(&mut link, 0.1);
    assert_eq!(holding(&link), Some(HoldReason::StaleScan));
    // THEN it brakes harder than safety.brake_decel_mps2 (1 m/s², 0.5 m), ×1.5 a step until
    // the stop keeps the margin: 3.375 m/s², 0.148 m
    let p = s.last_setpoint();
    assert!((p.afx + 3.375).abs() < 1e-5, "{p:?}");
    s.run(&mut link, 0.5);
    let p = s.last_setpoint();
    let ahead = f64::from(p.x) - from;
    assert!(
        (0.1..=0.2 + 1e-4).contains(&ahead),
        "held {ahead:.3} m ahead: {p:?}"
    );
    assert!(p.vx == 0.0 && p.afx == 0.0, "{p:?}");
}

#[test]
fn a_hold_whose_reason_changes_keeps_braking_along_the_same_trajectory() {
    // GIVEN flying north at 1 m/s, braking to a hold for a stale scan
    let (mut link, mut s) = flying_a_plan();
    s.velocity = [1.0, 0.0, 0.0];
    s.scans = false;
    s.run_until(&mut link, 1.0, |l| l.phase() != Phase::Active)
        .expect("never held");
    let t_hold = s.t - DT;
    s.run(&mut link, 0.1);
    // WHEN a fault holds it for another reason mid-way
    link.fault();
    s.run(&mut link, 0.1);
    assert_eq!(holding(&link), Some(HoldReason::Fault));
    // THEN the setpoints still brake at safety.brake_decel_mps2 (1 m/s²) from where the hold
    // began: no jump to the stopping point
    for (t, p) in s.setpoints_since(t_hold) {
        let v = 1.0 - (t - t_hold);
        assert!(
            (f64::from(p.vx) - v).abs() < 1e-5 && p.afx == -1.0,
            "t {:.2}: {p:?}",
            t - t_hold
        );
    }
}
