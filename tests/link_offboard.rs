//! Autonomy and takeover rules of the offboard state machine, on a fake clock: by default the
//! link never asks for OFFBOARD and never arms and streams setpoints that follow the vehicle;
//! opted-in requests are bounded and only once; a takeover returns control to the pilot for
//! good; re-engaging plans from where the vehicle is; on exit a hold mode only while in
//! OFFBOARD; every message decoded back with its fields.

#[path = "support/script.rs"]
mod script;

use mavlink::dialects::common::{MavCmd, MavFrame, MavMessage, MavModeFlag, MavResult, MavType};
use morphoplan::link::codec::{self, Framer, MavHeader};
use morphoplan::link::{HoldReason, LinkEvent, Offboard, Phase};
use script::*;

fn is_setpoint(m: &MavMessage) -> bool {
    matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_))
}

/// Opted in to OFFBOARD requests and arming, on the ground: OFFBOARD granted, ARM being sent.
fn arming_on_the_ground() -> (Offboard, Script) {
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 2.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run_until(&mut link, 1.0, |l| l.phase() == Phase::Arming)
        .expect("never Arming");
    (link, s)
}

/// Runs the link for `secs`, the autopilot refusing `cmd` every 0.05 s.
fn refuse_for(link: &mut Offboard, s: &mut Script, cmd: MavCmd, secs: f64) {
    let ack = codec::command_ack(cmd, MavResult::MAV_RESULT_DENIED);
    for _ in 0..(secs / 0.05).round() as usize {
        link.handle(&ap_header(), &ack, s.t);
        s.run(link, 0.05);
    }
}

#[test]
fn by_default_the_link_never_asks_for_offboard_and_never_arms() {
    // GIVEN the defaults, a landed vehicle, then one the pilot flies, then one in OFFBOARD
    // but disarmed WHEN the link runs 20 s THEN not one DO_SET_MODE or ARM goes out.
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::new();
    s.run(&mut link, 6.0);
    (s.armed, s.landed) = (true, false);
    s.run(&mut link, 6.0);
    (s.armed, s.main_mode) = (false, codec::PX4_MAIN_MODE_OFFBOARD);
    s.run(&mut link, 8.0);
    assert_eq!(s.count(is_mode_request) + s.count(is_arm), 0);
    assert_eq!(link.phase(), Phase::Following);
    assert!(s.count(is_setpoint) > 500, "setpoints stream all along");
    // Outside a session the joint is not commanded.
    assert_eq!(s.count(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_ACTUATOR)), 0);
}

#[test]
fn following_setpoints_track_the_vehicle_position_and_heading_only_with_attitude() {
    // GIVEN position before any ATTITUDE WHEN the link runs THEN no setpoint (no yaw-0 hold)
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::flying();
    s.attitude = false;
    s.run(&mut link, 1.0);
    assert_eq!(s.count(is_setpoint), 0);
    assert_eq!(link.phase(), Phase::WaitingForAutopilot);
    // WHEN attitude arrives and the pilot moves the vehicle THEN setpoints follow it, at rest,
    // with the autopilot's own yaw (ψ + α/2 with α = 0).
    s.attitude = true;
    s.run(&mut link, 0.5);
    s.position = [3.0, -1.0, -2.0];
    s.velocity = [0.5, 0.0, 0.0];
    s.yaw_ap = 2.3;
    s.run(&mut link, 0.3);
    let p = s.last_setpoint();
    assert_eq!([p.x, p.y, p.z, p.vx, p.afx], [3.0, -1.0, -2.0, 0.0, 0.0]);
    assert!((p.yaw - 2.3).abs() < 1e-6, "{}", p.yaw);
}

