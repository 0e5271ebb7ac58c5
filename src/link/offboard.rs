//! The offboard link to PX4 as a sans-IO state machine (DESIGN.md §9). Inputs: received
//! MAVLink messages, the current time (an argument: no clock is read) and the latest setpoint;
//! output: the messages to send. The transport ([`super::udp`]) only moves bytes.
//!
//! Sequence: wait for the autopilot's HEARTBEAT and a LOCAL_POSITION_NED; stream
//! SET_POSITION_TARGET_LOCAL_NED (holding the position first seen) for `offboard_warmup_s`;
//! request OFFBOARD (DO_SET_MODE 1, 6, 0) until HEARTBEAT shows main mode 6; arm
//! (COMPONENT_ARM_DISARM 1) until HEARTBEAT shows armed; then stream the planner's setpoints.
//! Safety: stale telemetry (no LOCAL_POSITION_NED for `telemetry_timeout_s`) holds the last
//! position setpoint until it is fresh again; leaving OFFBOARD or disarming (the pilot took
//! over) holds for good: the link never asks for OFFBOARD again by itself.
//! A 1 Hz HEARTBEAT (onboard controller, component 191) and DO_SET_ACTUATOR for the joint
//! run throughout.

use super::codec::{self, MavHeader, MavMessage, PX4_MAIN_MODE_OFFBOARD};
use super::frames::Target;
use super::telemetry::{JointModel, Telemetry};
use super::Setpoint;
use crate::config::Config;
use crate::model::{ix, State};
use mavlink::dialects::common::{MavAutopilot, MavCmd, MavModeFlag, MavResult, MavType};

/// Where the link is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// No autopilot HEARTBEAT or no fresh LOCAL_POSITION_NED yet.
    WaitingForAutopilot,
    /// Streaming the hold setpoint before asking for OFFBOARD.
    Streaming,
    /// DO_SET_MODE sent, waiting for HEARTBEAT to show OFFBOARD.
    RequestingOffboard,
    /// In OFFBOARD, arming.
    Arming,
    /// In OFFBOARD and armed: the planner's setpoints go out.
    Active,
    /// Holding the last position setpoint; new plans are not sent.
    Hold(HoldReason),
}

/// Why the link holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldReason {
    /// No LOCAL_POSITION_NED for `telemetry_timeout_s` (resumes when fresh again).
    StaleTelemetry,
    /// The autopilot left OFFBOARD (final: the pilot or a failsafe took over).
    LeftOffboard,
    /// The autopilot disarmed (final).
    Disarmed,
}

/// What happened, for the status line and logs.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEvent {
    AutopilotFound { system_id: u8, component_id: u8 },
    Streaming,
    OffboardRequested { attempt: u32 },
    ArmRequested { attempt: u32 },
    CommandAck { command: MavCmd, result: MavResult },
    OffboardConfirmed,
    Armed,
    Holding(HoldReason),
    Resumed,
    StatusText(String),
}

/// Timing of the link, from `[link]` and the vehicle's frame factor.
#[derive(Debug, Clone, Copy)]
struct Timing {
    setpoint_period_s: f64,
    actuator_period_s: f64,
    warmup_s: f64,
    retry_s: f64,
    timeout_s: f64,
    yaw_offset_factor: f64,
}

/// A periodic send: next due time.
#[derive(Debug, Clone, Copy)]
struct Every {
    next_s: f64,
}

impl Every {
    /// Due at `t_s`? Advances by `period`, without bursts after a gap.
    fn due(&mut self, t_s: f64, period_s: f64) -> bool {
        if t_s + 1e-9 < self.next_s {
            return false;
        }
        self.next_s += period_s;
        if self.next_s <= t_s {
            self.next_s = t_s + period_s;
        }
        true
    }
}

/// The autopilot as its HEARTBEAT describes it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AutopilotMode {
    pub main_mode: u8,
    pub armed: bool,
}

