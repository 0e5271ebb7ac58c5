//! The companion loop and the simulated autopilot over loopback UDP (ephemeral ports), in
//! lock step on simulated time: the link reaches OFFBOARD, arms, and the vehicle flies
//! towards the planner's setpoints; the simulated autopilot refuses OFFBOARD without a
//! setpoint stream, as PX4 does. Bounded: each run stops at its scenario's duration.

use mavlink::dialects::common::{MavCmd, MavMessage, MavResult};
use morphoplan::config::Config;
use morphoplan::daemon::sitl;
use morphoplan::link::codec::{self, MavHeader};
use morphoplan::link::frames::Target;
use morphoplan::link::Setpoint;
use morphoplan::model::{hover_state, ix};
use morphoplan::mpc::WallClock;
use morphoplan::sim::autopilot::SimAutopilot;
use morphoplan::sim::World;
use std::path::Path;

fn short_open_field() -> World {
    let text = "name = \"short_open_field\"\ndescription = \"t\"\nduration_s = 9.0\n\
        [start]\nposition_m = [0.0, 0.0]\naltitude_m = 1.2\nyaw_rad = 0.0\n\
        [goal]\nposition_m = [1.0, 0.0]\naltitude_m = 1.2\ntolerance_m = 0.2\n\
        [reference]\nwaypoints_m = [[0.0, 0.0, 1.2], [1.0, 0.0, 1.2]]\n";
    World::from_toml_str(text, Path::new("short_open_field.toml")).unwrap()
}

#[test]
fn companion_and_simulated_autopilot_reach_offboard_arm_and_fly_to_the_goal() {
    let cfg = Config::default();
    let mut cycles = 0;
    let mut first_cycle_north = None;
    let res = sitl::run(&short_open_field(), &cfg, &WallClock::new(), &mut |c, _| {
        cycles += 1;
        let _ = first_cycle_north.get_or_insert(c.state[ix::PN]);
    })
    .unwrap();
    let l = &res.link;
    eprintln!("{l:?}\n{:?}", res.metrics);
    let off = l.offboard_at_s.expect("never in OFFBOARD");
    let armed = l.armed_at_s.expect("never armed");
    // Setpoints stream for offboard_warmup_s (1.5 s) first; arming follows OFFBOARD.
    assert!(off >= 1.5 && armed >= off, "{off} {armed}");
    // Plans are flown once armed, and the 1 m flight to the goal takes longer than a second.
    let active = l.active_at_s.expect("never flew plans");
    let t_goal = res.metrics.time_to_goal_s.expect("never reached the goal");
    assert!(
        armed <= active && active + 1.0 < t_goal,
        "{l:?}, goal at {t_goal} s"
    );
    assert_eq!(l.setpoints_rejected, 0);
    // 30 Hz stream, measured at the autopilot over the run.
    assert!(
        (25.0..=31.0).contains(&l.setpoint_rate_hz),
        "{}",
        l.setpoint_rate_hz
    );
    assert!(res.metrics.reached_goal, "{:?}", res.metrics);
    // One planner cycle per 0.1 s of the flight, each seen by the observer.
    let t = res.metrics.time_to_goal_s.unwrap();
    assert!(
        cycles > 20 && (cycles as f64 - t / 0.1).abs() <= 1.5,
        "{cycles} cycles in {t} s"
    );
    assert_eq!(res.metrics.planner.cycles, cycles);
    // Every setpoint came in a datagram of its own; the autopilot sent at least its 1 Hz
    // HEARTBEAT.
    assert!(l.datagrams_to_autopilot >= l.setpoints_received, "{l:?}");
    assert!(l.datagrams_to_companion as f64 >= t.floor(), "{l:?}");
    assert_eq!(first_cycle_north, Some(0.0));
}

fn header() -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 191,
        sequence: 0,
    }
}

const AP: Target = Target {
    system_id: 1,
    component_id: 1,
};

fn set_mode(ap: &mut SimAutopilot, main: u8) -> MavResult {
    let m = codec::command_long(
        MavCmd::MAV_CMD_DO_SET_MODE,
        codec::set_mode_params(main, 0),
        AP,
        0,
    );
    ap.handle(&header(), &m);
    ap.drain_outbox()
        .into_iter()
        .find_map(|m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_DO_SET_MODE => {
                Some(a.result)
            }
            _ => None,
        })
        .expect("an ack")
}

fn advance(ap: &mut SimAutopilot, secs: f64, sp: Option<&Setpoint>) {
    let n = (secs / ap.plant_dt_s()).round() as usize;
    for k in 0..n {
        if let Some(s) = sp {
            if k % 17 == 0 {
                ap.handle(&header(), &codec::position_target(s, 0.5, 0, AP, false));
            }
        }
        ap.advance();
    }
    ap.drain_outbox();
}

