//! The offboard link to PX4 as a sans-IO state machine. Inputs: received MAVLink messages,
//! the arrival of LiDAR revolutions, the planner's plans, and the current time (an argument:
//! no clock is read); output: the messages to send. The transports only move bytes.
//!
//! Autonomy is opt-in. By default the link never changes the autopilot's mode and never arms:
//! once the autopilot's HEARTBEAT and a fresh position and attitude arrived it streams
//! setpoints that follow the vehicle (position and heading, at rest, joint as commanded), so a
//! pilot who engages OFFBOARD sees no jump. With `link.request_offboard` it asks for OFFBOARD
//! after `offboard_warmup_s` of streaming; with `link.arm` it arms once in OFFBOARD. Each is
//! asked at most `link.command_retries` times, then reported, and never again after the pilot
//! or a failsafe left OFFBOARD or disarmed.
//!
//! In OFFBOARD and armed (a session) plans are flown, but only plans computed from a state
//! measured after the session began or last resumed: re-engaging after a takeover, or resuming
//! after a hold, plans from where the vehicle is. Any stale input — the newest scan
//! (`safety.scan_timeout_s`), position or attitude (`link.telemetry_timeout_s`), the
//! autopilot's HEARTBEAT (`link.heartbeat_timeout_s`) — or a fault of the daemon stops the plan
//! at once and brakes to a hold: the stopping point ahead of the vehicle, its current heading
//! (sent as ψ + factor·α, so the configuration frame keeps its heading), the joint as
//! commanded. Holds are reported as events and as STATUSTEXT to the ground station.

mod phase;
mod retry;
mod transitions;

pub use phase::{HoldReason, LinkEvent, Phase};

use super::codec::{self, MavHeader, MavMessage, PX4_MAIN_MODE_OFFBOARD};
use super::frames::Target;
use super::telemetry::{JointModel, Telemetry};
use super::Setpoint;
use super::{Brake, SetpointGuard};
use crate::config::Config;
use crate::model::{State, VehicleParams};
use crate::mpc::clearance::ClearanceParams;
use crate::mpc::Plan;
use crate::perception::Segment;
use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavLandedState, MavModeFlag, MavResult, MavSeverity, MavType,
};
use phase::in_session;
use retry::{Every, Retry, Turn};

/// Timing and limits, from `[link]`, `[safety]` and the vehicle's frame factor.
#[derive(Debug, Clone, Copy)]
struct Timing {
    setpoint_period_s: f64,
    actuator_period_s: f64,
    warmup_s: f64,
    retry_s: f64,
    telemetry_timeout_s: f64,
    heartbeat_timeout_s: f64,
    scan_timeout_s: f64,
    lead_s: f64,
    brake_decel_mps2: f64,
    brake_decel_max_mps2: f64,
    yaw_offset_factor: f64,
    yaw_rate_feedforward: bool,
    setpoint_guard: bool,
    takeoff_altitude_m: f64,
}

/// What the daemon may still do by itself (cleared for good by a takeover or a refusal).
#[derive(Debug, Clone, Copy)]
struct Autonomy {
    request_offboard: bool,
    arm: bool,
}

/// The autopilot as its HEARTBEAT describes it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AutopilotMode {
    /// PX4's main mode (from `custom_mode`).
    pub main_mode: u8,
    /// Whether the vehicle is armed.
    pub armed: bool,
}

/// The offboard state machine.
#[derive(Debug, Clone)]
pub struct Offboard {
    timing: Timing,
    autonomy: Autonomy,
    phase: Phase,
    target: Option<Target>,
    /// The last HEARTBEAT's mode and its receive time.
    mode: Option<(f64, AutopilotMode)>,
    heartbeat_lost: bool,
    landed: Option<bool>,
    telemetry: Telemetry,
    plan: Option<Plan>,
    /// The latest seen segments: the plan's setpoints are shaped against them
    /// (`link.setpoint_guard`) and a hold's braking stops short of them.
    guard: SetpointGuard,
    /// Plans from states measured before this time are not flown.
    session_s: f64,
    hold: Setpoint,
    /// The hold's braking trajectory, from where the vehicle was when it began.
    brake: Option<Brake>,
    last_sent: Option<Setpoint>,
    last_scan_s: Option<f64>,
    /// Whether the last plan was not the planner's fallback.
    planner_ok: bool,
    /// The take-off altitude's z (NED) while taking off.
    takeoff_z: Option<f64>,
    fault: bool,
    stream_since_s: f64,
    /// The main mode when OFFBOARD was first asked for.
    mode_at_request: u8,
    heartbeat: Every,
    setpoints: Every,
    actuator: Every,
    command: Retry,
    texts: Vec<(MavSeverity, String)>,
    events: Vec<LinkEvent>,
    /// Messages from other systems or components than the autopilot (ignored).
    pub foreign_messages: u64,
    /// Plans offered from before the session began (not flown).
    pub stale_plans: u64,
}

