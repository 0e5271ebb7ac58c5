//! A simulated PX4-like autopilot that speaks the same MAVLink as PX4 (pure: messages in,
//! messages out, time advanced by the caller). It runs the project's plant and low-level
//! follower ([`super::plant`], [`super::follower`]) at their rates on the received
//! setpoints, and publishes HEARTBEAT (1 Hz, PX4 custom modes and the armed flag),
//! LOCAL_POSITION_NED (30 Hz), ATTITUDE (50 Hz) and EXTENDED_SYS_STATE (2 Hz, landed or in
//! air), and answers every command with COMMAND_ACK.
//!
//! Like PX4 it refuses OFFBOARD (COMMAND_ACK DENIED and a STATUSTEXT) unless setpoints have
//! been streaming for 1 s without a gap over 0.5 s, and it leaves OFFBOARD for AUTO.LOITER
//! when setpoints stop for 1 s (PX4's COM_OF_LOSS_T default). It starts disarmed in POSCTL,
//! either held at its start pose as on a stand at altitude ([`SimAutopilot::new`], the
//! in-process `sitl`), or on the ground ([`SimAutopilot::on_ground`]): then it sits there
//! until armed and given a setpoint above it, takes off, and the ground stops it. Armed and
//! outside OFFBOARD it holds the position where it was.

use super::follower::Follower;
use super::plant::Plant;
use crate::config::Config;
use crate::link::codec::{self, MavHeader, MavMessage};
use crate::link::frames::to_autopilot;
use crate::link::Setpoint;
use crate::model::{ix, State, VehicleParams};
use mavlink::dialects::common::{
    MavCmd, MavFrame, MavLandedState, MavResult, MavSeverity, MavVtolState, COMMAND_LONG_DATA,
    EXTENDED_SYS_STATE_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA,
};

/// Our MAVLink system id (PX4 SITL's default).
pub const SYSTEM_ID: u8 = 1;
const LOCAL_POSITION_RATE_HZ: f64 = 30.0;
const ATTITUDE_RATE_HZ: f64 = 50.0;
/// Offboard needs setpoints for this long without a gap over [`STREAM_GAP_S`].
const OFFBOARD_STREAM_S: f64 = 1.0;
const STREAM_GAP_S: f64 = 0.5;
/// PX4's COM_OF_LOSS_T default.
const OFFBOARD_LOSS_S: f64 = 1.0;
const EXTENDED_SYS_STATE_RATE_HZ: f64 = 2.0;
/// Within this height of the ground and this slow, the vehicle is landed.
const LANDED_HEIGHT_M: f64 = 0.05;
const LANDED_SPEED_MPS: f64 = 0.2;

/// The simulated autopilot.
pub struct SimAutopilot {
    plant: Plant,
    follower: Follower,
    hover_n: f64,
    yaw_offset_factor: f64,
    t_s: f64,
    plant_dt_s: f64,
    follower_dt_s: f64,
    next_follower_s: f64,
    u_cmd_n: [f64; 4],
    armed: bool,
    custom_mode: u32,
    alpha_cmd_rad: f64,
    /// The last accepted setpoint (configuration frame) and when it arrived.
    setpoint: Option<(f64, Setpoint)>,
    stream_since_s: Option<f64>,
    hold: Setpoint,
    /// The ground's z (NED, m) when the vehicle started on it.
    ground_z_m: Option<f64>,
    next_s: [f64; 4],
    outbox: Vec<MavMessage>,
    /// SET_POSITION_TARGET_LOCAL_NED messages received …
    pub setpoints_received: usize,
    /// … of which rejected (wrong frame, type mask or target, a non-finite value).
    pub setpoints_rejected: usize,
    /// DO_SET_MODE commands received …
    pub mode_requests: usize,
    /// … and ARM/DISARM commands received.
    pub arm_requests: usize,
    /// STATUSTEXTs received (the companion's), with their receive time.
    pub texts: Vec<(f64, String)>,
}

impl SimAutopilot {
    /// A vehicle at `x0` (configuration frame), disarmed, in POSCTL.
    pub fn new(cfg: &Config, x0: State) -> Self {
        let prm = VehicleParams::from(&cfg.vehicle);
        let hover_n = prm.hover_thrust_n();
        Self {
            plant: Plant::new(&prm, &cfg.sim, x0),
            follower: Follower::new(&prm, &cfg.sim),
            hover_n,
            yaw_offset_factor: cfg.vehicle.yaw_offset_factor,
            t_s: 0.0,
            plant_dt_s: 1.0 / cfg.sim.plant_rate_hz,
            follower_dt_s: 1.0 / cfg.sim.follower_rate_hz,
            next_follower_s: 0.0,
            u_cmd_n: [hover_n; 4],
            armed: false,
            custom_mode: codec::px4_custom_mode(codec::PX4_MAIN_MODE_POSCTL, 0),
            alpha_cmd_rad: x0[ix::ALPHA],
            setpoint: None,
            stream_since_s: None,
            hold: Setpoint::at_rest(&x0),
            ground_z_m: None,
            next_s: [0.0; 4],
            outbox: Vec::new(),
            setpoints_received: 0,
            setpoints_rejected: 0,
            mode_requests: 0,
            arm_requests: 0,
            texts: Vec::new(),
        }
    }

