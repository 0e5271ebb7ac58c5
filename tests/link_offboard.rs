//! The offboard state machine on a fake clock (DESIGN.md §9): setpoints stream before
//! OFFBOARD is requested, DO_SET_MODE and ARM are retried until HEARTBEAT confirms, stale
//! telemetry and leaving OFFBOARD hold the last position; and every message we send decoded
//! back with its fields checked.

use mavlink::dialects::common::{MavCmd, MavFrame, MavMessage, MavModeFlag, MavType};
use morphoplan::config::Config;
use morphoplan::link::codec::{self, Framer, MavHeader};
use morphoplan::link::{HoldReason, LinkEvent, Offboard, Phase, Setpoint};

const DT: f64 = 0.01;

/// A scripted autopilot: its mode, whether it sends telemetry, and what it has seen.
struct Script {
    main_mode: u8,
    armed: bool,
    telemetry: bool,
    sent: Vec<(f64, MavMessage)>,
}

fn ap_header() -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    }
}

impl Script {
    fn new() -> Self {
        Self {
            main_mode: codec::PX4_MAIN_MODE_POSCTL,
            armed: false,
            telemetry: true,
            sent: Vec::new(),
        }
    }

    /// Runs the link from `t0` for `secs` on the fake clock.
    fn run(&mut self, link: &mut Offboard, t0: f64, secs: f64) -> f64 {
        let steps = (secs / DT).round() as usize;
        let mut t = t0;
        for _ in 0..steps {
            let k = (t / DT).round() as i64;
            if k % 50 == 0 {
                let hb = codec::autopilot_heartbeat(
                    codec::px4_custom_mode(self.main_mode, 0),
                    self.armed,
                );
                link.handle(&ap_header(), &hb, t);
            }
            if self.telemetry && k % 3 == 0 {
                let lp = codec::local_position(0, [1.0, 2.0, -1.5], [0.0; 3]);
                link.handle(&ap_header(), &lp, t);
                link.handle(
                    &ap_header(),
                    &codec::attitude(0, [0.0, 0.0, 0.2], [0.0; 3]),
                    t,
                );
            }
            for m in link.poll(t) {
                self.sent.push((t, m));
            }
            t += DT;
        }
        t
    }

    fn times(&self, pred: impl Fn(&MavMessage) -> bool) -> Vec<f64> {
        self.sent
            .iter()
            .filter(|(_, m)| pred(m))
            .map(|(t, _)| *t)
            .collect()
    }
}

fn is_cmd(m: &MavMessage, cmd: MavCmd) -> bool {
    matches!(m, MavMessage::COMMAND_LONG(c) if c.command == cmd)
}

fn is_setpoint(m: &MavMessage) -> bool {
    matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_))
}

fn cfg() -> Config {
    Config::default()
}

/// Runs until OFFBOARD is requested, confirms it, then arms: Active at the returned time.
fn to_active(s: &mut Script, link: &mut Offboard) -> f64 {
    let t = s.run(link, 0.0, 2.5);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let t = s.run(link, t, 1.2);
    s.armed = true;
    let t = s.run(link, t, 1.2);
    assert_eq!(link.phase(), Phase::Active);
    t
}

#[test]
fn setpoints_stream_for_the_warmup_before_offboard_is_requested() {
    // GIVEN an autopilot in POSCTL sending telemetry WHEN the link runs 3 s THEN setpoints
    // stream from the first telemetry, and DO_SET_MODE comes only after > 1 s of them at
    // > 2 Hz; ARM does not come before OFFBOARD is confirmed.
    let mut link = Offboard::new(&cfg());
    let mut s = Script::new();
    s.run(&mut link, 0.0, 3.0);
    let sps = s.times(is_setpoint);
    let modes = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE));
    assert!(!sps.is_empty() && !modes.is_empty(), "{sps:?} {modes:?}");
    let first_mode = modes[0];
    assert!(first_mode - sps[0] > 1.0, "{} {}", sps[0], first_mode);
    let in_last_second = sps
        .iter()
        .filter(|&&t| t > first_mode - 1.0 && t <= first_mode)
        .count();
    assert!(
        in_last_second > 20,
        "{in_last_second} setpoints in the second before DO_SET_MODE"
    );
    assert!(s
        .times(|m| is_cmd(m, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM))
        .is_empty());
    // The stream holds the position first seen, at rest.
    let Some((_, MavMessage::SET_POSITION_TARGET_LOCAL_NED(p))) =
        s.sent.iter().find(|(_, m)| is_setpoint(m))
    else {
        panic!()
    };
    assert_eq!((p.x, p.y, p.z, p.vx), (1.0, 2.0, -1.5, 0.0));
    // Heartbeat at 1 Hz from the start, before any autopilot was heard.
    let hbs = s.times(|m| matches!(m, MavMessage::HEARTBEAT(_)));
    assert_eq!(hbs.len(), 3, "{hbs:?}");
    assert_eq!(hbs[0], 0.0);
}