/// The offboard state machine.
#[derive(Debug, Clone)]
pub struct Offboard {
    timing: Timing,
    phase: Phase,
    target: Option<Target>,
    mode: Option<AutopilotMode>,
    telemetry: Telemetry,
    latest: Option<Setpoint>,
    hold: Setpoint,
    last_sent: Option<Setpoint>,
    stream_since_s: f64,
    heartbeat: Every,
    setpoints: Every,
    actuator: Every,
    command: Every,
    attempts: u32,
    events: Vec<LinkEvent>,
}

impl Offboard {
    pub fn new(cfg: &Config) -> Self {
        let l = &cfg.link;
        Self {
            timing: Timing {
                setpoint_period_s: 1.0 / l.setpoint_rate_hz,
                actuator_period_s: 1.0 / l.actuator_rate_hz,
                warmup_s: l.offboard_warmup_s,
                retry_s: l.command_retry_s,
                timeout_s: l.telemetry_timeout_s,
                yaw_offset_factor: cfg.vehicle.yaw_offset_factor,
            },
            phase: Phase::WaitingForAutopilot,
            target: None,
            mode: None,
            telemetry: Telemetry::new(JointModel {
                servo_rate_radps: cfg.vehicle.servo_rate_max_radps,
                joint_max_rad: cfg.vehicle.joint_max_rad,
                yaw_offset_factor: cfg.vehicle.yaw_offset_factor,
            }),
            latest: None,
            hold: Setpoint::default(),
            last_sent: None,
            stream_since_s: 0.0,
            heartbeat: Every { next_s: 0.0 },
            setpoints: Every { next_s: 0.0 },
            actuator: Every { next_s: 0.0 },
            command: Every { next_s: 0.0 },
            attempts: 0,
            events: Vec::new(),
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The autopilot, once its HEARTBEAT was heard.
    pub fn target(&self) -> Option<Target> {
        self.target
    }

    /// Mode and armed flag of the last HEARTBEAT.
    pub fn autopilot_mode(&self) -> Option<AutopilotMode> {
        self.mode
    }

    /// Whether new plans are being flown (OFFBOARD, armed, fresh telemetry).
    pub fn accepting_plans(&self) -> bool {
        self.phase == Phase::Active
    }

    /// The vehicle state (configuration frame) when telemetry is fresh.
    pub fn vehicle_state(&mut self, t_s: f64) -> Option<State> {
        if !self.fresh(t_s) {
            return None;
        }
        self.telemetry.state(t_s)
    }

    /// Seconds since the last LOCAL_POSITION_NED.
    pub fn telemetry_age_s(&self, t_s: f64) -> Option<f64> {
        self.telemetry.position_age_s(t_s)
    }

    /// The last setpoint sent.
    pub fn last_sent(&self) -> Option<Setpoint> {
        self.last_sent
    }

    /// Events since the last call.
    pub fn drain_events(&mut self) -> Vec<LinkEvent> {
        std::mem::take(&mut self.events)
    }

    /// The planner's latest setpoint (configuration frame, NED); flown only when Active.
    pub fn set_setpoint(&mut self, sp: Setpoint) {
        if sp
            .p_ned_m
            .iter()
            .chain(&sp.v_ned_mps)
            .chain(&sp.a_ned_mps2)
            .all(|v| v.is_finite())
            && sp.yaw_rad.is_finite()
            && sp.joint_rad.is_finite()
        {
            self.latest = Some(sp);
        }
    }

    fn fresh(&self, t_s: f64) -> bool {
        self.telemetry
            .position_age_s(t_s)
            .is_some_and(|a| a <= self.timing.timeout_s)
    }

    fn is_from_target(&self, h: &MavHeader) -> bool {
        self.target.is_some_and(|t| {
            h.system_id == u32::from(t.system_id) && h.component_id == t.component_id
        })
    }

    /// Takes one received message.
    pub fn handle(&mut self, h: &MavHeader, msg: &MavMessage, t_s: f64) {
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                let is_autopilot = hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                    && hb.mavtype != MavType::MAV_TYPE_GCS
                    && hb.mavtype != MavType::MAV_TYPE_ONBOARD_CONTROLLER;
                if self.target.is_none() && is_autopilot {
                    if let Ok(system_id) = u8::try_from(h.system_id) {
                        let t = Target {
                            system_id,
                            component_id: h.component_id,
                        };
                        self.target = Some(t);
                        self.events.push(LinkEvent::AutopilotFound {
                            system_id,
                            component_id: h.component_id,
                        });
                    }
                }
                if self.is_from_target(h) {
                    self.mode = Some(AutopilotMode {
                        main_mode: codec::px4_main_mode(hb.custom_mode),
                        armed: hb
                            .base_mode
                            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                    });
                }
            }
            _ if !self.is_from_target(h) => {}
            MavMessage::LOCAL_POSITION_NED(m) => self.telemetry.on_local_position(t_s, m),
            MavMessage::ATTITUDE(m) => self.telemetry.on_attitude(t_s, m),
            MavMessage::COMMAND_ACK(a) => self.on_ack(a.command, a.result, t_s),
            MavMessage::STATUSTEXT(s) => {
                let text = String::from_utf8_lossy(&s.text[..]);
                let text = text.trim_end_matches('\0').to_string();
                self.events.push(LinkEvent::StatusText(text));
            }
            _ => {}
        }
    }