    /// A vehicle landed on the ground below `x0`'s position (NED z 0), level, at its yaw.
    pub fn on_ground(cfg: &Config, x0: State) -> Self {
        let mut x = crate::model::hover_state([x0[ix::PN], x0[ix::PE], 0.0], x0[ix::YAW]);
        x[ix::ALPHA] = x0[ix::ALPHA];
        let mut ap = Self::new(cfg, x);
        ap.ground_z_m = Some(0.0);
        ap
    }

    /// On the ground (EXTENDED_SYS_STATE's landed state); a vehicle on a stand never is.
    pub fn landed(&self) -> bool {
        let x = &self.plant.x;
        self.ground_z_m.is_some_and(|g| {
            let speed = (x[ix::VN].powi(2) + x[ix::VE].powi(2) + x[ix::VD].powi(2)).sqrt();
            x[ix::PD] >= g - LANDED_HEIGHT_M && speed < LANDED_SPEED_MPS
        })
    }

    /// The true vehicle state (configuration frame).
    pub fn state(&self) -> &State {
        &self.plant.x
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Whether the vehicle is armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// PX4's main mode (POSCTL, OFFBOARD …), as the HEARTBEAT reports it.
    pub fn main_mode(&self) -> u8 {
        codec::px4_main_mode(self.custom_mode)
    }

    /// The plant's integration step, s.
    pub fn plant_dt_s(&self) -> f64 {
        self.plant_dt_s
    }

    /// Messages to send since the last call.
    pub fn drain_outbox(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outbox)
    }

