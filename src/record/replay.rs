//! Open-loop replay of a flight record: perception and the planner re-run on the recorded
//! scans and states, and the new results compared with the recorded ones. Pure: the
//! records come in as a [`FlightLog`], the wall clock (for solve times) as an argument.
//!
//! The planner's time budget is infinite by default (as the simulator's with
//! `sim.wall_clock_budget = false`): with a binding budget the result depends on machine
//! load, without one the planner is deterministic, and a replay with the recorded config
//! reproduces the recorded segments exactly and the recorded plans to rounding.

use super::flight_log::{FlightLog, LoggedCycle};
use super::status_name;
use super::types::PlanRecord;
use crate::config::Config;
use crate::model::ix;
use crate::mpc::{Clock, Planner, PlannerInput, PlannerOutput};
use crate::perception::{Perception, ScanPose, Segment};
use crate::sim::metrics::percentile;
use serde::Serialize;
use std::collections::BTreeMap;

/// How the planner's time budget is set in a replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Budget {
    /// No budget: reproducible (the default).
    #[default]
    Infinite,
    /// `mpc.time_budget_ms` as configured: what the vehicle would have done on this machine.
    Configured,
}

/// How a new plan differs from the recorded one, over the common nodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanDiff {
    /// Largest 3-D position difference over the common nodes, m.
    pub position_max_m: f64,
    /// Mean 3-D position difference over the common nodes, m.
    pub position_mean_m: f64,
    /// Largest joint-angle α difference, rad.
    pub joint_max_rad: f64,
    /// Largest yaw ψ difference, rad.
    pub yaw_max_rad: f64,
}

/// One replayed cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleReport {
    /// Log time of the scan, s.
    pub t_s: f64,
    /// New status (`rejected: …` when the planner refused the input).
    pub status: String,
    /// The recorded status, when the record has a plan for the cycle.
    pub recorded_status: Option<String>,
    /// SQP iterations of the new solve.
    pub sqp_iterations: usize,
    /// Wall-clock time of the new solve, ms.
    pub solve_ms: f64,
    /// Segments the new extraction found.
    pub segments: usize,
    /// Segments the record holds for the cycle.
    pub recorded_segments: Option<usize>,
    /// The new segments equal the recorded ones exactly.
    pub segments_identical: Option<bool>,
    /// Against the recorded plan, when both exist.
    pub plan_diff: Option<PlanDiff>,
}

/// The whole replay at a glance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// Cycles replayed.
    pub cycles: usize,
    /// The file was cut short (no footer): replayed up to the cut.
    pub truncated: bool,
    /// Records skipped as unreadable, and scans skipped at the cut.
    pub skipped_records: usize,
    /// Median solve time, ms.
    pub solve_ms_p50: f64,
    /// 99th-percentile solve time, ms.
    pub solve_ms_p99: f64,
    /// Longest solve, ms.
    pub solve_ms_max: f64,
    /// Mean SQP iterations per cycle.
    pub sqp_iterations_mean: f64,
    /// Most SQP iterations in one cycle.
    pub sqp_iterations_max: usize,
    /// Count of each new status (detail after `:` dropped).
    pub statuses: BTreeMap<String, usize>,
    /// Cycles with both a new and a recorded plan.
    pub plans_compared: usize,
    /// Largest position difference over all compared cycles, m.
    pub plan_position_diff_max_m: f64,
    /// Mean over the compared cycles of their mean position difference, m.
    pub plan_position_diff_mean_m: f64,
    /// Largest joint-angle difference over all compared cycles, rad.
    pub plan_joint_diff_max_rad: f64,
    /// Cycles whose segments differ from the recorded ones in any way.
    pub segments_differing_cycles: usize,
    /// Cycles whose segment count differs from the record's.
    pub segment_count_differing_cycles: usize,
    /// Largest difference in segment count, over all cycles.
    pub segment_count_diff_max: usize,
}

/// The full report (`replay --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// The whole replay at a glance.
    pub summary: ReplaySummary,
    /// What the reader had to skip or assume (cut file, no states), for the user.
    pub notes: Vec<String>,
    /// Every cycle, in order.
    pub cycles: Vec<CycleReport>,
}

/// Replays every cycle of `log` in order with a fresh planner and extractor under `cfg`,
/// planning towards `waypoints_m` [north, east, altitude] (m).
pub fn replay(
    log: &FlightLog,
    cfg: &Config,
    waypoints_m: &[[f64; 3]],
    budget: Budget,
    clock: &dyn Clock,
) -> ReplayReport {
    let mut planner_cfg = cfg.clone();
    if budget == Budget::Infinite {
        planner_cfg.mpc.time_budget_ms = f64::INFINITY;
    }
    let mut planner = Planner::new(&planner_cfg);
    let mut perception = Perception::new(&cfg.perception, &cfg.lidar);
    let cycles: Vec<CycleReport> = log
        .cycles
        .iter()
        .map(|c| replay_cycle(c, &mut perception, &mut planner, waypoints_m, clock))
        .collect();
    let mut notes = log.notes.clone();
    if log.truncated {
        notes.insert(
            0,
            format!(
                "the file was cut short (no footer): replayed the {} cycles before the cut",
                cycles.len()
            ),
        );
    }
    ReplayReport {
        summary: summarize(&cycles, log),
        notes,
        cycles,
    }
}

