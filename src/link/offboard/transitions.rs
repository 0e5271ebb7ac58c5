//! The link's phase changes and the setpoints each phase streams.

use super::phase::{in_session, session_phase, Situation};
use super::{Autonomy, HoldReason, LinkEvent, Offboard, Phase};
use crate::link::codec::PX4_MAIN_MODE_OFFBOARD;
use crate::link::{setpoint, Brake, Setpoint};
use mavlink::dialects::common::{MavCmd, MavSeverity};

/// Within this of the take-off altitude (m), the take-off is done.
const TAKEOFF_TOLERANCE_M: f64 = 0.15;
/// ... and slower than this (m/s).
const TAKEOFF_SPEED_MPS: f64 = 0.2;

impl Offboard {
    pub(super) fn situation(&mut self, t_s: f64) -> Situation {
        let hb_age = self.heartbeat_age_s(t_s);
        let heartbeat = hb_age.is_some_and(|a| a <= self.timing.heartbeat_timeout_s);
        if heartbeat == self.heartbeat_lost && hb_age.is_some() {
            self.heartbeat_lost = !heartbeat;
            self.events.push(if heartbeat {
                LinkEvent::AutopilotBack
            } else {
                LinkEvent::AutopilotLost
            });
        }
        let mode = self.autopilot_mode().unwrap_or_default();
        Situation {
            heartbeat,
            telemetry: self.telemetry_fresh(t_s),
            scan: self
                .scan_age_s(t_s)
                .is_some_and(|a| a <= self.timing.scan_timeout_s),
            offboard: heartbeat && mode.main_mode == PX4_MAIN_MODE_OFFBOARD,
            armed: heartbeat && mode.armed,
            in_air: self.landed == Some(false),
            main_mode: mode.main_mode,
            planner: self.planner_ok,
        }
    }

    /// The session's phase: a hold for the first stale input, else taking off while the
    /// take-off altitude is not reached (plans do not matter yet), else flying plans.
    fn session_or_takeoff(&self, s: &Situation) -> Phase {
        let s = Situation {
            planner: s.planner || self.takeoff_z.is_some(),
            ..*s
        };
        match (session_phase(&s, self.fault), self.takeoff_z) {
            (Phase::Active, Some(z)) => {
                // Up, and nearly at rest: the first plan starts from a hover.
                let up = self
                    .telemetry
                    .position_ned_m()
                    .is_some_and(|p| p[2] <= z + TAKEOFF_TOLERANCE_M);
                let slow = self.telemetry.velocity_ned_mps().is_some_and(|v| {
                    v.iter().map(|c| c * c).sum::<f64>().sqrt() < TAKEOFF_SPEED_MPS
                });
                if up && slow {
                    Phase::Active
                } else {
                    Phase::TakingOff
                }
            }
            (p, _) => p,
        }
    }

    /// The next phase from the current one and the situation.
    pub(super) fn next_phase(&self, s: &Situation, t_s: f64) -> Phase {
        if in_session(self.phase) {
            if s.heartbeat && !(s.offboard && s.armed) {
                return Phase::Following; // taken over
            }
            return self.session_or_takeoff(s);
        }
        if self.phase == Phase::WaitingForAutopilot || !s.heartbeat || !s.telemetry {
            let ready = self.target.is_some() && s.heartbeat && s.telemetry;
            return if ready {
                Phase::Following
            } else {
                Phase::WaitingForAutopilot
            };
        }
        if s.offboard && s.armed {
            return self.session_or_takeoff(s);
        }
        match self.phase {
            Phase::Arming if !s.offboard => Phase::Following,
            // The pilot chose another mode while OFFBOARD was being asked for (OFFBOARD itself
            // is the answer, below: with `link.arm` the ARM goes out in the same poll).
            Phase::RequestingOffboard if !s.offboard && s.main_mode != self.mode_at_request => {
                Phase::Following
            }
            Phase::RequestingOffboard if s.offboard && self.autonomy.arm => Phase::Arming,
            Phase::RequestingOffboard if s.offboard => Phase::Following,
            Phase::Following if s.offboard && self.autonomy.arm => Phase::Arming,
            Phase::Following if self.may_request_offboard(s, t_s) => Phase::RequestingOffboard,
            p => p,
        }
    }

    /// OFFBOARD is asked for only with `link.request_offboard`, after the warm-up, and — unless
    /// the daemon may arm — only for a vehicle the pilot armed and flies.
    pub(super) fn may_request_offboard(&self, s: &Situation, t_s: f64) -> bool {
        self.autonomy.request_offboard
            && !s.offboard
            && t_s - self.stream_since_s >= self.timing.warmup_s
            && (self.autonomy.arm || (s.armed && s.in_air))
    }

