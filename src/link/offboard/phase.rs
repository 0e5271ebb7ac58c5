//! The link's phases, why it holds, and the events it reports.

use mavlink::dialects::common::{MavCmd, MavResult};

/// Where the link is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// No autopilot HEARTBEAT, or no fresh position and attitude: nothing is streamed.
    WaitingForAutopilot,
    /// The pilot (or the autopilot) has control: setpoints follow the vehicle's position and
    /// heading at rest, so engaging OFFBOARD causes no jump.
    Following,
    /// `link.request_offboard`: DO_SET_MODE OFFBOARD sent, waiting for HEARTBEAT to show it.
    RequestingOffboard,
    /// `link.arm`: in OFFBOARD and disarmed, ARM sent.
    Arming,
    /// In OFFBOARD and armed on the ground: climbing to `link.takeoff_altitude_m` above it,
    /// where the vehicle is, before any plan is flown.
    TakingOff,
    /// In OFFBOARD and armed with fresh telemetry and a fresh scan: the planner's setpoints.
    Active,
    /// In OFFBOARD and armed, but something is stale: brake and hold, no plan is flown.
    Hold(HoldReason),
}

/// Why the link holds while in OFFBOARD.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldReason {
    /// The newest LiDAR revolution is older than `safety.scan_timeout_s` (resumes on a fresh one).
    StaleScan,
    /// No LOCAL_POSITION_NED or ATTITUDE for `link.telemetry_timeout_s` (resumes when fresh).
    StaleTelemetry,
    /// No autopilot HEARTBEAT for `link.heartbeat_timeout_s` (resumes when it is back and
    /// still shows OFFBOARD and armed).
    AutopilotLost,
    /// The planner returns its braking plan (consecutive failures): that plan, re-anchored at
    /// the vehicle every cycle and sampled ahead, does not stop it; the link's own fixed hold
    /// does (resumes on the next plan that is not a fallback).
    PlannerFailed,
    /// A task of the daemon failed; the daemon is stopping (final).
    Fault,
}

impl HoldReason {
    /// A short description for logs and STATUSTEXT.
    pub fn describe(self) -> &'static str {
        match self {
            HoldReason::StaleScan => "LiDAR scan stale",
            HoldReason::StaleTelemetry => "telemetry stale",
            HoldReason::AutopilotLost => "autopilot heartbeat lost",
            HoldReason::PlannerFailed => "planner failing",
            HoldReason::Fault => "daemon fault",
        }
    }
}

/// What happened, for the log.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEvent {
    /// The first HEARTBEAT from an autopilot: the link talks to this system from now on.
    AutopilotFound {
        /// Its MAVLink system id.
        system_id: u8,
        /// Its component id.
        component_id: u8,
    },
    /// Streaming setpoints that follow the vehicle.
    Following,
    /// Position or attitude went stale outside OFFBOARD: the stream stops.
    TelemetryLost,
    /// DO_SET_MODE OFFBOARD sent (`link.request_offboard`).
    OffboardRequested {
        /// How many times so far, 1-based.
        attempt: u32,
    },
    /// ARM sent (`link.arm`).
    ArmRequested {
        /// How many times so far, 1-based.
        attempt: u32,
    },
    /// The autopilot answered a command (COMMAND_ACK).
    CommandAck {
        /// The command answered.
        command: MavCmd,
        /// Its answer; anything but ACCEPTED is logged as a warning.
        result: MavResult,
    },
    /// The command was sent `attempts` times without the autopilot confirming it; the daemon
    /// no longer asks.
    CommandGaveUp {
        /// The command.
        command: MavCmd,
        /// How many times it was sent.
        attempts: u32,
    },
    /// HEARTBEAT shows the autopilot in OFFBOARD.
    OffboardConfirmed,
    /// OFFBOARD and armed: plans are flown, each from the state measured after this point.
    Engaged,
    /// Engaged on the ground: climbing to the take-off altitude first.
    TakingOff,
    /// At the take-off altitude: plans are flown from here.
    Airborne,
    /// In OFFBOARD and armed, but an input went stale: braking to a hold.
    Holding(HoldReason),
    /// The hold's cause cleared: plans are flown again, from the state measured now.
    Resumed,
    /// The autopilot left OFFBOARD or disarmed (the pilot or a failsafe took over): back to
    /// following; the daemon never asks for OFFBOARD or arms again by itself.
    TakenOver {
        /// PX4's main mode the HEARTBEAT shows now.
        main_mode: u8,
        /// Whether the vehicle is still armed.
        armed: bool,
    },
    /// No HEARTBEAT for `link.heartbeat_timeout_s`.
    AutopilotLost,
    /// HEARTBEATs arrive again after the autopilot was lost.
    AutopilotBack,
    /// A STATUSTEXT from the autopilot.
    StatusText(String),
}

