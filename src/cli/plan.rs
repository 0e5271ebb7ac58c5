//! `morphoplan plan PROBLEM.json [--config FILE] [--repeat N]`: one planning problem, solved
//! N times from the same cold start (every state = the given state, every input = hover).

use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::model::{ix, State, NX};
use morphoplan::mpc::{Planner, PlannerInput, PlannerOutput, WallClock};
use morphoplan::perception::Segment;
use morphoplan::record::status_name;
use morphoplan::sim::metrics::percentile;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The vehicle state as the problem file gives it (configuration frame, NED).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StateJson {
    pub position_ned_m: [f64; 3],
    pub velocity_ned_mps: [f64; 3],
    pub euler_rad: [f64; 3],
    pub body_rates_radps: [f64; 3],
    pub joint_rad: f64,
    pub joint_rate_radps: f64,
}

impl StateJson {
    pub fn to_state(&self) -> State {
        let mut x = [0.0; NX];
        x[0..3].copy_from_slice(&self.position_ned_m);
        x[3..6].copy_from_slice(&self.velocity_ned_mps);
        x[6..9].copy_from_slice(&self.euler_rad);
        x[9..12].copy_from_slice(&self.body_rates_radps);
        x[ix::ALPHA] = self.joint_rad;
        x[ix::ALPHA_DOT] = self.joint_rate_radps;
        x
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceJson {
    waypoints_m: Vec<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Problem {
    state: StateJson,
    #[serde(default)]
    segments: Vec<Segment>,
    reference: ReferenceJson,
}

#[derive(Serialize)]
struct Percentiles {
    p50: f64,
    p99: f64,
    max: f64,
}

#[derive(Serialize)]
struct CostJson {
    tracking: f64,
    control: f64,
    obstacle: f64,
}

#[derive(Serialize)]
struct PlanJson {
    t_s: Vec<f64>,
    position_ned_m: Vec<[f64; 3]>,
    yaw_rad: Vec<f64>,
    joint_rad: Vec<f64>,
    thrust_n: Vec<[f64; 4]>,
    joint_torque_nm: Vec<f64>,
}

#[derive(Serialize)]
struct Output {
    status: String,
    iterations: usize,
    /// Clarabel's interior-point iterations over all the QPs of the solve.
    qp_iterations: u32,
    /// The largest violation of the clearance margin at any node, m (0: none).
    clearance_slack_m: f64,
    repeats: usize,
    solve_ms: Percentiles,
    cost: CostJson,
    plan: PlanJson,
}

fn to_json(out: &PlannerOutput, repeats: usize, times: &[f64]) -> Output {
    let p = &out.plan;
    Output {
        status: status_name(&out.status),
        iterations: out.iterations,
        qp_iterations: out.qp_iterations,
        clearance_slack_m: out.clearance_slack_m,
        repeats,
        solve_ms: Percentiles {
            p50: percentile(times, 50.0),
            p99: percentile(times, 99.0),
            max: percentile(times, 100.0),
        },
        cost: CostJson {
            tracking: out.cost.tracking,
            control: out.cost.control,
            obstacle: out.cost.obstacle,
        },
        plan: PlanJson {
            t_s: p.t_s.clone(),
            position_ned_m: p.x.iter().map(|x| [x[0], x[1], x[2]]).collect(),
            yaw_rad: p.x.iter().map(|x| x[ix::YAW]).collect(),
            joint_rad: p.x.iter().map(|x| x[ix::ALPHA]).collect(),
            thrust_n: p.u.iter().map(|u| [u[0], u[1], u[2], u[3]]).collect(),
            joint_torque_nm: p.u.iter().map(|u| u[4]).collect(),
        },
    }
}

pub fn run(problem: &Path, cfg: &Config, repeat: usize) -> Result<String> {
    let text = std::fs::read_to_string(problem)
        .with_context(|| format!("{}: cannot read", problem.display()))?;
    let pb: Problem = serde_json::from_str(&text)
        .with_context(|| format!("{}: invalid planning problem", problem.display()))?;
    let mut planner = Planner::new(cfg);
    let repeats = repeat.max(1);
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        planner.reset();
        let clock = WallClock::new();
        let input = PlannerInput {
            state: pb.state.to_state(),
            segments: &pb.segments,
            reference: &pb.reference.waypoints_m,
            time_s: 0.0,
            clock: &clock,
        };
        let out = planner
            .step(&input)
            .with_context(|| format!("{}: rejected", problem.display()))?;
        times.push(out.timings.total_ms);
        last = Some(out);
    }
    let out = last.expect("at least one repeat");
    Ok(serde_json::to_string_pretty(&to_json(
        &out, repeats, &times,
    ))?)
}