#[test]
fn a_pilot_engaging_offboard_gets_no_jump_and_plans_from_then_on() {
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::flying();
    s.run(&mut link, 1.0);
    // A plan from before the session (the planner runs while the pilot flies): not flown.
    assert!(!link.offer_plan(&plan_from(s.t - 0.5, [1.0, 2.0, -1.5])));
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let t_engage = s.t;
    s.run_until(&mut link, 2.0, |l| l.phase() == Phase::Active)
        .expect("Active");
    let ev = link.drain_events();
    assert!(ev.contains(&LinkEvent::Engaged));
    assert!(
        !ev.contains(&LinkEvent::OffboardConfirmed),
        "never asked for"
    );
    // A job the planner started before the engagement, finished after it: not flown.
    assert!(!link.offer_plan(&plan_from(t_engage - 0.05, [1.0, 2.0, -1.5])));
    // THEN the setpoints hold where the vehicle is until a new plan arrives
    s.run(&mut link, 0.3);
    for (_, p) in s.setpoints_since(t_engage) {
        assert_eq!([p.x, p.y, p.z, p.vx], [1.0, 2.0, -1.5, 0.0]);
    }
    assert!(link.offer_plan(&plan_from(s.t, [1.0, 2.0, -1.5])));
    s.run(&mut link, 0.2);
    let p = s.last_setpoint();
    assert!(p.x > 1.3 && p.vx == 1.0, "the new plan is flown: {p:?}");
    assert_eq!(s.count(is_mode_request) + s.count(is_arm), 0);
}

#[test]
fn opted_in_on_the_ground_it_asks_for_offboard_after_the_warmup_then_arms() {
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 3.0);
    let sps = s.times(is_setpoint);
    let modes = s.times(is_mode_request);
    assert!(!modes.is_empty() && modes[0] - sps[0] >= 1.5, "{modes:?}");
    assert_eq!(s.count(is_arm), 0, "no ARM before OFFBOARD");
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run(&mut link, 1.5);
    assert_eq!(link.phase(), Phase::Arming);
    assert!(s.count(is_arm) >= 1);
    s.armed = true;
    take_off(&mut link, &mut s);
    assert!(link.drain_events().contains(&LinkEvent::Airborne));
}

#[test]
fn a_failing_planner_does_not_stop_the_take_off_climb() {
    // GIVEN opted in, engaged on the ground and climbing to the take-off altitude
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 3.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.armed = true;
    s.run_until(&mut link, 2.0, |l| l.phase() == Phase::TakingOff)
        .expect("never TakingOff");
    let climb = s.last_setpoint();
    // WHEN the planner fails (it has no plan to give before the vehicle is up)
    link.note_planner(false);
    s.run(&mut link, 0.5);
    // THEN the link keeps climbing to its own take-off point: no planner hold
    assert_eq!(link.phase(), Phase::TakingOff);
    let sp = s.last_setpoint();
    assert_eq!((sp.x, sp.y, sp.z), (climb.x, climb.y, climb.z), "{sp:?}");
    // ... and once up, the planner's failure holds as in flight
    s.position[2] -= 1.0;
    s.landed = false;
    s.run(&mut link, 0.5);
    assert_eq!(link.phase(), Phase::Hold(HoldReason::PlannerFailed));
}

#[test]
fn request_offboard_without_arm_waits_for_the_pilot_to_fly() {
    // GIVEN request_offboard but not arm, a landed vehicle THEN no request while landed
    let mut link = Offboard::new(&cfg(true, false));
    let mut s = Script::new();
    s.run(&mut link, 5.0);
    assert_eq!(s.count(is_mode_request), 0);
    // ... nor while the pilot has armed it on the ground (OFFBOARD would take off)
    s.armed = true;
    s.run(&mut link, 3.0);
    assert_eq!(s.count(is_mode_request), 0);
    // ... nor for a vehicle that reads in the air but is disarmed
    (s.armed, s.landed) = (false, false);
    s.run(&mut link, 3.0);
    assert_eq!(s.count(is_mode_request), 0);
    // WHEN the pilot arms and takes off THEN OFFBOARD is asked for; never ARM
    (s.armed, s.landed) = (true, false);
    s.run(&mut link, 1.0);
    assert!(s.count(is_mode_request) >= 1);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run_until(&mut link, 2.0, |l| l.phase() == Phase::Active)
        .expect("Active");
    assert_eq!(s.count(is_arm), 0);
    let ev = link.drain_events();
    let confirmed = ev.iter().filter(|e| **e == LinkEvent::OffboardConfirmed);
    assert_eq!(confirmed.count(), 1, "{ev:?}");
}