impl LinkEvent {
    /// Whether the event reports a fault (logged as a warning).
    pub fn is_fault(&self) -> bool {
        matches!(
            self,
            LinkEvent::TelemetryLost
                | LinkEvent::CommandGaveUp { .. }
                | LinkEvent::Holding(_)
                | LinkEvent::AutopilotLost
        ) || matches!(self, LinkEvent::CommandAck { result, .. }
                if *result != MavResult::MAV_RESULT_ACCEPTED)
    }
}

/// What the link knows at one instant (from HEARTBEAT, EXTENDED_SYS_STATE, the telemetry
/// and the scan ages).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Situation {
    /// A HEARTBEAT from the autopilot within `heartbeat_timeout_s`.
    pub heartbeat: bool,
    /// Position and attitude within `telemetry_timeout_s`.
    pub telemetry: bool,
    /// A LiDAR revolution within `scan_timeout_s`.
    pub scan: bool,
    /// The last HEARTBEAT shows OFFBOARD (only meaningful with `heartbeat`).
    pub offboard: bool,
    pub armed: bool,
    /// EXTENDED_SYS_STATE says in the air (false when landed or unknown).
    pub in_air: bool,
    pub main_mode: u8,
    /// The last plan was not the planner's fallback (or no plan matters now).
    pub planner: bool,
}

/// The phase of an OFFBOARD session (in OFFBOARD and armed): the first stale input holds.
pub(super) fn session_phase(s: &Situation, fault: bool) -> Phase {
    if fault {
        Phase::Hold(HoldReason::Fault)
    } else if !s.heartbeat {
        Phase::Hold(HoldReason::AutopilotLost)
    } else if !s.telemetry {
        Phase::Hold(HoldReason::StaleTelemetry)
    } else if !s.scan {
        Phase::Hold(HoldReason::StaleScan)
    } else if !s.planner {
        Phase::Hold(HoldReason::PlannerFailed)
    } else {
        Phase::Active
    }
}

/// Whether `p` is part of an OFFBOARD session.
pub(super) fn in_session(p: Phase) -> bool {
    matches!(p, Phase::Active | Phase::TakingOff | Phase::Hold(_))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_are_the_stale_inputs_holds_refusals_and_give_ups_and_nothing_else() {
        let ack = |result| LinkEvent::CommandAck {
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            result,
        };
        let faults = [
            LinkEvent::TelemetryLost,
            LinkEvent::CommandGaveUp {
                command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                attempts: 5,
            },
            LinkEvent::Holding(HoldReason::StaleScan),
            LinkEvent::AutopilotLost,
            ack(MavResult::MAV_RESULT_DENIED),
            ack(MavResult::MAV_RESULT_TEMPORARILY_REJECTED),
        ];
        for e in &faults {
            assert!(e.is_fault(), "{e:?}");
        }
        let news = [
            LinkEvent::AutopilotFound {
                system_id: 1,
                component_id: 1,
            },
            LinkEvent::Following,
            LinkEvent::OffboardRequested { attempt: 1 },
            LinkEvent::ArmRequested { attempt: 1 },
            ack(MavResult::MAV_RESULT_ACCEPTED),
            LinkEvent::OffboardConfirmed,
            LinkEvent::Engaged,
            LinkEvent::TakingOff,
            LinkEvent::Airborne,
            LinkEvent::Resumed,
            LinkEvent::TakenOver {
                main_mode: 3,
                armed: true,
            },
            LinkEvent::AutopilotBack,
            LinkEvent::StatusText("ok".into()),
        ];
        for e in &news {
            assert!(!e.is_fault(), "{e:?}");
        }
    }
}