fn replay_cycle(
    c: &LoggedCycle,
    perception: &mut Perception,
    planner: &mut Planner,
    waypoints_m: &[[f64; 3]],
    clock: &dyn Clock,
) -> CycleReport {
    let state = c.state.to_state();
    let pose = ScanPose {
        p_ned_m: c.state.position_ned_m,
        euler_rad: c.state.euler_rad,
    };
    let segs = perception.segments(&c.scan, &pose, c.state.t_s);
    let out = planner.step(&PlannerInput {
        state,
        segments: &segs,
        reference: waypoints_m,
        time_s: c.state.t_s,
        clock,
    });
    let recorded_segs = c.segments.as_ref().map(|s| &s.segments);
    let (status, sqp_iterations, solve_ms) = match &out {
        Ok(o) => (status_name(&o.status), o.iterations, o.timings.total_ms),
        Err(e) => (format!("rejected: {e}"), 0, 0.0),
    };
    CycleReport {
        t_s: c.t_s,
        status,
        recorded_status: c.plan.as_ref().map(|p| p.status.clone()),
        sqp_iterations,
        solve_ms,
        segments: segs.len(),
        recorded_segments: recorded_segs.map(Vec::len),
        segments_identical: recorded_segs.map(|r| same_segments(r, &segs)),
        plan_diff: match (&out, &c.plan) {
            (Ok(o), Some(p)) => plan_diff(o, p),
            _ => None,
        },
    }
}

/// Exact equality (bit for bit, NaN never occurs in segments).
fn same_segments(a: &[Segment], b: &[Segment]) -> bool {
    a == b
}

/// The difference over the nodes both plans have; None when they share none.
pub fn plan_diff(new: &PlannerOutput, rec: &PlanRecord) -> Option<PlanDiff> {
    let n = new.plan.x.len().min(rec.position_ned_m.len());
    if n == 0 {
        return None;
    }
    let mut d = PlanDiff {
        position_max_m: 0.0,
        position_mean_m: 0.0,
        joint_max_rad: 0.0,
        yaw_max_rad: 0.0,
    };
    for (k, x) in new.plan.x.iter().take(n).enumerate() {
        let p = rec.position_ned_m[k];
        let dp = ((x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2) + (x[2] - p[2]).powi(2)).sqrt();
        d.position_max_m = d.position_max_m.max(dp);
        d.position_mean_m += dp / n as f64;
        if let Some(a) = rec.joint_rad.get(k) {
            d.joint_max_rad = d.joint_max_rad.max((x[ix::ALPHA] - a).abs());
        }
        if let Some(y) = rec.yaw_rad.get(k) {
            d.yaw_max_rad = d.yaw_max_rad.max((x[ix::YAW] - y).abs());
        }
    }
    Some(d)
}

fn summarize(cycles: &[CycleReport], log: &FlightLog) -> ReplaySummary {
    let solve: Vec<f64> = cycles.iter().map(|c| c.solve_ms).collect();
    let diffs: Vec<&PlanDiff> = cycles.iter().filter_map(|c| c.plan_diff.as_ref()).collect();
    let mut statuses = BTreeMap::new();
    for c in cycles {
        let word = c.status.split(':').next().unwrap_or("").to_string();
        *statuses.entry(word).or_insert(0) += 1;
    }
    let count_diff = |c: &CycleReport| c.recorded_segments.map(|r| r.abs_diff(c.segments));
    let n = cycles.len().max(1) as f64;
    ReplaySummary {
        cycles: cycles.len(),
        truncated: log.truncated,
        skipped_records: log.skipped,
        solve_ms_p50: percentile(&solve, 50.0),
        solve_ms_p99: percentile(&solve, 99.0),
        solve_ms_max: percentile(&solve, 100.0),
        sqp_iterations_mean: cycles.iter().map(|c| c.sqp_iterations as f64).sum::<f64>() / n,
        sqp_iterations_max: cycles.iter().map(|c| c.sqp_iterations).max().unwrap_or(0),
        statuses,
        plans_compared: diffs.len(),
        plan_position_diff_max_m: diffs.iter().map(|d| d.position_max_m).fold(0.0, f64::max),
        plan_position_diff_mean_m: diffs.iter().map(|d| d.position_mean_m).sum::<f64>()
            / diffs.len().max(1) as f64,
        plan_joint_diff_max_rad: diffs.iter().map(|d| d.joint_max_rad).fold(0.0, f64::max),
        segments_differing_cycles: cycles
            .iter()
            .filter(|c| c.segments_identical == Some(false))
            .count(),
        segment_count_differing_cycles: cycles
            .iter()
            .filter(|c| count_diff(c).is_some_and(|d| d > 0))
            .count(),
        segment_count_diff_max: cycles.iter().filter_map(count_diff).max().unwrap_or(0),
    }
}