    /// Takes one received message (at the current simulated time).
    pub fn handle(&mut self, _h: &MavHeader, msg: &MavMessage) {
        match msg {
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) => self.on_setpoint(m),
            MavMessage::COMMAND_LONG(c) if c.target_system == SYSTEM_ID || c.target_system == 0 => {
                match c.command {
                    MavCmd::MAV_CMD_DO_SET_MODE => self.mode_requests += 1,
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.arm_requests += 1,
                    _ => {}
                }
                let r = self.on_command(c);
                self.outbox.push(codec::command_ack(c.command, r));
            }
            MavMessage::STATUSTEXT(t) => {
                let text = t.text.to_str().unwrap_or("?").to_string();
                self.texts.push((self.t_s, text));
            }
            _ => {}
        }
    }

    fn on_setpoint(&mut self, m: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        self.setpoints_received += 1;
        // The yaw rate counts (and must be finite) only when the mask says it is used.
        let rate_given = m.type_mask.bits() == codec::TYPE_MASK_POS_VEL_ACC_YAW_RATE;
        let rate = if rate_given { m.yaw_rate } else { 0.0 };
        let v = [
            m.x, m.y, m.z, m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw, rate,
        ];
        let ok = m.coordinate_frame == MavFrame::MAV_FRAME_LOCAL_NED
            && matches!(
                m.type_mask.bits(),
                codec::TYPE_MASK_POS_VEL_ACC_YAW_RATE | codec::TYPE_MASK_POS_VEL_ACC_YAW
            )
            && (m.target_system == SYSTEM_ID || m.target_system == 0)
            && v.iter().all(|x| x.is_finite());
        if !ok {
            self.setpoints_rejected += 1;
            return;
        }
        let v = v.map(f64::from);
        let sp = Setpoint {
            p_ned_m: [v[0], v[1], v[2]],
            v_ned_mps: [v[3], v[4], v[5]],
            a_ned_mps2: [v[6], v[7], v[8]],
            yaw_rad: v[9] - self.yaw_offset_factor * self.alpha_cmd_rad,
            joint_rad: self.alpha_cmd_rad,
            // The autopilot's yaw rate less the joint's share, at the joint's measured rate;
            // none when marked ignored.
            yaw_rate_radps: if rate_given {
                v[10] - self.yaw_offset_factor * self.plant.x[ix::ALPHA_DOT]
            } else {
                0.0
            },
            joint_rate_radps: self.plant.x[ix::ALPHA_DOT],
        };
        let gap = self
            .setpoint
            .is_none_or(|(t, _)| self.t_s - t > STREAM_GAP_S);
        if gap {
            self.stream_since_s = Some(self.t_s);
        }
        self.setpoint = Some((self.t_s, sp));
    }

    fn on_command(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        match c.command {
            MavCmd::MAV_CMD_DO_SET_MODE => self.on_set_mode(c),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 == 1.0 => {
                self.armed = true;
                self.hold = Setpoint::at_rest(&self.plant.x);
                MavResult::MAV_RESULT_ACCEPTED
            }
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM if c.param1 == 0.0 => {
                self.armed = false;
                MavResult::MAV_RESULT_ACCEPTED
            }
            MavCmd::MAV_CMD_DO_SET_ACTUATOR => match codec::joint_from_actuator(c.param1) {
                Some(a) => {
                    self.alpha_cmd_rad = a;
                    MavResult::MAV_RESULT_ACCEPTED
                }
                None => MavResult::MAV_RESULT_DENIED,
            },
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    fn on_set_mode(&mut self, c: &COMMAND_LONG_DATA) -> MavResult {
        let (main, sub) = (c.param2, c.param3);
        if c.param1 != 1.0 || !(0.0..=255.0).contains(&main) || !(0.0..=255.0).contains(&sub) {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        let (main, sub) = (main as u8, sub as u8);
        match main {
            codec::PX4_MAIN_MODE_OFFBOARD => {
                let streaming = self
                    .setpoint
                    .is_some_and(|(t, _)| self.t_s - t <= STREAM_GAP_S)
                    && self
                        .stream_since_s
                        .is_some_and(|t0| self.t_s - t0 >= OFFBOARD_STREAM_S);
                if !streaming {
                    self.outbox.push(codec::statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Switching to Offboard is currently not available",
                    ));
                    return MavResult::MAV_RESULT_DENIED;
                }
                self.custom_mode = codec::px4_custom_mode(main, 0);
                MavResult::MAV_RESULT_ACCEPTED
            }
            codec::PX4_MAIN_MODE_POSCTL | codec::PX4_MAIN_MODE_AUTO => {
                self.custom_mode = codec::px4_custom_mode(main, sub);
                self.hold = Setpoint::at_rest(&self.plant.x);
                MavResult::MAV_RESULT_ACCEPTED
            }
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        }
    }

    /// Advances one plant step: offboard-loss check, follower at its rate, plant, telemetry.
    pub fn advance(&mut self) {
        let t = self.t_s;
        if self.main_mode() == codec::PX4_MAIN_MODE_OFFBOARD
            && self.setpoint.is_none_or(|(ts, _)| t - ts > OFFBOARD_LOSS_S)
        {
            self.custom_mode =
                codec::px4_custom_mode(codec::PX4_MAIN_MODE_AUTO, codec::PX4_SUB_MODE_AUTO_LOITER);
            self.hold = Setpoint::at_rest(&self.plant.x);
            self.outbox.push(codec::statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Offboard lost: holding (AUTO.LOITER)",
            ));
        }
        if self.armed {
            let sp = match self.setpoint {
                Some((_, s)) if self.main_mode() == codec::PX4_MAIN_MODE_OFFBOARD => s,
                _ => Setpoint {
                    joint_rad: self.alpha_cmd_rad,
                    ..self.hold
                },
            };
            if t + 1e-12 >= self.next_follower_s {
                self.u_cmd_n = self.follower.update(&self.plant.x, &sp, self.follower_dt_s);
                self.next_follower_s += self.follower_dt_s;
            }
            self.plant
                .step(self.u_cmd_n, self.alpha_cmd_rad, [0.0; 2], self.plant_dt_s);
            self.ground_contact();
        } else {
            self.u_cmd_n = [self.hover_n; 4];
            self.next_follower_s = t;
        }
        self.publish(t);
        self.t_s = t + self.plant_dt_s;
    }

    /// The ground stops the vehicle: no sinking into it, and no sliding or tipping on it.
    fn ground_contact(&mut self) {
        let Some(g) = self.ground_z_m else { return };
        let x = &mut self.plant.x;
        if x[ix::PD] < g {
            return;
        }
        x[ix::PD] = g;
        for i in [ix::VN, ix::VE, ix::ROLL, ix::PITCH, ix::P, ix::Q, ix::R] {
            x[i] = 0.0;
        }
        x[ix::VD] = x[ix::VD].min(0.0);
    }

    fn publish(&mut self, t: f64) {
        let ms = (t * 1000.0) as u64 as u32;
        let x = self.plant.x;
        let periods = [
            1.0,
            1.0 / LOCAL_POSITION_RATE_HZ,
            1.0 / ATTITUDE_RATE_HZ,
            1.0 / EXTENDED_SYS_STATE_RATE_HZ,
        ];
        for (k, period) in periods.iter().enumerate() {
            if t + 1e-9 < self.next_s[k] {
                continue;
            }
            self.next_s[k] += period;
            self.outbox.push(match k {
                0 => codec::autopilot_heartbeat(self.custom_mode, self.armed),
                1 => codec::local_position(
                    ms,
                    [x[ix::PN], x[ix::PE], x[ix::PD]],
                    [x[ix::VN], x[ix::VE], x[ix::VD]],
                ),
                3 => self.extended_sys_state(),
                _ => {
                    let (e, w) = to_autopilot(
                        [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]],
                        [x[ix::P], x[ix::Q], x[ix::R]],
                        self.yaw_offset_factor * x[ix::ALPHA],
                    );
                    codec::attitude(ms, e, w)
                }
            });
        }
    }
}

impl SimAutopilot {
    /// EXTENDED_SYS_STATE: landed or in the air (a vehicle on a stand is in the air).
    fn extended_sys_state(&self) -> MavMessage {
        MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: if self.landed() {
                MavLandedState::MAV_LANDED_STATE_ON_GROUND
            } else {
                MavLandedState::MAV_LANDED_STATE_IN_AIR
            },
        })
    }
}