#[test]
fn a_refused_command_is_retried_a_bounded_number_of_times_then_reported() {
    let c = cfg(true, true);
    let mut link = Offboard::new(&c);
    let mut s = Script::new();
    s.run(&mut link, 1.6); // the first request
    refuse_for(&mut link, &mut s, MavCmd::MAV_CMD_DO_SET_MODE, 10.0);
    let confirmations: Vec<u8> = s
        .sent
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_DO_SET_MODE => {
                Some(c.confirmation)
            }
            _ => None,
        })
        .collect();
    assert_eq!(confirmations, vec![0, 1, 2, 3, 4], "command_retries = 5");
    let ev = link.drain_events();
    assert!(ev.iter().any(|e| matches!(
        e,
        LinkEvent::CommandGaveUp {
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            attempts: 5
        }
    )));
    assert!(statustexts(&s).iter().any(|t| t.contains("gave up")));
    assert_eq!(link.phase(), Phase::Following);
    // ... for good: the refused request is not started over
    s.run(&mut link, 5.0);
    assert_eq!(s.count(is_mode_request), 5, "asked again after giving up");
}

#[test]
fn a_refused_arm_is_given_up_for_good_and_only_the_arm() {
    // GIVEN opted in, OFFBOARD granted, ARM refused every time
    let (mut link, mut s) = arming_on_the_ground();
    let modes = s.count(is_mode_request);
    refuse_for(&mut link, &mut s, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 5.0);
    // THEN five ARMs, then it gives up and stays out of the way in OFFBOARD, disarmed
    assert_eq!(s.count(is_arm), 5);
    assert!(link.drain_events().iter().any(|e| matches!(
        e,
        LinkEvent::CommandGaveUp {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            attempts: 5
        }
    )));
    assert_eq!(link.phase(), Phase::Following);
    assert_eq!(s.count(is_mode_request), modes);
}

#[test]
fn requesting_stops_when_the_pilot_picks_another_mode() {
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 1.7);
    assert_eq!(link.phase(), Phase::RequestingOffboard);
    let n = s.count(is_mode_request);
    s.main_mode = 2; // ALTCTL
    s.run(&mut link, 5.0);
    assert_eq!(s.count(is_mode_request), n);
    assert_eq!(link.phase(), Phase::Following);
}

#[test]
fn after_a_takeover_it_never_asks_again_and_reengaging_plans_from_the_vehicle() {
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::flying();
    s.run(&mut link, 2.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run_until(&mut link, 2.0, |l| l.phase() == Phase::Active)
        .expect("Active");
    link.offer_plan(&plan_from(s.t, [1.0, 2.0, -1.5]));
    s.run(&mut link, 0.5);
    // The pilot takes over, moves the vehicle 2 m, and re-engages OFFBOARD.
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL;
    s.run(&mut link, 1.0);
    assert_eq!(link.phase(), Phase::Following);
    assert!(link
        .drain_events()
        .iter()
        .any(|e| matches!(e, LinkEvent::TakenOver { .. })));
    let modes = s.count(is_mode_request);
    s.position = [3.0, 2.0, -1.5];
    s.run(&mut link, 5.0);
    assert_eq!(s.count(is_mode_request), modes, "never asks again");
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let t_back = s.t;
    s.run_until(&mut link, 2.0, |l| l.phase() == Phase::Active)
        .expect("Active");
    s.run(&mut link, 0.3);
    for (_, p) in s.setpoints_since(t_back) {
        assert_eq!(
            (p.x, p.vx),
            (3.0, 0.0),
            "holds where the vehicle is, not the old plan"
        );
    }
}

#[test]
fn a_takeover_while_the_joint_folds_keeps_its_command_in_the_heading_it_hands_over() {
    // GIVEN a session flying a folded plan (α = 1.2 rad): the link commands the joint, and
    // the servo model moves the estimate there at the rate limit
    let c = cfg(false, false);
    let (f, rate) = (c.vehicle.yaw_offset_factor, c.vehicle.servo_rate_max_radps);
    let alpha = 1.2;
    let mut link = Offboard::new(&c);
    let mut s = Script::flying();
    engaged(&mut link, &mut s);
    let t_offer = s.t;
    let mut plan = plan_from(s.t, s.position);
    plan.x
        .iter_mut()
        .for_each(|x| x[morphoplan::model::ix::ALPHA] = alpha);
    assert!(link.offer_plan(&plan));
    let commanded = |s: &Script| {
        s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_ACTUATOR))
            .into_iter()
            .find(|&t| t >= t_offer)
    };
    while commanded(&s).is_none() && s.t < t_offer + 1.0 {
        s.run(&mut link, DT);
    }
    let t_cmd = commanded(&s).expect("the plan's joint is commanded");
    // WHEN the pilot takes over before the fold is done
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL;
    s.run_until(&mut link, 1.0, |l| l.phase() == Phase::Following)
        .expect("Following");
    let t_follow = s.t - DT - 1e-9; // the last step's poll was the first in Following
    s.run(&mut link, 0.5);
    // THEN the following setpoints carry the commanded joint, not the half-way estimate: the
    // heading in the autopilot's frame is ψ + f·α_cmd with ψ = ψ_ap − f·α_est, so it turns
    // with the estimate until the fold completes (the estimate's α would hand over ψ_ap and
    // stop the heading where the half-folded frame points)
    let mut moving = 0;
    for (t, p) in s.setpoints_since(t_follow) {
        let est = (rate * (t - t_cmd)).min(alpha);
        let want = s.yaw_ap - f * est + f * alpha;
        assert!(
            (f64::from(p.yaw) - want).abs() < 1e-5,
            "t {t:.2}: yaw {} want {want} (estimate {est:.3})",
            p.yaw
        );
        if est < alpha - 0.1 {
            moving += 1;
        }
    }
    assert!(
        moving >= 3,
        "test set-up: {moving} setpoints while the joint moves"
    );
    // AND outside the session the joint is no longer commanded
    let last_cmd = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_ACTUATOR));
    assert!(last_cmd.iter().all(|&t| t < t_follow), "{last_cmd:?}");
}