impl Offboard {
    /// The state machine for `cfg.link`, waiting for an autopilot.
    pub fn new(cfg: &Config) -> Self {
        let l = &cfg.link;
        Self {
            timing: Timing {
                setpoint_period_s: 1.0 / l.setpoint_rate_hz,
                actuator_period_s: 1.0 / l.actuator_rate_hz,
                warmup_s: l.offboard_warmup_s,
                retry_s: l.command_retry_s,
                telemetry_timeout_s: l.telemetry_timeout_s,
                heartbeat_timeout_s: l.heartbeat_timeout_s,
                scan_timeout_s: cfg.safety.scan_timeout_s,
                lead_s: l.setpoint_lead_s,
                brake_decel_mps2: cfg.safety.brake_decel_mps2,
                brake_decel_max_mps2: cfg.safety.brake_decel_max_mps2,
                yaw_offset_factor: cfg.vehicle.yaw_offset_factor,
                yaw_rate_feedforward: l.yaw_rate_feedforward,
                setpoint_guard: l.setpoint_guard,
                takeoff_altitude_m: l.takeoff_altitude_m,
            },
            autonomy: Autonomy {
                request_offboard: l.request_offboard,
                arm: l.arm,
            },
            phase: Phase::WaitingForAutopilot,
            target: None,
            mode: None,
            heartbeat_lost: false,
            landed: None,
            telemetry: Telemetry::new(JointModel {
                servo_rate_radps: cfg.vehicle.servo_rate_max_radps,
                joint_max_rad: cfg.vehicle.joint_max_rad,
                yaw_offset_factor: cfg.vehicle.yaw_offset_factor,
            }),
            plan: None,
            guard: SetpointGuard::new(
                ClearanceParams::new(&cfg.mpc, cfg.safety.clearance_margin_m),
                &VehicleParams::from(&cfg.vehicle),
            ),
            session_s: f64::INFINITY,
            hold: Setpoint::default(),
            brake: None,
            last_sent: None,
            last_scan_s: None,
            planner_ok: true,
            takeoff_z: None,
            fault: false,
            stream_since_s: 0.0,
            mode_at_request: 0,
            heartbeat: Every::default(),
            setpoints: Every::default(),
            actuator: Every::default(),
            command: Retry::new(u32::try_from(l.command_retries).unwrap_or(u32::MAX)),
            texts: Vec::new(),
            events: Vec::new(),
            foreign_messages: 0,
            stale_plans: 0,
        }
    }

    /// Where the link is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The autopilot, once its HEARTBEAT was heard.
    pub fn target(&self) -> Option<Target> {
        self.target
    }

    /// Mode and armed flag of the last HEARTBEAT.
    pub fn autopilot_mode(&self) -> Option<AutopilotMode> {
        self.mode.map(|(_, m)| m)
    }

    /// Whether the vehicle is on the ground (EXTENDED_SYS_STATE); None before it was heard.
    pub fn landed(&self) -> Option<bool> {
        self.landed
    }

    /// The vehicle state (configuration frame) when position and attitude are fresh.
    pub fn vehicle_state(&mut self, t_s: f64) -> Option<State> {
        if !self.telemetry_fresh(t_s) {
            return None;
        }
        self.telemetry.state(t_s)
    }

    /// Seconds since the older of the last position and attitude.
    pub fn telemetry_age_s(&self, t_s: f64) -> Option<f64> {
        self.telemetry.state_age_s(t_s)
    }

    /// Seconds since the last HEARTBEAT of the autopilot.
    pub fn heartbeat_age_s(&self, t_s: f64) -> Option<f64> {
        self.mode.map(|(t0, _)| t_s - t0)
    }

    /// Seconds since the last LiDAR revolution arrived.
    pub fn scan_age_s(&self, t_s: f64) -> Option<f64> {
        self.last_scan_s.map(|t0| t_s - t0)
    }

    /// When the current OFFBOARD session began or last resumed (None outside a session).
    pub fn session_start_s(&self) -> Option<f64> {
        (in_session(self.phase) && self.session_s.is_finite()).then_some(self.session_s)
    }