#[test]
fn no_stream_and_no_request_without_an_autopilot() {
    let mut link = Offboard::new(&cfg());
    let mut out = Vec::new();
    for k in 0..500 {
        out.extend(link.poll(k as f64 * DT));
    }
    assert!(out.iter().all(|m| matches!(m, MavMessage::HEARTBEAT(_))));
    assert_eq!(out.len(), 5);
    assert_eq!(link.phase(), Phase::WaitingForAutopilot);
}

#[test]
fn set_mode_and_arm_are_retried_until_heartbeat_confirms() {
    let c = cfg();
    let mut link = Offboard::new(&c);
    let mut s = Script::new();
    // The autopilot ignores DO_SET_MODE for 3 s of requests.
    let t = s.run(&mut link, 0.0, 1.5 + 3.0);
    let modes: Vec<u8> = s
        .sent
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_DO_SET_MODE => {
                Some(c.confirmation)
            }
            _ => None,
        })
        .collect();
    // Every 0.5 s from 1.5 s: 6 tries, confirmation counting 0, 1, 2, ...
    assert_eq!(modes, vec![0, 1, 2, 3, 4, 5]);
    assert_eq!(link.phase(), Phase::RequestingOffboard);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    let n_modes = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE)).len();
    let t = s.run(&mut link, t, 2.0);
    assert_eq!(link.phase(), Phase::Arming);
    let after = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE)).len();
    assert!(
        after - n_modes <= 1,
        "DO_SET_MODE went on after OFFBOARD was confirmed"
    );
    let arms = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM));
    assert!(arms.len() >= 2, "ARM not retried: {arms:?}");
    s.armed = true;
    let t = s.run(&mut link, t, 1.1);
    assert_eq!(link.phase(), Phase::Active);
    let arms_done = s
        .times(|m| is_cmd(m, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM))
        .len();
    s.run(&mut link, t, 2.0);
    assert_eq!(
        s.times(|m| is_cmd(m, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM))
            .len(),
        arms_done
    );
    let ev = link.drain_events();
    assert!(ev.contains(&LinkEvent::OffboardConfirmed) && ev.contains(&LinkEvent::Armed));
}

fn moving(n: f64) -> Setpoint {
    Setpoint {
        p_ned_m: [n, 2.0, -1.5],
        v_ned_mps: [0.3, 0.0, 0.0],
        a_ned_mps2: [0.1, 0.0, 0.0],
        yaw_rad: 0.2,
        joint_rad: 0.0,
    }
}

fn last_setpoint(s: &Script) -> mavlink::dialects::common::SET_POSITION_TARGET_LOCAL_NED_DATA {
    s.sent
        .iter()
        .rev()
        .find_map(|(_, m)| match m {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => Some(p.clone()),
            _ => None,
        })
        .expect("a setpoint")
}

#[test]
fn stale_telemetry_holds_the_last_position_setpoint_and_resumes_when_fresh() {
    let mut link = Offboard::new(&cfg());
    let mut s = Script::new();
    let t = to_active(&mut s, &mut link);
    link.set_setpoint(moving(1.4));
    let t = s.run(&mut link, t, 0.2);
    assert_eq!(last_setpoint(&s).x, 1.4);
    assert!(link.accepting_plans());
    // Telemetry stops: after telemetry_timeout_s (0.5 s) the link holds.
    s.telemetry = false;
    let t = s.run(&mut link, t, 0.45);
    assert_eq!(link.phase(), Phase::Active);
    let t = s.run(&mut link, t, 0.2);
    assert_eq!(link.phase(), Phase::Hold(HoldReason::StaleTelemetry));
    assert!(!link.accepting_plans() && link.vehicle_state(t).is_none());
    link.set_setpoint(moving(5.0)); // a new plan: not flown while holding
    let t = s.run(&mut link, t, 0.5);
    let p = last_setpoint(&s);
    assert_eq!((p.x, p.vx, p.afx), (1.4, 0.0, 0.0));
    assert!(link
        .drain_events()
        .contains(&LinkEvent::Holding(HoldReason::StaleTelemetry)));
    s.telemetry = true;
    s.run(&mut link, t, 0.2);
    assert_eq!(link.phase(), Phase::Active);
    assert_eq!(last_setpoint(&s).x, 5.0);
}