#[test]
fn on_exit_a_hold_mode_is_asked_for_only_in_offboard() {
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::flying();
    s.run(&mut link, 1.0);
    assert!(
        link.release(s.t).is_empty(),
        "POSCTL is the pilot's: left alone"
    );
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run(&mut link, 1.0);
    let out = link.release(s.t);
    let loiter = out.iter().any(|m| {
        matches!(m, MavMessage::COMMAND_LONG(c)
        if c.command == MavCmd::MAV_CMD_DO_SET_MODE
            && (c.param1, c.param2, c.param3) == (1.0, 4.0, 3.0))
    });
    assert!(loiter, "{out:?}");
}

#[test]
fn messages_from_other_systems_are_counted_and_ignored() {
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::flying();
    s.run(&mut link, 0.6);
    let other = MavHeader {
        system_id: 7,
        component_id: 1,
        sequence: 0,
    };
    let hb = codec::autopilot_heartbeat(codec::px4_custom_mode(6, 0), true);
    link.handle(&other, &hb, s.t);
    link.handle(&other, &codec::local_position(0, [9.0; 3], [0.0; 3]), s.t);
    assert_eq!(link.autopilot_mode().map(|m| m.main_mode), Some(3));
    assert_eq!(link.target().map(|t| t.system_id), Some(1));
    assert_eq!(link.foreign_messages, 2);
}