#[test]
fn simulated_autopilot_refuses_offboard_without_a_stream_and_drops_it_when_lost() {
    let cfg = Config::default();
    let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.2], 0.0));
    let sp = Setpoint {
        p_ned_m: [0.5, 0.0, -1.2],
        ..Setpoint::default()
    };
    // GIVEN no setpoints WHEN OFFBOARD is asked for THEN denied.
    assert_eq!(set_mode(&mut ap, 6), MavResult::MAV_RESULT_DENIED);
    // GIVEN 0.6 s of setpoints (not yet 1 s) THEN still denied.
    advance(&mut ap, 0.6, Some(&sp));
    assert_eq!(set_mode(&mut ap, 6), MavResult::MAV_RESULT_DENIED);
    advance(&mut ap, 0.6, Some(&sp));
    assert_eq!(set_mode(&mut ap, 6), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(ap.main_mode(), 6);
    // Disarmed, the vehicle stays on its stand.
    advance(&mut ap, 1.0, Some(&sp));
    assert_eq!(ap.state()[ix::PN], 0.0);
    let arm = codec::command_long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        codec::arm_params(true),
        AP,
        0,
    );
    ap.handle(&header(), &arm);
    advance(&mut ap, 3.0, Some(&sp));
    assert!(ap.armed());
    assert!((ap.state()[ix::PN] - 0.5).abs() < 0.1, "{:?}", ap.state());
    // Setpoints stop: after 1 s the autopilot leaves OFFBOARD for AUTO.LOITER.
    advance(&mut ap, 1.2, None);
    assert_eq!(ap.main_mode(), codec::PX4_MAIN_MODE_AUTO);
}

/// The yaw error after 3 s of OFFBOARD setpoints that turn at 1 rad/s and carry that rate,
/// sent with it or with it marked ignored.
fn yaw_lag_in_a_turn(with_rate: bool) -> f64 {
    let cfg = Config::default();
    let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.2], 0.0));
    let turn = |t: f64| Setpoint {
        p_ned_m: [0.0, 0.0, -1.2],
        yaw_rad: t,
        yaw_rate_radps: 1.0,
        ..Setpoint::default()
    };
    advance(&mut ap, 1.2, Some(&turn(0.0)));
    assert_eq!(set_mode(&mut ap, 6), MavResult::MAV_RESULT_ACCEPTED);
    let arm = codec::command_long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        codec::arm_params(true),
        AP,
        0,
    );
    ap.handle(&header(), &arm);
    let dt = ap.plant_dt_s();
    let steps = (3.0 / dt).round() as usize;
    for k in 0..steps {
        if k % 10 == 0 {
            let sp = turn(k as f64 * dt);
            ap.handle(
                &header(),
                &codec::position_target(&sp, 0.5, 0, AP, with_rate),
            );
        }
        ap.advance();
    }
    assert!(ap.armed() && ap.main_mode() == 6);
    (steps as f64 * dt - ap.state()[ix::YAW]).abs()
}

#[test]
fn a_turning_setpoint_is_followed_with_its_yaw_rate_fed_forward() {
    // GIVEN setpoints whose yaw turns at 1 rad/s THEN with the yaw rate sent the autopilot keeps
    // up (within the 20 ms between setpoints, 0.02 rad), and with it marked ignored it lags by
    // a multiple.
    let (with, without) = (yaw_lag_in_a_turn(true), yaw_lag_in_a_turn(false));
    assert!(with < 0.05, "lag with the rate fed forward: {with} rad");
    assert!(
        without > 3.0 * with && without > 0.1,
        "without: {without} rad, with: {with} rad"
    );
}

#[test]
fn simulated_autopilot_rejects_setpoints_in_another_frame_or_mask() {
    let cfg = Config::default();
    let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.2], 0.0));
    let MavMessage::SET_POSITION_TARGET_LOCAL_NED(good) =
        codec::position_target(&Setpoint::default(), 0.5, 0, AP, true)
    else {
        panic!()
    };
    let mut bad = good.clone();
    // Position only (PX4's 0x0DF8): not what the companion sends.
    bad.type_mask = mavlink::dialects::common::PositionTargetTypemask::from_bits_retain(0x0DF8);
    ap.handle(&header(), &MavMessage::SET_POSITION_TARGET_LOCAL_NED(bad));
    let mut bad = good.clone();
    bad.coordinate_frame = mavlink::dialects::common::MavFrame::MAV_FRAME_BODY_FRD;
    ap.handle(&header(), &MavMessage::SET_POSITION_TARGET_LOCAL_NED(bad));
    ap.handle(&header(), &MavMessage::SET_POSITION_TARGET_LOCAL_NED(good));
    assert_eq!((ap.setpoints_received, ap.setpoints_rejected), (3, 2));
}
