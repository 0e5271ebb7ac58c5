//! MAVLink glue (pure): our messages built field by field, framed as MAVLink 2, and datagrams
//! read back into messages. No socket here; the transport is [`super::udp`].
//!
//! Every message is built with all its fields written out: rust-mavlink's `Default` values
//! mean "armed", "ignore x" or a global frame, so a forgotten field would be a silent hazard.

use super::frames::{autopilot_yaw_rad, Target};
use super::Setpoint;
pub use mavlink::dialects::common::MavMessage;
use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavFrame, MavModeFlag, MavResult, MavSeverity, MavState, MavType,
    PositionTargetTypemask, ATTITUDE_DATA, COMMAND_ACK_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA,
    LOCAL_POSITION_NED_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA, STATUSTEXT_DATA,
};
pub use mavlink::MavHeader;
use std::f64::consts::FRAC_PI_4;

/// Our component id: MAV_COMP_ID_ONBOARD_COMPUTER.
pub const COMPANION_COMPONENT_ID: u8 = 191;
/// The autopilot's component id (MAV_COMP_ID_AUTOPILOT1).
pub const AUTOPILOT_COMPONENT_ID: u8 = 1;
/// SET_POSITION_TARGET_LOCAL_NED type_mask with `link.yaw_rate_feedforward`: no bit set, so
/// position (bits 0–2), velocity (3–5), acceleration (6–8), yaw (10) and yaw rate (11) are
/// all used; bit 9 (FORCE_SET) is clear, so the acceleration is an acceleration, not a force.
/// PX4 feeds the yaw rate forward in its attitude controller.
pub const TYPE_MASK_POS_VEL_ACC_YAW_RATE: u16 = 0;
/// The same without the yaw rate: only bit 11 (0x800, YAW_RATE_IGNORE) set.
pub const TYPE_MASK_POS_VEL_ACC_YAW: u16 = 2048;
/// PX4's main mode number of OFFBOARD, in bits 16–23 of HEARTBEAT.custom_mode.
pub const PX4_MAIN_MODE_OFFBOARD: u8 = 6;
/// PX4's AUTO main mode.
pub const PX4_MAIN_MODE_AUTO: u8 = 4;
/// PX4's LOITER (hold) sub mode of AUTO, in bits 24–31 of HEARTBEAT.custom_mode.
pub const PX4_SUB_MODE_AUTO_LOITER: u8 = 3;
/// PX4's POSCTL main mode.
pub const PX4_MAIN_MODE_POSCTL: u8 = 3;
/// MAVLink protocol version field of HEARTBEAT.
const MAVLINK_VERSION: u8 = 3;

/// PX4's main mode from HEARTBEAT.custom_mode: (m >> 16) & 0xFF.
pub fn px4_main_mode(custom_mode: u32) -> u8 {
    ((custom_mode >> 16) & 0xFF) as u8
}

/// PX4's custom_mode for a main and sub mode.
pub fn px4_custom_mode(main: u8, sub: u8) -> u32 {
    (u32::from(main) << 16) | (u32::from(sub) << 24)
}

/// Frames messages as MAVLink 2 from one system/component, counting the sequence.
#[derive(Debug, Clone)]
pub struct Framer {
    system_id: u8,
    component_id: u8,
    sequence: u8,
}

impl Framer {
    /// A framer sending as `system_id`/`component_id`, sequence from 0.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self {
            system_id,
            component_id,
            sequence: 0,
        }
    }

    /// One MAVLink 2 frame (unsigned).
    pub fn frame(&mut self, msg: &MavMessage) -> Vec<u8> {
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let mut out = Vec::with_capacity(64);
        // Writing into a Vec cannot fail.
        let _ = mavlink::write_v2_msg(&mut out, header, msg);
        out
    }
}

/// Every CRC-valid MAVLink 1 or 2 message of one datagram, in order. Garbage, truncated
/// frames and unknown message ids are skipped; it never panics and stops by itself (each
/// decode consumes at least one byte).
pub fn decode_datagram(bytes: &[u8]) -> Vec<(MavHeader, MavMessage)> {
    let mut reader = mavlink::MavlinkReader::new(bytes);
    let mut out = Vec::new();
    for _ in 0..=bytes.len() {
        match reader.read_any_message::<MavMessage>() {
            Ok(m) => out.push(m),
            Err(mavlink::error::MessageReadError::Parse(_)) => continue,
            Err(_) => break,
        }
    }
    out
}

