//! Planner and simulator values ↔ flight-record records, and writing one planner cycle.

use super::types::{PlanRecord, SetpointRecord, StateRecord};
use super::{RecordError, Recorder};
use crate::link::setpoint::Setpoint;
use crate::model::{ix, State};
use crate::mpc::{PlanStatus, PlannerOutput};
use std::io::Write;

/// Name of the Metadata record holding the reference path (key [`WAYPOINTS_KEY`]).
pub const REFERENCE_METADATA: &str = "reference";
/// Key of the waypoints, JSON `[[north_m, east_m, altitude_m], …]`.
pub const WAYPOINTS_KEY: &str = "waypoints_m";

impl StateRecord {
    /// The record of state `x` (the model's 14-state layout) at time `t_s`.
    pub fn from_state(t_s: f64, x: &State) -> Self {
        Self {
            t_s,
            position_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
            velocity_ned_mps: [x[ix::VN], x[ix::VE], x[ix::VD]],
            euler_rad: [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]],
            body_rates_radps: [x[ix::P], x[ix::Q], x[ix::R]],
            joint_rad: x[ix::ALPHA],
            joint_rate_radps: x[ix::ALPHA_DOT],
        }
    }

    /// Back to the 14-element state (exact: the JSON keeps every f64 bit).
    pub fn to_state(&self) -> State {
        let mut x = [0.0; crate::model::NX];
        x[ix::PN..=ix::PD].copy_from_slice(&self.position_ned_m);
        x[ix::VN..=ix::VD].copy_from_slice(&self.velocity_ned_mps);
        x[ix::ROLL..=ix::YAW].copy_from_slice(&self.euler_rad);
        x[ix::P..=ix::R].copy_from_slice(&self.body_rates_radps);
        x[ix::ALPHA] = self.joint_rad;
        x[ix::ALPHA_DOT] = self.joint_rate_radps;
        x
    }
}

/// A solver status as one word plus its detail (`QpFailed: …`).
pub fn status_name(s: &PlanStatus) -> String {
    match s {
        PlanStatus::Converged => "Converged".into(),
        PlanStatus::Settled => "Settled".into(),
        PlanStatus::MaxIterations => "MaxIterations".into(),
        PlanStatus::TimeBudget => "TimeBudget".into(),
        PlanStatus::QpFailed { error } => format!("QpFailed: {error}"),
        PlanStatus::Fallback { reason } => format!("Fallback: {reason}"),
        PlanStatus::LeastDeep { reason } => format!("LeastDeep: {reason}"),
    }
}

impl PlanRecord {
    /// The record of a planner output: node times, positions, yaw ψ and joint α.
    pub fn from_output(o: &PlannerOutput) -> Self {
        let p = &o.plan;
        let t0 = p.t_s.first().copied().unwrap_or(0.0);
        let dt_s = match p.t_s.as_slice() {
            [a, b, ..] => b - a,
            _ => 0.0,
        };
        Self {
            t_s: t0,
            dt_s,
            position_ned_m: p
                .x
                .iter()
                .map(|x| [x[ix::PN], x[ix::PE], x[ix::PD]])
                .collect(),
            yaw_rad: p.x.iter().map(|x| x[ix::YAW]).collect(),
            joint_rad: p.x.iter().map(|x| x[ix::ALPHA]).collect(),
            status: status_name(&o.status),
            solve_time_s: o.timings.total_ms * 1e-3,
            feedforward_ned_mps2: p.feedforward_ned_mps2,
        }
    }
}

impl SetpointRecord {
    /// The record of a setpoint sent at `t_s`.
    pub fn from_setpoint(t_s: f64, s: &Setpoint) -> Self {
        Self {
            t_s,
            position_ned_m: s.p_ned_m,
            velocity_ned_mps: s.v_ned_mps,
            acceleration_ned_mps2: s.a_ned_mps2,
            yaw_rad: s.yaw_rad,
            joint_rad: s.joint_rad,
            yaw_rate_radps: s.yaw_rate_radps,
        }
    }
}

impl<W: Write> Recorder<W> {
    /// Writes the reference waypoints as the `reference` Metadata record, so `replay` can
    /// plan against the same path.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_reference(&mut self, waypoints_m: &[[f64; 3]]) -> Result<(), RecordError> {
        let json =
            serde_json::to_string(waypoints_m).map_err(|e| RecordError::Encode(e.to_string()))?;
        self.write_metadata(REFERENCE_METADATA, &[(WAYPOINTS_KEY.into(), json)])?;
        self.flush()
    }
}