#[test]
fn every_message_we_send_decodes_back_with_its_fields() {
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 2.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run(&mut link, 1.2);
    s.armed = true;
    take_off(&mut link, &mut s);
    link.offer_plan(&plan_from(s.t, s.position));
    s.run(&mut link, 1.0);
    s.scans = false;
    s.run(&mut link, 0.5); // a hold, with its STATUSTEXT
    let mut framer = Framer::new(1, codec::COMPANION_COMPONENT_ID);
    let mut bytes = Vec::new();
    for (_, m) in &s.sent {
        bytes.extend(framer.frame(m));
    }
    let back = codec::decode_datagram(&bytes);
    assert_eq!(back.len(), s.sent.len());
    let mut seen = [0usize; 5];
    for ((h, m), (t, orig)) in back.iter().zip(&s.sent) {
        assert_eq!(m, orig);
        assert_eq!((h.system_id, h.component_id), (1, 191));
        match m {
            MavMessage::HEARTBEAT(b) => {
                seen[0] += 1;
                assert_eq!(b.mavtype, MavType::MAV_TYPE_ONBOARD_CONTROLLER);
                assert!(!b
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => {
                seen[1] += 1;
                let ms = f64::from(p.time_boot_ms);
                assert!((ms - 1000.0 * t).abs() <= 1.0, "{ms} ms at {t} s");
                assert_eq!(
                    p.type_mask.bits(),
                    2048,
                    "all but the yaw rate (off by default)"
                );
                assert_eq!(p.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
                assert_eq!((p.target_system, p.target_component), (1, 1));
            }
            MavMessage::COMMAND_LONG(c) => {
                seen[2] += 1;
                assert_eq!((c.target_system, c.target_component), (1, 1));
                let params = [c.param1, c.param2, c.param3, c.param4, c.param5, c.param6];
                assert!(
                    params.iter().all(|v| v.is_finite()) && c.param7 == 0.0,
                    "{c:?}"
                );
                match c.command {
                    MavCmd::MAV_CMD_DO_SET_ACTUATOR => assert_eq!(params[1..], [0.0; 5]),
                    MavCmd::MAV_CMD_DO_SET_MODE => assert_eq!(params[..3], [1.0, 6.0, 0.0]),
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => assert_eq!(params[..2], [1.0, 0.0]),
                    other => panic!("unexpected command {other:?}"),
                }
            }
            MavMessage::STATUSTEXT(_) => seen[3] += 1,
            other => panic!("unexpected message {other:?}"),
        }
    }
    assert!(
        seen[0] >= 4 && seen[1] > 100 && seen[2] > 10 && seen[3] >= 2,
        "{seen:?}"
    );
}

#[test]
fn an_accepted_request_waits_for_the_heartbeat_to_show_it_and_only_refusals_of_others_are_reported()
{
    // GIVEN opted in, the first DO_SET_MODE sent (retried every 0.5 s while unanswered)
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 3.0);
    let first = s.times(is_mode_request);
    assert!(first.len() >= 2, "retried while unanswered: {first:?}");
    assert!(
        first.windows(2).all(|w| (w[1] - w[0] - 0.5).abs() < 1e-6),
        "{first:?}"
    );
    // WHEN the autopilot accepts it, but its HEARTBEAT still shows POSCTL
    let t_ack = s.t;
    let ack = codec::command_ack(MavCmd::MAV_CMD_DO_SET_MODE, MavResult::MAV_RESULT_ACCEPTED);
    link.handle(&ap_header(), &ack, t_ack);
    // ... and acks of commands that are not the request arrive: one accepted, one refused
    let actuator = MavCmd::MAV_CMD_DO_SET_ACTUATOR;
    let ok = codec::command_ack(actuator, MavResult::MAV_RESULT_ACCEPTED);
    link.handle(&ap_header(), &ok, t_ack);
    let refused = codec::command_ack(actuator, MavResult::MAV_RESULT_DENIED);
    link.handle(&ap_header(), &refused, t_ack);
    s.run(&mut link, 2.0);
    // THEN the request is not sent again until the HEARTBEAT had 1.5 s to show OFFBOARD
    let again: Vec<f64> = s
        .times(is_mode_request)
        .into_iter()
        .filter(|&t| t > t_ack)
        .collect();
    assert!(
        !again.is_empty(),
        "resent once the heartbeat did not show it"
    );
    assert!(
        (again[0] - (t_ack + 1.5)).abs() < 1.5 * DT,
        "resent at {:.2}, accepted at {t_ack:.2}",
        again[0]
    );
    // AND the events carry our command's ack and the refusal, not the routine accepted ack
    let acks: Vec<(MavCmd, MavResult)> = link
        .drain_events()
        .into_iter()
        .filter_map(|e| match e {
            LinkEvent::CommandAck { command, result } => Some((command, result)),
            _ => None,
        })
        .collect();
    assert_eq!(
        acks,
        [
            (MavCmd::MAV_CMD_DO_SET_MODE, MavResult::MAV_RESULT_ACCEPTED),
            (actuator, MavResult::MAV_RESULT_DENIED)
        ]
    );
}

#[test]
fn only_an_autopilot_s_heartbeat_makes_the_target_not_a_ground_station_s_or_a_companion_s() {
    use mavlink::dialects::common::{MavAutopilot, HEARTBEAT_DATA};
    let MavMessage::HEARTBEAT(px4) = codec::autopilot_heartbeat(codec::px4_custom_mode(3, 0), true)
    else {
        unreachable!("a HEARTBEAT")
    };
    let from = |system_id, component_id| MavHeader {
        system_id,
        component_id,
        sequence: 0,
    };
    // GIVEN heartbeats that are not an autopilot's: a ground station (QGroundControl says
    // "no autopilot"), a ground station that names one, a companion that names one, a
    // component of the vehicle that flies nothing (a camera's type, "no autopilot")
    let not_autopilots = [
        (
            MavType::MAV_TYPE_GCS,
            MavAutopilot::MAV_AUTOPILOT_INVALID,
            255,
        ),
        (MavType::MAV_TYPE_GCS, MavAutopilot::MAV_AUTOPILOT_PX4, 254),
        (
            MavType::MAV_TYPE_ONBOARD_CONTROLLER,
            MavAutopilot::MAV_AUTOPILOT_PX4,
            2,
        ),
        (
            MavType::MAV_TYPE_QUADROTOR,
            MavAutopilot::MAV_AUTOPILOT_INVALID,
            3,
        ),
    ];
    let mut link = Offboard::new(&cfg(false, false));
    for (i, (mavtype, autopilot, system)) in not_autopilots.into_iter().enumerate() {
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype,
            autopilot,
            ..px4.clone()
        });
        link.handle(&from(system, 1), &hb, 0.1 * i as f64);
        // THEN none of them is taken for the vehicle
        assert_eq!(link.target(), None, "{mavtype:?} {autopilot:?}");
    }
    assert_eq!(link.autopilot_mode(), None);
    // WHEN the autopilot's own arrives THEN it is the target, and the others stay foreign
    link.handle(&from(1, 1), &MavMessage::HEARTBEAT(px4.clone()), 1.0);
    assert_eq!(
        link.target().map(|t| (t.system_id, t.component_id)),
        Some((1, 1))
    );
    assert_eq!(link.autopilot_mode().map(|m| m.main_mode), Some(3));
    let gcs = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..px4
    });
    link.handle(&from(255, 1), &gcs, 1.1);
    assert_eq!(link.foreign_messages, 1);
}