    fn on_ack(&mut self, command: MavCmd, result: MavResult, t_s: f64) {
        let ours = matches!(
            (self.phase, command),
            (Phase::RequestingOffboard, MavCmd::MAV_CMD_DO_SET_MODE)
                | (Phase::Arming, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM)
        );
        if !ours && result == MavResult::MAV_RESULT_ACCEPTED {
            return; // DO_SET_ACTUATOR acks and late duplicates
        }
        self.events.push(LinkEvent::CommandAck { command, result });
        if ours && result == MavResult::MAV_RESULT_ACCEPTED {
            // Accepted: give the 1 Hz HEARTBEAT time to confirm before resending.
            self.command.next_s = t_s + self.timing.retry_s.max(1.5);
        }
    }

    /// Phase changes from the autopilot's mode and the telemetry age.
    fn update_phase(&mut self, t_s: f64) {
        let fresh = self.fresh(t_s);
        let mode = self.mode.unwrap_or_default();
        let offboard = self.mode.is_some() && mode.main_mode == PX4_MAIN_MODE_OFFBOARD;
        let next = match self.phase {
            Phase::WaitingForAutopilot if fresh && self.target.is_some() => {
                self.hold = self.current_pose_setpoint(t_s);
                self.stream_since_s = t_s;
                self.events.push(LinkEvent::Streaming);
                Phase::Streaming
            }
            Phase::Streaming | Phase::RequestingOffboard if !fresh => Phase::WaitingForAutopilot,
            Phase::Streaming if t_s - self.stream_since_s >= self.timing.warmup_s => {
                self.attempts = 0;
                self.command.next_s = t_s;
                Phase::RequestingOffboard
            }
            Phase::RequestingOffboard if offboard => {
                self.events.push(LinkEvent::OffboardConfirmed);
                self.attempts = 0;
                self.command.next_s = t_s;
                Phase::Arming
            }
            Phase::Arming | Phase::Active if self.mode.is_some() && !offboard => {
                self.hold(HoldReason::LeftOffboard)
            }
            Phase::Arming if mode.armed && fresh => {
                self.events.push(LinkEvent::Armed);
                Phase::Active
            }
            Phase::Active if !mode.armed => self.hold(HoldReason::Disarmed),
            Phase::Arming | Phase::Active if !fresh => self.hold(HoldReason::StaleTelemetry),
            Phase::Hold(HoldReason::StaleTelemetry) if self.mode.is_some() && !offboard => {
                Phase::Hold(HoldReason::LeftOffboard)
            }
            Phase::Hold(HoldReason::StaleTelemetry) if fresh && mode.armed => {
                self.events.push(LinkEvent::Resumed);
                Phase::Active
            }
            p => p,
        };
        if let Phase::Hold(r) = next {
            if self.phase != next {
                self.events.push(LinkEvent::Holding(r));
            }
        }
        self.phase = next;
    }