#[test]
fn leaving_offboard_holds_for_good_and_never_asks_again() {
    let mut link = Offboard::new(&cfg());
    let mut s = Script::new();
    let t = to_active(&mut s, &mut link);
    link.set_setpoint(moving(1.7));
    let t = s.run(&mut link, t, 0.3);
    let modes = s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE)).len();
    s.main_mode = codec::PX4_MAIN_MODE_POSCTL; // the pilot took over
    s.run(&mut link, t, 5.0);
    assert_eq!(link.phase(), Phase::Hold(HoldReason::LeftOffboard));
    assert_eq!(
        s.times(|m| is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE)).len(),
        modes
    );
    let p = last_setpoint(&s);
    assert_eq!((p.x, p.vx), (1.7, 0.0));
}

#[test]
fn every_message_we_send_decodes_back_with_its_fields() {
    let c = cfg();
    let mut link = Offboard::new(&c);
    let mut s = Script::new();
    let t = to_active(&mut s, &mut link);
    let sp = Setpoint {
        p_ned_m: [1.0, -2.0, -1.2],
        v_ned_mps: [0.2, 0.1, -0.05],
        a_ned_mps2: [0.3, -0.2, 0.1],
        yaw_rad: 0.4,
        joint_rad: 1.2,
    };
    link.set_setpoint(sp);
    s.run(&mut link, t, 0.5);
    let mut framer = Framer::new(1, codec::COMPANION_COMPONENT_ID);
    let mut bytes = Vec::new();
    for (_, m) in &s.sent {
        bytes.extend(framer.frame(m));
    }
    let back = codec::decode_datagram(&bytes);
    assert_eq!(back.len(), s.sent.len());
    let (mut hb, mut spn, mut act, mut mode, mut arm) = (0, 0, 0, 0, 0);
    for ((h, m), (_, orig)) in back.iter().zip(&s.sent) {
        assert_eq!(m, orig);
        assert_eq!((h.system_id, h.component_id), (1, 191));
        match m {
            MavMessage::HEARTBEAT(b) => {
                hb += 1;
                assert_eq!(b.mavtype, MavType::MAV_TYPE_ONBOARD_CONTROLLER);
                assert!(!b
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => {
                spn += 1;
                assert_eq!(p.type_mask.bits(), 2048);
                assert_eq!(p.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
                assert_eq!((p.target_system, p.target_component), (1, 1));
            }
            MavMessage::COMMAND_LONG(c) => {
                assert_eq!((c.target_system, c.target_component), (1, 1));
                let params = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                assert!(params.iter().all(|v| v.is_finite()), "{c:?}");
                assert_eq!(c.param7, 0.0);
                match c.command {
                    MavCmd::MAV_CMD_DO_SET_ACTUATOR => {
                        act += 1;
                        assert!((-1.0..=1.0).contains(&c.param1));
                        assert_eq!(params[1..6], [0.0; 5]);
                    }
                    MavCmd::MAV_CMD_DO_SET_MODE => {
                        mode += 1;
                        assert_eq!((c.param1, c.param2, c.param3), (1.0, 6.0, 0.0));
                    }
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                        arm += 1;
                        assert_eq!((c.param1, c.param2), (1.0, 0.0));
                    }
                    other => panic!("unexpected command {other:?}"),
                }
            }
            other => panic!("unexpected message {other:?}"),
        }
    }
    assert!(hb >= 4 && spn > 100 && act > 30 && mode >= 1 && arm >= 1);
    // The active setpoint: position, velocity, acceleration, and yaw ψ + α/2.
    let p = last_setpoint(&s);
    assert_eq!([p.x, p.y, p.z], [1.0, -2.0, -1.2]);
    assert_eq!([p.vx, p.vy, p.vz], [0.2, 0.1, -0.05]);
    assert_eq!([p.afx, p.afy, p.afz], [0.3, -0.2, 0.1]);
    assert!((p.yaw - (0.4 + 0.5 * 1.2)).abs() < 1e-6, "{}", p.yaw);
    let Some((_, MavMessage::COMMAND_LONG(a))) = s
        .sent
        .iter()
        .rev()
        .find(|(_, m)| is_cmd(m, MavCmd::MAV_CMD_DO_SET_ACTUATOR))
    else {
        panic!()
    };
    // α 1.2 → 1.2/(π/4) − 1 = 0.5279.
    assert!((a.param1 - (1.2 / std::f32::consts::FRAC_PI_4 - 1.0)).abs() < 1e-6);
}

#[test]
fn messages_from_other_systems_are_ignored() {
    let mut link = Offboard::new(&cfg());
    let mut s = Script::new();
    s.run(&mut link, 0.0, 0.2);
    let other = MavHeader {
        system_id: 7,
        component_id: 1,
        sequence: 0,
    };
    let hb = codec::autopilot_heartbeat(codec::px4_custom_mode(6, 0), true);
    link.handle(&other, &hb, 0.3);
    assert_eq!(link.autopilot_mode().map(|m| m.armed), Some(false));
    assert_eq!(link.target().map(|t| t.system_id), Some(1));
}
