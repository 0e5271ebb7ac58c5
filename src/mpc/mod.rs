//! The nonlinear MPC: a Gauss–Newton SQP over the 14-state model whose QP subproblems
//! Clarabel solves (paper Section III, docs/ARCHITECTURE.md §4).

pub mod clearance;
pub mod disturbance;
pub mod escape;
pub mod ocp;
pub mod planner;
pub mod qp;
pub mod sqp;

pub use ocp::{Bounds, CostSplit, Ocp};
pub use planner::{Plan, PlanStatus, Planner, PlannerError, PlannerInput, PlannerOutput, Timings};

/// A monotonic clock, in seconds. The core never reads the time itself: the caller passes a
/// clock in, so tests can run the time budget deterministically.
pub trait Clock {
    /// The time now, s, on a monotonic scale of the clock's own.
    fn now_s(&self) -> f64;
}

/// The process's monotonic clock (`std::time::Instant`), for the shell.
#[derive(Debug, Clone, Copy)]
pub struct WallClock(std::time::Instant);

impl WallClock {
    /// A clock whose zero is now.
    pub fn new() -> Self {
        Self(std::time::Instant::now())
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now_s(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}