/// The companion's HEARTBEAT: an onboard controller, not an autopilot, active.
pub fn companion_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: MAVLINK_VERSION,
    })
}

/// SET_POSITION_TARGET_LOCAL_NED for a setpoint (configuration frame, NED): position,
/// velocity, acceleration, the autopilot's yaw ψ + factor·α and, with `yaw_rate`, its rate
/// dψ/dt + factor·dα/dt (`link.yaw_rate_feedforward`; without, the rate is marked ignored).
pub fn position_target(
    sp: &Setpoint,
    yaw_offset_factor: f64,
    time_boot_ms: u32,
    target: Target,
    yaw_rate: bool,
) -> MavMessage {
    let f = |v: f64| v as f32;
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms,
        x: f(sp.p_ned_m[0]),
        y: f(sp.p_ned_m[1]),
        z: f(sp.p_ned_m[2]),
        vx: f(sp.v_ned_mps[0]),
        vy: f(sp.v_ned_mps[1]),
        vz: f(sp.v_ned_mps[2]),
        afx: f(sp.a_ned_mps2[0]),
        afy: f(sp.a_ned_mps2[1]),
        afz: f(sp.a_ned_mps2[2]),
        yaw: f(autopilot_yaw_rad(
            sp.yaw_rad,
            sp.joint_rad,
            yaw_offset_factor,
        )),
        yaw_rate: if yaw_rate {
            f(sp.yaw_rate_radps + yaw_offset_factor * sp.joint_rate_radps)
        } else {
            0.0
        },
        type_mask: PositionTargetTypemask::from_bits_retain(if yaw_rate {
            TYPE_MASK_POS_VEL_ACC_YAW_RATE
        } else {
            TYPE_MASK_POS_VEL_ACC_YAW
        }),
        target_system: target.system_id,
        target_component: target.component_id,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
    })
}

/// A COMMAND_LONG with all seven parameters given.
pub fn command_long(cmd: MavCmd, params: [f32; 7], target: Target, confirmation: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        param5: params[4],
        param6: params[5],
        param7: params[6],
        command: cmd,
        target_system: target.system_id,
        target_component: target.component_id,
        confirmation,
    })
}

/// MAV_CMD_DO_SET_MODE parameters: custom mode enabled (1), PX4 main mode, sub mode.
pub fn set_mode_params(main: u8, sub: u8) -> [f32; 7] {
    [1.0, f32::from(main), f32::from(sub), 0.0, 0.0, 0.0, 0.0]
}

/// MAV_CMD_COMPONENT_ARM_DISARM parameters (param2 0: no force).
pub fn arm_params(arm: bool) -> [f32; 7] {
    [if arm { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// MAV_CMD_DO_SET_ACTUATOR parameters for joint angle α (rad): param1 = α/(π/4) − 1
/// (*impl*: α 0 → −1, π/4 → 0, π/2 → +1), clamped to [−1, 1]; params 2–6 are sent as 0, not
/// NaN (all six are sent), so only Peripheral actuator 1 may be mapped to the
/// joint servo; param7 (actuator set index) 0.
pub fn joint_actuator_params(alpha_rad: f64) -> [f32; 7] {
    let v = if alpha_rad.is_finite() {
        (alpha_rad / FRAC_PI_4 - 1.0).clamp(-1.0, 1.0)
    } else {
        -1.0
    };
    [v as f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// The joint angle α (rad) of a DO_SET_ACTUATOR param1; None when it is NaN or outside [−1, 1].
pub fn joint_from_actuator(param1: f32) -> Option<f64> {
    (param1.is_finite() && (-1.0..=1.0).contains(&param1))
        .then(|| (f64::from(param1) + 1.0) * FRAC_PI_4)
}

// ---- the autopilot's side (used by the simulated autopilot and the tests) ----

/// A PX4-like autopilot HEARTBEAT.
pub fn autopilot_heartbeat(custom_mode: u32, armed: bool) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: base,
        system_status: if armed {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        },
        mavlink_version: MAVLINK_VERSION,
    })
}

/// LOCAL_POSITION_NED from position and velocity (NED, m and m/s).
pub fn local_position(time_boot_ms: u32, p_ned_m: [f64; 3], v_ned_mps: [f64; 3]) -> MavMessage {
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms,
        x: p_ned_m[0] as f32,
        y: p_ned_m[1] as f32,
        z: p_ned_m[2] as f32,
        vx: v_ned_mps[0] as f32,
        vy: v_ned_mps[1] as f32,
        vz: v_ned_mps[2] as f32,
    })
}

