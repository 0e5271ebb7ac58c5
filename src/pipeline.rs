//! One planner cycle, the same under `sim`, `sitl`, `run` and the recorder: a scan (body
//! frame) at a vehicle state → [`Perception`]: `SegmentExtractor::extract` (the paper's
//! Algorithm 1) and the recent segments the scan misses → `Planner::step` → the setpoint
//! the follower gets. Pure and synchronous: the clock for the solver's budget is an
//! argument, and nothing here reads a socket, a file or the time.
//!
//! Who may import what: `pipeline` uses `config`, `model`, `perception`, `mpc` and the
//! setpoint type of `link::setpoint`; `sim` and `daemon` use `pipeline`; `pipeline` uses
//! neither of them.

use crate::config::Config;
use crate::link::setpoint::Setpoint;
use crate::model::{ix, State};
use crate::mpc::{Clock, Planner, PlannerError, PlannerInput, PlannerOutput};
use crate::perception::{Perception, Scan, ScanPose, Segment};

/// The planner rate, Hz (one cycle per 100 ms, the paper's MPC rate).
pub const PLANNER_RATE_HZ: f64 = 10.0;

/// One planner cycle's inputs and result: what the recorder writes and the observers see.
#[derive(Debug, Clone)]
pub struct Cycle {
    /// The time of the state the cycle planned from, s (simulated or the daemon's clock).
    pub t_s: f64,
    /// The vehicle state the plan starts at (configuration frame, NED).
    pub state: State,
    /// The scan (body frame) the segments came from.
    pub scan: Scan,
    /// World-frame obstacle segments.
    pub segments: Vec<Segment>,
    /// The planner's output (Err: the input was rejected).
    pub output: Result<PlannerOutput, PlannerError>,
    /// The setpoint sent at the cycle's time (filled in by whoever streams setpoints).
    pub setpoint: Setpoint,
}

/// Perception and planning: runs on the caller's thread (`sim`, `sitl`) or a worker (`run`).
pub struct PlanStage {
    planner: Planner,
    perception: Perception,
    /// Reference waypoints [north, east, altitude]; None: hold where the vehicle first is.
    waypoints: Option<Vec<[f64; 3]>>,
    /// Whether the waypoints were given (else they are the hold point, see [`Self::rehome`]).
    given: bool,
}

impl PlanStage {
    /// `planner_cfg` may differ from `cfg` in its time budget (the simulator's option).
    pub fn new(cfg: &Config, planner_cfg: &Config, waypoints: Option<Vec<[f64; 3]>>) -> Self {
        Self {
            planner: Planner::new(planner_cfg),
            perception: Perception::new(&cfg.perception, &cfg.lidar),
            given: waypoints.is_some(),
            waypoints,
        }
    }

    /// A new OFFBOARD session from state `x`: the planner starts cold (no warm start from
    /// plans made before, for another situation), and without a given reference path the
    /// vehicle holds where it is now (it must not fly back to where it was first seen).
    pub fn rehome(&mut self, x: &State) {
        self.planner.reset();
        self.perception.clear();
        if !self.given {
            self.waypoints = Some(vec![[x[ix::PN], x[ix::PE], -x[ix::PD]]]);
        }
    }

    /// The reference path in use (None until the first cycle, without one given).
    pub fn waypoints(&self) -> Option<&[[f64; 3]]> {
        self.waypoints.as_deref()
    }

    /// One cycle: `scan` (body frame) at state `x` (time `t_s`) → segments → `Planner::step`.
    /// The cycle's setpoint is left at rest at the state; the caller fills in the one it sends.
    pub fn cycle(&mut self, x: State, scan: &Scan, t_s: f64, clock: &dyn Clock) -> Cycle {
        let wps = self
            .waypoints
            .get_or_insert_with(|| vec![[x[ix::PN], x[ix::PE], -x[ix::PD]]]);
        let pose = ScanPose {
            p_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
            euler_rad: [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]],
        };
        let segments = self.perception.segments(scan, &pose, t_s);
        let output = self.planner.step(&PlannerInput {
            state: x,
            segments: &segments,
            reference: wps,
            time_s: t_s,
            clock,
        });
        Cycle {
            t_s,
            state: x,
            scan: scan.clone(),
            segments,
            output,
            setpoint: Setpoint::at_rest(&x),
        }
    }
}

/// A cycle at t = 0 from `x[0]` that converged to the plan `x` (nodes 0.1 s apart, no
/// inputs), with no scan and no segment, for the tests.
#[cfg(test)]
pub(crate) fn converged_cycle(x: Vec<State>) -> Cycle {
    use crate::mpc::{CostSplit, Plan, PlanStatus, Timings};
    Cycle {
        t_s: 0.0,
        state: x[0],
        scan: Scan {
            stamp_s: 0.0,
            angles_rad: Vec::new(),
            ranges_m: Vec::new(),
            quality: None,
        },
        segments: Vec::new(),
        output: Ok(PlannerOutput {
            status: PlanStatus::Converged,
            plan: Plan {
                t_s: (0..x.len()).map(|k| 0.1 * k as f64).collect(),
                u: Vec::new(),
                x,
                feedforward_ned_mps2: [0.0; 3],
            },
            iterations: 1,
            qp_iterations: 10,
            timings: Timings::default(),
            cost: CostSplit::default(),
            stationarity: 0.0,
            feasibility: 0.0,
            clearance_slack_m: 0.0,
            references: Vec::new(),
        }),
        setpoint: Setpoint::default(),
    }
}