#[test]
fn the_link_reports_what_it_heard_and_sent_for_the_daemon_s_status_line() {
    use mavlink::dialects::common::{MavLandedState, MavSeverity, EXTENDED_SYS_STATE_DATA};
    // GIVEN a link that has heard nothing
    let mut link = Offboard::new(&cfg(false, false));
    assert_eq!(link.landed(), None);
    assert_eq!(link.telemetry_age_s(5.0), None);
    assert_eq!(link.session_start_s(), None);
    assert!(link.last_sent().is_none());
    // WHEN a landed vehicle is heard THEN it reads landed, and the setpoint sent is its position
    let mut s = Script::new();
    s.run(&mut link, 1.0);
    assert_eq!(link.landed(), Some(true));
    let sent = link.last_sent().expect("following setpoints are sent");
    let last = s.last_setpoint();
    assert_eq!(sent.p_ned_m, [1.0, 2.0, -1.5]);
    assert_eq!(sent.p_ned_m.map(|c| c as f32), [last.x, last.y, last.z]);
    // ... the age of position and attitude counts from the older of the two
    s.telemetry = false;
    let t0 = s.t + 0.013;
    link.handle(
        &ap_header(),
        &codec::local_position(0, s.position, [0.0; 3]),
        t0,
    );
    link.handle(
        &ap_header(),
        &codec::attitude(0, [0.0; 3], [0.0; 3]),
        t0 + 0.1,
    );
    let age = link.telemetry_age_s(t0 + 0.37).expect("an age");
    assert!((age - 0.37).abs() < 1e-9, "{age}");
    s.telemetry = true;
    // ... plans offered before a session are counted as stale, one by one
    for _ in 0..3 {
        assert!(!link.offer_plan(&plan_from(s.t, s.position)));
    }
    assert_eq!(link.stale_plans, 3);
    // ... an undefined landed state is not known, not "in the air"
    let undefined = MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
        vtol_state: mavlink::dialects::common::MavVtolState::MAV_VTOL_STATE_UNDEFINED,
        landed_state: MavLandedState::MAV_LANDED_STATE_UNDEFINED,
    });
    link.handle(&ap_header(), &undefined, s.t);
    assert_eq!(link.landed(), None);
    // ... the autopilot's own messages arrive as events, without their padding
    let text = codec::statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Preflight Fail: ekf");
    link.handle(&ap_header(), &text, s.t);
    assert!(link
        .drain_events()
        .contains(&LinkEvent::StatusText("Preflight Fail: ekf".into())));
    // WHEN the pilot flies and engages OFFBOARD THEN the session starts at the switch
    let mut link = Offboard::new(&cfg(false, false));
    let mut s = Script::flying();
    engaged(&mut link, &mut s);
    assert_eq!(link.landed(), Some(false));
    let t_switch = s.t - DT; // the last step's poll
    let start = link.session_start_s().expect("in a session");
    assert!((start - t_switch).abs() < 1e-9, "{start} {t_switch}");
    // ... and a takeover ends it
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL;
    s.run(&mut link, 1.0);
    assert_eq!(link.session_start_s(), None);
}