/// ATTITUDE from Euler angles (ZYX, rad) and body rates (rad/s), the autopilot's frame.
pub fn attitude(time_boot_ms: u32, euler_rad: [f64; 3], rates_radps: [f64; 3]) -> MavMessage {
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms,
        roll: euler_rad[0] as f32,
        pitch: euler_rad[1] as f32,
        yaw: euler_rad[2] as f32,
        rollspeed: rates_radps[0] as f32,
        pitchspeed: rates_radps[1] as f32,
        yawspeed: rates_radps[2] as f32,
    })
}

/// COMMAND_ACK.
pub fn command_ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result })
}

/// STATUSTEXT (cut to the field's 50 bytes).
pub fn statustext(severity: MavSeverity, text: &str) -> MavMessage {
    let mut t = text;
    while t.len() > 50 {
        let mut end = 50;
        while !t.is_char_boundary(end) {
            end -= 1;
        }
        t = &t[..end];
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: t.into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn custom_mode_round_trips_px4_main_and_sub_modes() {
        // OFFBOARD: 6 << 16 = 393216 (PX4 px4_custom_mode.h).
        assert_eq!(px4_custom_mode(6, 0), 393_216);
        assert_eq!(px4_main_mode(393_216), PX4_MAIN_MODE_OFFBOARD);
        assert_eq!(px4_main_mode(px4_custom_mode(4, 3)), 4);
    }

    #[test]
    fn actuator_mapping_follows_the_impl() {
        // GIVEN α = 0, π/4, π/2 WHEN mapped THEN −1, 0, +1; beyond the range clamped.
        assert_eq!(joint_actuator_params(0.0)[0], -1.0);
        assert!(joint_actuator_params(FRAC_PI_4)[0].abs() < 1e-7);
        assert_eq!(joint_actuator_params(std::f64::consts::FRAC_PI_2)[0], 1.0);
        assert_eq!(joint_actuator_params(3.0)[0], 1.0);
        assert_eq!(joint_actuator_params(f64::NAN)[0], -1.0);
        assert!((joint_from_actuator(0.0).unwrap() - FRAC_PI_4).abs() < 1e-12);
        assert_eq!(joint_from_actuator(f32::NAN), None);
        assert_eq!(joint_from_actuator(1.5), None);
    }

    #[test]
    fn the_setpoint_carries_the_autopilots_yaw_and_its_rate() {
        let sp = Setpoint {
            yaw_rad: 0.3,
            joint_rad: 0.8,
            yaw_rate_radps: 1.0,
            joint_rate_radps: 0.4,
            ..Setpoint::default()
        };
        let t = Target {
            system_id: 1,
            component_id: 1,
        };
        let msg = |rate| match position_target(&sp, 0.5, 7, t, rate) {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) => m,
            _ => panic!(),
        };
        // ψ + 0.5 α and dψ/dt + 0.5 dα/dt, and a mask that uses both.
        let m = msg(true);
        assert!((f64::from(m.yaw) - 0.7).abs() < 1e-6, "{}", m.yaw);
        assert!((f64::from(m.yaw_rate) - 1.2).abs() < 1e-6, "{}", m.yaw_rate);
        assert_eq!(m.type_mask.bits(), 0);
        // Without: the same yaw, the rate marked ignored.
        let m = msg(false);
        assert!((f64::from(m.yaw) - 0.7).abs() < 1e-6, "{}", m.yaw);
        assert_eq!((m.yaw_rate, m.type_mask.bits()), (0.0, 2048));
    }

    #[test]
    fn a_framed_heartbeat_decodes_back_with_our_ids() {
        let mut f = Framer::new(1, COMPANION_COMPONENT_ID);
        let mut bytes = f.frame(&companion_heartbeat());
        bytes.extend(f.frame(&companion_heartbeat()));
        let got = decode_datagram(&bytes);
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].0.component_id, 191);
        assert_eq!((got[0].0.sequence, got[1].0.sequence), (0, 1));
        assert_eq!(got[0].1, companion_heartbeat());
    }

    #[test]
    fn statustext_is_cut_at_a_char_boundary() {
        let long = "é".repeat(40);
        let MavMessage::STATUSTEXT(s) = statustext(MavSeverity::MAV_SEVERITY_INFO, &long) else {
            panic!()
        };
        assert_eq!(s.text.to_str().unwrap().len(), 50);
    }
}
