//! The link-status message of the live view: what `run`'s ~1 Hz status line says (offboard
//! phase, autopilot mode, input ages, setpoint rate, planner figures, ignored traffic) as one
//! JSON object, for a Raw Messages or State Transitions panel.

use crate::model::ix;
use crate::pipeline::Cycle;
use crate::record::status_name;
use serde::Serialize;
use serde_json::json;

/// Schema name of [`LinkStatus`].
pub const STATUS_SCHEMA_NAME: &str = "morphoplan.LinkStatus";

/// The link's status at `t_s`. Fields a source does not have are `null` (`sim` flies
/// without a link: no autopilot, no setpoint stream).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct LinkStatus {
    /// Time on the run's clock, s (simulated time under `sim` and `sitl`).
    pub t_s: f64,
    /// Who publishes: `run`, `sitl` or `sim`.
    pub source: String,
    /// The offboard state machine's phase (`Following`, `Active`, `Hold(…)` …), or
    /// `Simulated` under `sim`.
    pub phase: String,
    /// `OFFBOARD` or `main mode N`; null before the autopilot was heard.
    pub autopilot_mode: Option<String>,
    /// Whether the autopilot says it is armed; null before it was heard.
    pub armed: Option<bool>,
    /// Whether the autopilot says the vehicle is on the ground, when it says.
    pub landed: Option<bool>,
    /// Age of the newest autopilot HEARTBEAT, s.
    pub heartbeat_age_s: Option<f64>,
    /// Age of the newest position and attitude telemetry, s.
    pub telemetry_age_s: Option<f64>,
    /// Age of the newest LiDAR revolution, s.
    pub scan_age_s: Option<f64>,
    /// The vehicle's position (NED, m) while telemetry is fresh.
    pub position_ned_m: Option<[f64; 3]>,
    /// The joint angle α (rad) while telemetry is fresh.
    pub joint_rad: Option<f64>,
    /// Setpoints sent per second over the last status period.
    pub setpoint_rate_hz: Option<f64>,
    /// Planner cycles so far.
    pub cycles: u64,
    /// The last cycle's solve time, ms.
    pub last_solve_ms: Option<f64>,
    /// The last cycle's planner status (`Converged`, `Fallback: …`, `rejected: …`).
    pub plan_status: Option<String>,
    /// The autopilot's address once locked.
    pub peer: Option<String>,
    /// Ignored datagrams from other addresses.
    pub foreign_datagrams: u64,
    /// Ignored messages from other systems.
    pub foreign_messages: u64,
    /// Ignored datagrams without MAVLink.
    pub garbage_datagrams: u64,
    /// Cycles the live view did not publish because its publisher was behind.
    pub live_dropped: u64,
}

impl LinkStatus {
    /// The status of a flight without a link (`sim`) after cycle `c`, the `cycles`-th: the
    /// vehicle and the planner's figures.
    pub fn simulated(c: &Cycle, cycles: u64, live_dropped: u64) -> Self {
        let (last_solve_ms, plan_status) = match &c.output {
            Ok(o) => (Some(o.timings.total_ms), status_name(&o.status)),
            Err(e) => (None, format!("rejected: {e}")),
        };
        let x = &c.state;
        Self {
            t_s: c.t_s,
            source: "sim".into(),
            phase: "Simulated".into(),
            position_ned_m: Some([x[ix::PN], x[ix::PE], x[ix::PD]]),
            joint_rad: Some(x[ix::ALPHA]),
            cycles,
            last_solve_ms,
            plan_status: Some(plan_status),
            live_dropped,
            ..Self::default()
        }
    }
}

/// The JSON Schema (`jsonschema`) of [`LinkStatus`].
pub fn schema() -> String {
    let num = json!({"type": ["number", "null"]});
    let int = json!({"type": "integer", "minimum": 0});
    let text = json!({"type": ["string", "null"]});
    let flag = json!({"type": ["boolean", "null"]});
    json!({
        "title": STATUS_SCHEMA_NAME,
        "type": "object",
        "properties": {
            "t_s": {"type": "number"},
            "source": {"type": "string"},
            "phase": {"type": "string"},
            "autopilot_mode": text,
            "armed": flag,
            "landed": flag,
            "heartbeat_age_s": num,
            "telemetry_age_s": num,
            "scan_age_s": num,
            "position_ned_m": {"type": ["array", "null"], "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
            "joint_rad": num,
            "setpoint_rate_hz": num,
            "cycles": int,
            "last_solve_ms": num,
            "plan_status": text,
            "peer": text,
            "foreign_datagrams": int,
            "foreign_messages": int,
            "garbage_datagrams": int,
            "live_dropped": int,
        }
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_in_the_schema() {
        let v = serde_json::to_value(LinkStatus::default()).unwrap();
        let s: serde_json::Value = serde_json::from_str(&schema()).unwrap();
        let fields = v.as_object().unwrap();
        let props = s["properties"].as_object().unwrap();
        assert_eq!(
            fields.keys().collect::<Vec<_>>(),
            props.keys().collect::<Vec<_>>()
        );
    }
}