    /// The last setpoint sent.
    pub fn last_sent(&self) -> Option<Setpoint> {
        self.last_sent
    }

    /// Events since the last call.
    pub fn drain_events(&mut self) -> Vec<LinkEvent> {
        std::mem::take(&mut self.events)
    }

    /// A LiDAR revolution arrived at `t_s`.
    pub fn note_scan(&mut self, t_s: f64) {
        self.last_scan_s = Some(self.last_scan_s.map_or(t_s, |t0| t0.max(t_s)));
    }

    /// A plan from the planner; flown (sampled at t + `setpoint_lead_s`) only while flying
    /// plans, and only when it starts at a state measured in the current session (since the
    /// session began or last resumed). Returns whether it was taken.
    pub fn offer_plan(&mut self, plan: &Plan) -> bool {
        match plan.t_s.first() {
            Some(&t0) if self.phase == Phase::Active && t0 >= self.session_s => {
                self.plan = Some(plan.clone());
                true
            }
            _ => {
                self.stale_plans += 1;
                false
            }
        }
    }

    /// The obstacle segments (world frame) of the latest scan, seen from `vehicle_ne_m`: the
    /// setpoint guard keeps the plan's setpoints from pushing the vehicle deeper into their
    /// clearance margin, and a hold's braking stops short of them.
    pub fn offer_segments(&mut self, segments: &[Segment], vehicle_ne_m: [f64; 2]) {
        self.guard.set_segments(segments, vehicle_ne_m);
    }

    /// Whether the planner's last output is flyable: false for its fallback (braking) plan or
    /// a rejected input, which hold the vehicle until a plan that is not a fallback comes.
    pub fn note_planner(&mut self, ok: bool) {
        self.planner_ok = ok;
    }

    /// A task of the daemon failed: hold for good (the daemon is stopping).
    pub fn fault(&mut self) {
        self.fault = true;
    }

    fn telemetry_fresh(&self, t_s: f64) -> bool {
        self.telemetry
            .state_age_s(t_s)
            .is_some_and(|a| a <= self.timing.telemetry_timeout_s)
    }

    fn is_from_target(&self, h: &MavHeader) -> bool {
        self.target.is_some_and(|t| {
            h.system_id == u32::from(t.system_id) && h.component_id == t.component_id
        })
    }

