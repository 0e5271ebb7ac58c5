//! The JSON records of a flight record (one serde struct per channel).

use crate::perception::Segment;
use serde::{Deserialize, Serialize};

/// Vehicle state x (the model's 14 states, the paper's Section III-A) as the planner received it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateRecord {
    /// State time (monotonic, s).
    pub t_s: f64,
    /// Position (north, east, down), m.
    pub position_ned_m: [f64; 3],
    /// Velocity (north, east, down), m/s.
    pub velocity_ned_mps: [f64; 3],
    /// Roll φ, pitch θ, yaw ψ (configuration frame), rad.
    pub euler_rad: [f64; 3],
    /// Body rates p, q, r (FRD), rad/s.
    pub body_rates_radps: [f64; 3],
    /// Joint angle α, rad.
    pub joint_rad: f64,
    /// Joint rate α̇, rad/s.
    pub joint_rate_radps: f64,
}

/// The obstacle segments perception produced from one scan (world frame, m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentsRecord {
    /// Stamp of the scan they came from (monotonic, s).
    pub t_s: f64,
    /// The segments, as perception returned them (nearest first).
    pub segments: Vec<Segment>,
}

/// One planner output: the predicted nodes x_0 … x_N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    /// Time of x_0 (monotonic, s); node k is at t_s + k·dt_s.
    pub t_s: f64,
    /// Stage length, s.
    pub dt_s: f64,
    /// Node positions (north, east, down), m.
    pub position_ned_m: Vec<[f64; 3]>,
    /// Node yaw ψ (configuration frame), rad.
    pub yaw_rad: Vec<f64>,
    /// Node joint angle α, rad.
    pub joint_rad: Vec<f64>,
    /// Solver status (`Converged`, `MaxIterations`, …).
    pub status: String,
    /// Wall-clock solve time, s.
    pub solve_time_s: f64,
    /// The disturbance feed-forward the follower adds (north, east, down), m/s²: the
    /// estimated push, opposed. Absent in records written before it existed (read as zero).
    #[serde(default)]
    pub feedforward_ned_mps2: [f64; 3],
}

/// One setpoint sent to the autopilot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetpointRecord {
    /// Time the setpoint is for (monotonic, s).
    pub t_s: f64,
    /// Position (north, east, down), m.
    pub position_ned_m: [f64; 3],
    /// Velocity feed-forward (north, east, down), m/s.
    pub velocity_ned_mps: [f64; 3],
    /// Acceleration feed-forward (north, east, down), m/s².
    pub acceleration_ned_mps2: [f64; 3],
    /// Yaw in the configuration frame ψ, rad (the autopilot gets ψ + factor·α).
    pub yaw_rad: f64,
    /// Joint angle α commanded, rad.
    pub joint_rad: f64,
    /// The plan's yaw rate dψ/dt, rad/s (sent to the autopilot only with
    /// `link.yaw_rate_feedforward`). Absent in records written before it existed (read as
    /// zero).
    #[serde(default)]
    pub yaw_rate_radps: f64,
}

/// JSON Schemas (`jsonschema` encoding) of the records, for viewers.
pub mod schema {
    fn vec3() -> &'static str {
        r#"{"type":"array","items":{"type":"number"},"minItems":3,"maxItems":3}"#
    }

    fn object(title: &str, props: &[(&str, String)]) -> String {
        let p: Vec<String> = props.iter().map(|(k, v)| format!("\"{k}\":{v}")).collect();
        format!(
            r#"{{"title":"{title}","type":"object","properties":{{{}}}}}"#,
            p.join(",")
        )
    }

    const NUM: &str = r#"{"type":"number"}"#;

    pub fn state() -> String {
        let v = vec3().to_string();
        object(
            "morphoplan.StateRecord",
            &[
                ("t_s", NUM.into()),
                ("position_ned_m", v.clone()),
                ("velocity_ned_mps", v.clone()),
                ("euler_rad", v.clone()),
                ("body_rates_radps", v),
                ("joint_rad", NUM.into()),
                ("joint_rate_radps", NUM.into()),
            ],
        )
    }

    pub fn segments() -> String {
        let seg = r#"{"type":"object","properties":{"start_m":{"type":"array","items":{"type":"number"}},"end_m":{"type":"array","items":{"type":"number"}},"cluster":{"type":"integer"}}}"#;
        object(
            "morphoplan.SegmentsRecord",
            &[
                ("t_s", NUM.into()),
                ("segments", format!(r#"{{"type":"array","items":{seg}}}"#)),
            ],
        )
    }

    pub fn plan() -> String {
        let nums = r#"{"type":"array","items":{"type":"number"}}"#.to_string();
        let v3s = format!(r#"{{"type":"array","items":{}}}"#, vec3());
        object(
            "morphoplan.PlanRecord",
            &[
                ("t_s", NUM.into()),
                ("dt_s", NUM.into()),
                ("position_ned_m", v3s),
                ("yaw_rad", nums.clone()),
                ("joint_rad", nums),
                ("status", r#"{"type":"string"}"#.into()),
                ("solve_time_s", NUM.into()),
                ("feedforward_ned_mps2", vec3().to_string()),
            ],
        )
    }

    pub fn setpoint() -> String {
        let v = vec3().to_string();
        object(
            "morphoplan.SetpointRecord",
            &[
                ("t_s", NUM.into()),
                ("position_ned_m", v.clone()),
                ("velocity_ned_mps", v.clone()),
                ("acceleration_ned_mps2", v),
                ("yaw_rad", NUM.into()),
                ("joint_rad", NUM.into()),
            ],
        )
    }
}