/// When the link sent what `pred` picks, from `t0` on.
fn times_from(s: &Script, t0: f64, pred: fn(&MavMessage) -> bool) -> Vec<f64> {
    s.times(pred).into_iter().filter(|&t| t >= t0).collect()
}

/// The events of the kind `pred` among `ev`.
fn count_events(ev: &[LinkEvent], pred: impl Fn(&LinkEvent) -> bool) -> usize {
    ev.iter().filter(|e| pred(e)).count()
}

#[test]
fn a_pilot_leaving_offboard_while_it_arms_stops_the_arm_for_good() {
    // GIVEN opted in, OFFBOARD granted on the ground, ARM being sent
    let (mut link, mut s) = arming_on_the_ground();
    s.run(&mut link, 0.3);
    assert!(s.count(is_arm) >= 1);
    // WHEN the pilot picks POSCTL before the vehicle is armed
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL;
    let t_switch = s.t;
    s.run(&mut link, 5.0);
    // THEN no ARM goes out once the HEARTBEAT shows it (the next one, within 0.5 s), nor any
    // request, ever again: the pilot has control
    let late = |t: &f64| *t > t_switch + 0.5;
    assert_eq!(s.times(is_arm).iter().filter(|t| late(t)).count(), 0);
    assert_eq!(
        s.times(is_mode_request).iter().filter(|t| late(t)).count(),
        0
    );
    assert_eq!(link.phase(), Phase::Following);
    let ev = link.drain_events();
    assert_eq!(
        count_events(&ev, |e| matches!(e, LinkEvent::TakenOver { .. })),
        1
    );
}

#[test]
fn a_granted_request_is_confirmed_once_and_the_arm_goes_out_with_the_heartbeat_that_shows_it() {
    // GIVEN opted in, asking for OFFBOARD on the ground
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 2.0);
    assert_eq!(link.phase(), Phase::RequestingOffboard);
    // WHEN the autopilot switches; its next HEARTBEAT (every 0.5 s) shows it
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let t_hb = (s.t / 0.5).ceil() * 0.5;
    s.run(&mut link, 1.0);
    // THEN the first ARM goes out in that very poll, and no request after it
    let arms = s.times(is_arm);
    assert!(
        !arms.is_empty() && (arms[0] - t_hb).abs() < 1e-9,
        "{arms:?}, heartbeat at {t_hb}"
    );
    assert!(s.times(is_mode_request).iter().all(|&t| t < t_hb));
    // ... and OFFBOARD is confirmed once
    let ev = link.drain_events();
    assert_eq!(
        count_events(&ev, |e| *e == LinkEvent::OffboardConfirmed),
        1,
        "{ev:?}"
    );
}

#[test]
fn a_request_granted_after_the_pilot_disarmed_is_not_repeated_and_nothing_is_armed() {
    // GIVEN request_offboard without arm, the pilot flying: OFFBOARD is asked for
    let mut link = Offboard::new(&cfg(true, false));
    let mut s = Script::flying();
    s.run(&mut link, 2.0);
    assert_eq!(link.phase(), Phase::RequestingOffboard);
    // WHEN the pilot lands and disarms, and then the autopilot grants OFFBOARD
    (s.armed, s.landed) = (false, true);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let t_hb = (s.t / 0.5).ceil() * 0.5;
    s.run(&mut link, 4.0);
    // THEN the request stops with the HEARTBEAT that shows it, confirmed once; no ARM
    assert!(
        s.times(is_mode_request).iter().all(|&t| t < t_hb),
        "{:?}",
        s.times(is_mode_request)
    );
    assert_eq!(s.count(is_arm), 0);
    assert_eq!(link.phase(), Phase::Following);
    let ev = link.drain_events();
    assert_eq!(count_events(&ev, |e| *e == LinkEvent::OffboardConfirmed), 1);
}