    /// Takes one received message; messages of other systems are counted and ignored.
    pub fn handle(&mut self, h: &MavHeader, msg: &MavMessage, t_s: f64) {
        if let MavMessage::HEARTBEAT(hb) = msg {
            self.find_target(h, hb);
        }
        if !self.is_from_target(h) {
            // Before an autopilot was heard nothing is "foreign" yet: it is only not read.
            self.foreign_messages += u64::from(self.target.is_some());
            return;
        }
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                let mode = AutopilotMode {
                    main_mode: codec::px4_main_mode(hb.custom_mode),
                    armed: hb
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                };
                self.mode = Some((t_s, mode));
            }
            MavMessage::LOCAL_POSITION_NED(m) => self.telemetry.on_local_position(t_s, m),
            MavMessage::ATTITUDE(m) => self.telemetry.on_attitude(t_s, m),
            MavMessage::EXTENDED_SYS_STATE(m) => {
                self.landed = match m.landed_state {
                    MavLandedState::MAV_LANDED_STATE_ON_GROUND => Some(true),
                    MavLandedState::MAV_LANDED_STATE_UNDEFINED => None,
                    _ => Some(false),
                }
            }
            MavMessage::COMMAND_ACK(a) => self.on_ack(a.command, a.result, t_s),
            MavMessage::STATUSTEXT(s) => {
                let text = String::from_utf8_lossy(&s.text[..]);
                let text = text.trim_end_matches('\0').to_string();
                self.events.push(LinkEvent::StatusText(text));
            }
            _ => {}
        }
    }

    /// The first autopilot (not a ground station or another companion) whose HEARTBEAT
    /// arrives becomes the target for the whole run.
    fn find_target(&mut self, h: &MavHeader, hb: &mavlink::dialects::common::HEARTBEAT_DATA) {
        let is_autopilot = hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
            && hb.mavtype != MavType::MAV_TYPE_GCS
            && hb.mavtype != MavType::MAV_TYPE_ONBOARD_CONTROLLER;
        if self.target.is_some() || !is_autopilot {
            return;
        }
        if let Ok(system_id) = u8::try_from(h.system_id) {
            self.target = Some(Target {
                system_id,
                component_id: h.component_id,
            });
            self.events.push(LinkEvent::AutopilotFound {
                system_id,
                component_id: h.component_id,
            });
        }
    }

    fn on_ack(&mut self, command: MavCmd, result: MavResult, t_s: f64) {
        let ours = self.command.command == Some(command);
        if !ours && result == MavResult::MAV_RESULT_ACCEPTED {
            return; // DO_SET_ACTUATOR acks and late duplicates
        }
        self.events.push(LinkEvent::CommandAck { command, result });
        if ours && result == MavResult::MAV_RESULT_ACCEPTED {
            self.command.accepted(t_s, self.timing.retry_s);
        }
    }

    fn say(&mut self, severity: MavSeverity, text: &str) {
        self.texts.push((severity, text.to_string()));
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
        for (severity, text) in self.texts.drain(..) {
            out.push(codec::statustext(severity, &text));
        }
        let sp = match self.phase {
            Phase::WaitingForAutopilot => return out,
            Phase::Following | Phase::RequestingOffboard | Phase::Arming => {
                self.follow_setpoint(t_s)
            }
            Phase::Active => self.plan_setpoint(t_s).unwrap_or(self.hold),
            Phase::Hold(_) => self.brake.map_or(self.hold, |b| b.setpoint(t_s)),
            Phase::TakingOff => self.hold,
        };
        if self.setpoints.due(t_s, self.timing.setpoint_period_s) {
            let ms = (t_s * 1000.0).max(0.0) as u64 as u32;
            let f = self.timing.yaw_offset_factor;
            let rate = self.timing.yaw_rate_feedforward;
            out.push(codec::position_target(&sp, f, ms, target, rate));
            self.last_sent = Some(sp);
        }
        // The joint is the daemon's to command only in a session; outside it stays where PX4
        // holds it.
        if in_session(self.phase) && self.actuator.due(t_s, self.timing.actuator_period_s) {
            let p = codec::joint_actuator_params(sp.joint_rad);
            let cmd = MavCmd::MAV_CMD_DO_SET_ACTUATOR;
            out.push(codec::command_long(cmd, p, target, 0));
            self.telemetry.command_joint(t_s, sp.joint_rad);
        }
        out.extend(self.command_due(t_s, target));
        out
    }

    /// DO_SET_MODE or ARM when one is due; the confirmation field counts the retries.
    fn command_due(&mut self, t_s: f64, target: Target) -> Option<MavMessage> {
        let cmd = self.command.command?;
        match self.command.turn(t_s, self.timing.retry_s) {
            Turn::Wait => None,
            Turn::GiveUp(attempts) => {
                if cmd == MavCmd::MAV_CMD_DO_SET_MODE {
                    self.autonomy.request_offboard = false;
                } else {
                    self.autonomy.arm = false;
                }
                self.phase = Phase::Following;
                self.events.push(LinkEvent::CommandGaveUp {
                    command: cmd,
                    attempts,
                });
                self.say(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "morphoplan: refused, gave up",
                );
                None
            }
            Turn::Send(attempt) => {
                let params = if cmd == MavCmd::MAV_CMD_DO_SET_MODE {
                    self.events.push(LinkEvent::OffboardRequested { attempt });
                    codec::set_mode_params(PX4_MAIN_MODE_OFFBOARD, 0)
                } else {
                    self.events.push(LinkEvent::ArmRequested { attempt });
                    codec::arm_params(true)
                };
                let confirmation = (attempt - 1).min(255) as u8;
                Some(codec::command_long(cmd, params, target, confirmation))
            }
        }
    }

    /// On shutdown at `t_s`: while the daemon holds OFFBOARD (the last fresh HEARTBEAT shows
    /// it), ask the autopilot to hold (AUTO.LOITER) rather than wait for its offboard-loss
    /// failsafe; any other mode is the pilot's, and is left alone.
    pub fn release(&mut self, t_s: f64) -> Vec<MavMessage> {
        let s = self.situation(t_s);
        let Some(target) = self.target.filter(|_| s.offboard) else {
            return Vec::new();
        };
        let p = codec::set_mode_params(codec::PX4_MAIN_MODE_AUTO, codec::PX4_SUB_MODE_AUTO_LOITER);
        vec![
            codec::statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                "morphoplan: stopping, LOITER",
            ),
            codec::command_long(MavCmd::MAV_CMD_DO_SET_MODE, p, target, 0),
        ]
    }
}