    /// Phase changes and their effects.
    pub(super) fn update_phase(&mut self, t_s: f64) {
        let s = self.situation(t_s);
        let next = self.next_phase(&s, t_s);
        if next == self.phase {
            return;
        }
        let prev = self.phase;
        self.phase = next;
        if !matches!(next, Phase::Hold(_)) {
            self.brake = None;
        }
        use Phase::{Arming, Following, RequestingOffboard, WaitingForAutopilot};
        match (prev, next) {
            (WaitingForAutopilot, Following) => {
                self.stream_since_s = t_s;
                self.events.push(LinkEvent::Following);
            }
            (_, WaitingForAutopilot) => {
                self.command.stop();
                self.events.push(LinkEvent::TelemetryLost);
            }
            // From a session, from Arming or from RequestingOffboard (the other way in,
            // from WaitingForAutopilot, is matched above).
            (p, Following) => {
                if p == RequestingOffboard && s.offboard {
                    self.command.stop();
                    self.events.push(LinkEvent::OffboardConfirmed);
                } else {
                    self.taken_over(&s);
                }
            }
            (_, RequestingOffboard) => {
                self.mode_at_request = s.main_mode;
                self.command.start(MavCmd::MAV_CMD_DO_SET_MODE, t_s);
            }
            (p, q) if !in_session(p) && in_session(q) => {
                if p == RequestingOffboard {
                    self.events.push(LinkEvent::OffboardConfirmed);
                }
                self.engage(t_s, q);
            }
            (p, Arming) => {
                if p == RequestingOffboard {
                    self.events.push(LinkEvent::OffboardConfirmed);
                }
                self.command
                    .start(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, t_s);
            }
            (p, Phase::Hold(r)) => {
                self.enter_hold(t_s, r, matches!(p, Phase::Active | Phase::TakingOff))
            }
            (Phase::TakingOff, Phase::Active) => {
                self.takeoff_z = None;
                self.session_s = t_s;
                self.plan = None;
                self.events.push(LinkEvent::Airborne);
            }
            (_, Phase::Active) => {
                self.session_s = t_s;
                self.plan = None;
                self.events.push(LinkEvent::Resumed);
            }
            _ => {}
        }
    }

    pub(super) fn taken_over(&mut self, s: &Situation) {
        self.command.stop();
        self.autonomy = Autonomy {
            request_offboard: false,
            arm: false,
        };
        self.plan = None;
        self.session_s = f64::INFINITY;
        self.events.push(LinkEvent::TakenOver {
            main_mode: s.main_mode,
            armed: s.armed,
        });
        self.say(
            MavSeverity::MAV_SEVERITY_INFO,
            "morphoplan: pilot has control",
        );
    }

    /// A session begins at `t_s` (by the pilot or by the daemon's requests): hold where the
    /// vehicle is until a plan from the state measured now arrives.
    pub(super) fn engage(&mut self, t_s: f64, into: Phase) {
        self.command.stop();
        self.session_s = t_s;
        self.plan = None;
        self.hold = self.follow_setpoint(t_s);
        self.events.push(LinkEvent::Engaged);
        if self.landed == Some(true) {
            // On the ground: straight up where it stands first, then plans.
            let z = self.hold.p_ned_m[2] - self.timing.takeoff_altitude_m;
            self.takeoff_z = Some(z);
            self.hold.p_ned_m[2] = z;
            if into == Phase::Active {
                self.phase = Phase::TakingOff;
            }
            self.events.push(LinkEvent::TakingOff);
        }
        self.say(
            MavSeverity::MAV_SEVERITY_INFO,
            "morphoplan: OFFBOARD, planning",
        );
        if let Phase::Hold(r) = into {
            self.events.push(LinkEvent::Holding(r));
        }
    }

    /// Brakes to a hold when it was flying (`from_active`): along a braking trajectory from
    /// the vehicle's state ([`Brake`]: `safety.brake_decel_mps2`, harder up to
    /// `brake_decel_max_mps2` where the way runs deeper into a seen segment's margin), then
    /// at rest at its stopping point, the current heading, the joint as last commanded;
    /// without fresh telemetry, the last setpoint sent, at rest. A hold whose reason changes
    /// keeps its setpoint and trajectory.
    pub(super) fn enter_hold(&mut self, t_s: f64, reason: HoldReason, from_active: bool) {
        if from_active {
            self.brake = self.vehicle_state(t_s).map(|x| {
                Brake::new(
                    &x,
                    t_s,
                    self.telemetry.joint_command_rad(),
                    self.timing.brake_decel_mps2,
                    self.timing.brake_decel_max_mps2,
                    Some(&self.guard),
                )
            });
            self.hold = match self.brake {
                Some(b) => b.setpoint(f64::INFINITY),
                None => self.last_sent.map_or(self.hold, |s| Setpoint {
                    v_ned_mps: [0.0; 3],
                    a_ned_mps2: [0.0; 3],
                    ..s
                }),
            };
        }
        self.plan = None;
        self.events.push(LinkEvent::Holding(reason));
        let text = format!("morphoplan: HOLD, {}", reason.describe());
        self.say(MavSeverity::MAV_SEVERITY_WARNING, &text);
    }

    /// The vehicle's position and heading at rest, the joint as commanded.
    pub(super) fn follow_setpoint(&mut self, t_s: f64) -> Setpoint {
        let joint = self.telemetry.joint_command_rad();
        match self.telemetry.state(t_s) {
            Some(x) => Setpoint {
                joint_rad: joint,
                ..Setpoint::at_rest(&x)
            },
            None => self.hold,
        }
    }

    /// The plan's setpoint at t + lead, through the setpoint guard, when one from this session
    /// exists and is finite.
    pub fn plan_setpoint(&mut self, t_s: f64) -> Option<Setpoint> {
        let mut sp = setpoint::sample(self.plan.as_ref()?, t_s + self.timing.lead_s);
        if self.timing.setpoint_guard {
            if let Some(x) = self.telemetry.state(t_s) {
                self.guard.apply(&x, &mut sp);
            }
        }
        let finite = sp
            .p_ned_m
            .iter()
            .chain(&sp.v_ned_mps)
            .chain(&sp.a_ned_mps2)
            .chain([&sp.yaw_rad, &sp.joint_rad])
            .chain([&sp.yaw_rate_radps, &sp.joint_rate_radps])
            .all(|v| v.is_finite());
        finite.then_some(sp)
    }
}