#[test]
fn outside_a_session_a_silent_autopilot_stops_everything_and_the_warm_up_starts_again_on_its_return(
) {
    // GIVEN opted in (with retries enough not to give up while the autopilot is silent), and
    // an autopilot that is heard only from t = 2 s
    let mut c = cfg(true, true);
    c.link.command_retries = 50;
    let mut link = Offboard::new(&c);
    let mut s = Script::new();
    (s.heartbeat, s.telemetry) = (false, false);
    s.run(&mut link, 2.0);
    assert!(s
        .sent
        .iter()
        .all(|(_, m)| !is_setpoint(m) && !is_mode_request(m)));
    // THEN nothing was lost that was never found
    assert_eq!(
        count_events(&link.drain_events(), |e| *e == LinkEvent::AutopilotLost),
        0
    );
    // WHEN it is heard THEN OFFBOARD is asked for a warm-up (1.5 s) after streaming began
    (s.heartbeat, s.telemetry) = (true, true);
    s.run(&mut link, 2.5);
    let first_sp = s.times(is_setpoint)[0];
    let first_req = s.times(is_mode_request)[0];
    assert!(first_req - first_sp >= 1.5 - 1e-9, "{first_sp} {first_req}");
    assert_eq!(link.phase(), Phase::RequestingOffboard);
    // WHEN its HEARTBEAT stops (position still arrives) THEN after heartbeat_timeout_s (3 s)
    // the link waits: no setpoints, no requests to a vehicle it cannot hear
    s.heartbeat = false;
    let t_silent = s.t;
    s.run_until(&mut link, 4.0, |l| l.phase() == Phase::WaitingForAutopilot)
        .expect("never waited");
    let t_wait = s.t;
    assert!(t_wait - t_silent <= 3.1, "{}", t_wait - t_silent);
    s.run(&mut link, 2.0);
    assert_eq!(link.phase(), Phase::WaitingForAutopilot);
    assert_eq!(times_from(&s, t_wait, is_setpoint).len(), 0);
    assert_eq!(times_from(&s, t_wait, is_mode_request).len(), 0);
    let ev = link.drain_events();
    assert_eq!(count_events(&ev, |e| *e == LinkEvent::AutopilotLost), 1);
    assert_eq!(count_events(&ev, |e| *e == LinkEvent::TelemetryLost), 1);
    // WHEN it is back THEN the warm-up starts over before OFFBOARD is asked for again
    s.heartbeat = true;
    let t_back = s.t;
    s.run(&mut link, 2.5);
    let sp_back = *times_from(&s, t_back, is_setpoint)
        .first()
        .expect("streams again");
    let req_back = *times_from(&s, t_back, is_mode_request)
        .first()
        .expect("asks again");
    assert!(req_back - sp_back >= 1.5 - 1e-9, "{sp_back} {req_back}");
    let ev = link.drain_events();
    assert_eq!(count_events(&ev, |e| *e == LinkEvent::AutopilotBack), 1);
}

#[test]
fn the_take_off_is_never_a_session_on_the_ground_and_ends_only_up_and_at_rest() {
    // GIVEN opted in and armed in OFFBOARD on the ground
    let mut link = Offboard::new(&cfg(true, true));
    let mut s = Script::new();
    s.run(&mut link, 2.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run(&mut link, 1.0);
    s.armed = true;
    // THEN from the poll that engages, the phase is the take-off, never flying plans
    let mut phases = Vec::new();
    for _ in 0..100 {
        s.run(&mut link, DT);
        phases.push(link.phase());
    }
    assert!(phases.contains(&Phase::TakingOff), "{phases:?}");
    assert!(!phases.contains(&Phase::Active), "{phases:?}");
    // WHEN it is up but still drifting at 0.21 m/s (0.15 north, 0.15 west)
    s.position[2] -= 1.0;
    s.landed = false;
    s.velocity = [0.15, -0.15, 0.0];
    s.run(&mut link, 1.0);
    // THEN the take-off is not done; at 0.14 m/s it is
    assert_eq!(link.phase(), Phase::TakingOff);
    s.velocity = [0.1, -0.1, 0.0];
    s.run_until(&mut link, 0.5, |l| l.phase() == Phase::Active)
        .expect("never Active");
}