    /// Enters a hold: the last position setpoint sent, at rest.
    fn hold(&mut self, reason: HoldReason) -> Phase {
        if let Some(s) = self.last_sent {
            self.hold = Setpoint {
                v_ned_mps: [0.0; 3],
                a_ned_mps2: [0.0; 3],
                ..s
            };
        }
        Phase::Hold(reason)
    }

    /// A setpoint at the vehicle's current position, yaw and joint angle, at rest.
    fn current_pose_setpoint(&mut self, t_s: f64) -> Setpoint {
        let alpha = self.telemetry.joint_rad(t_s);
        let p = self.telemetry.position_ned_m().unwrap_or([0.0; 3]);
        let yaw = self.telemetry.state(t_s).map_or(0.0, |x| x[ix::YAW]);
        Setpoint {
            p_ned_m: p,
            v_ned_mps: [0.0; 3],
            a_ned_mps2: [0.0; 3],
            yaw_rad: yaw,
            joint_rad: alpha,
        }
    }

    /// What the link sends at `t_s`.
    pub fn poll(&mut self, t_s: f64) -> Vec<MavMessage> {
        self.update_phase(t_s);
        let mut out = Vec::new();
        if self.heartbeat.due(t_s, 1.0) {
            out.push(codec::companion_heartbeat());
        }
        let Some(target) = self.target else {
            return out;
        };
        if self.phase == Phase::WaitingForAutopilot {
            return out;
        }
        let sp = match (self.phase, self.latest) {
            (Phase::Active, Some(s)) => s,
            _ => self.hold,
        };
        if self.setpoints.due(t_s, self.timing.setpoint_period_s) {
            let ms = (t_s * 1000.0).max(0.0) as u64 as u32;
            let f = self.timing.yaw_offset_factor;
            out.push(codec::position_target(&sp, f, ms, target));
            self.last_sent = Some(sp);
        }
        if self.actuator.due(t_s, self.timing.actuator_period_s) {
            let p = codec::joint_actuator_params(sp.joint_rad);
            out.push(codec::command_long(
                MavCmd::MAV_CMD_DO_SET_ACTUATOR,
                p,
                target,
                0,
            ));
            self.telemetry.command_joint(t_s, sp.joint_rad);
        }
        if let Some(m) = self.command_due(t_s, target) {
            out.push(m);
        }
        out
    }

    /// DO_SET_MODE or ARM when one is due; the confirmation field counts the retries.
    fn command_due(&mut self, t_s: f64, target: Target) -> Option<MavMessage> {
        let (cmd, params) = match self.phase {
            Phase::RequestingOffboard => (
                MavCmd::MAV_CMD_DO_SET_MODE,
                codec::set_mode_params(PX4_MAIN_MODE_OFFBOARD, 0),
            ),
            Phase::Arming => (
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                codec::arm_params(true),
            ),
            _ => return None,
        };
        if !self.command.due(t_s, self.timing.retry_s) {
            return None;
        }
        self.attempts += 1;
        let attempt = self.attempts;
        self.events.push(if cmd == MavCmd::MAV_CMD_DO_SET_MODE {
            LinkEvent::OffboardRequested { attempt }
        } else {
            LinkEvent::ArmRequested { attempt }
        });
        let confirmation = (attempt - 1).min(255) as u8;
        Some(codec::command_long(cmd, params, target, confirmation))
    }

    /// On shutdown: ask the autopilot to hold (AUTO.LOITER) rather than wait for its
    /// offboard-loss failsafe. Empty before an autopilot was heard.
    pub fn release(&mut self) -> Vec<MavMessage> {
        let Some(target) = self.target else {
            return Vec::new();
        };
        let p = codec::set_mode_params(codec::PX4_MAIN_MODE_AUTO, codec::PX4_SUB_MODE_AUTO_LOITER);
        vec![codec::command_long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            p,
            target,
            0,
        )]
    }
}
