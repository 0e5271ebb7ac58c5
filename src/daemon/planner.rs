//! The planner on its own std thread: jobs (a state and the newest scan) in, finished cycles
//! out. The core stays synchronous; the thread gives the link's task a planner that never
//! blocks it. A panic in the planner closes the results channel, which the shell sees as a
//! fault.

use crate::model::State;
use crate::mpc::{Clock, WallClock};
use crate::perception::Scan;
use crate::pipeline::{Cycle, PlanStage};
use std::sync::Arc;
use std::thread::JoinHandle;
use tokio::sync::mpsc;

/// One planning job.
#[derive(Debug, Clone)]
pub struct Job {
    /// The measured state.
    pub state: State,
    /// Time of the state on the daemon's clock, s.
    pub t_s: f64,
    /// The newest revolution (body frame).
    pub scan: Arc<Scan>,
    /// When the revolution arrived on the daemon's clock, s.
    pub scan_received_s: f64,
    /// A new OFFBOARD session began (or the planner is stuck in its fallback): start the
    /// planner cold, and without a reference path hold where the vehicle is now.
    pub new_session: bool,
}

/// A finished job.
pub struct Done {
    /// The cycle the job gave.
    pub cycle: Cycle,
    /// When its revolution arrived, s (for the scan-to-setpoint latency).
    pub scan_received_s: f64,
}

/// What plans (the pipeline, or a stand-in in tests).
pub trait PlanWorker: Send + 'static {
    /// Plans one job: the scan into segments, then `Planner::step`.
    fn plan(&mut self, job: &Job, clock: &dyn Clock) -> Cycle;
}

impl PlanWorker for PlanStage {
    fn plan(&mut self, job: &Job, clock: &dyn Clock) -> Cycle {
        if job.new_session {
            self.rehome(&job.state);
        }
        self.cycle(job.state, &job.scan, job.t_s, clock)
    }
}

/// The running planner thread.
pub struct PlannerThread {
    jobs: Option<std::sync::mpsc::Sender<Job>>,
    /// Finished jobs, in order.
    pub results: mpsc::UnboundedReceiver<Done>,
    handle: Option<JoinHandle<()>>,
}

impl PlannerThread {
    /// Starts `worker` on a thread named "planner".
    ///
    /// # Errors
    /// When the OS refuses a thread.
    pub fn spawn(mut worker: impl PlanWorker) -> std::io::Result<Self> {
        let (job_tx, job_rx) = std::sync::mpsc::channel::<Job>();
        let (res_tx, res_rx) = mpsc::unbounded_channel();
        let handle = std::thread::Builder::new()
            .name("planner".into())
            .spawn(move || {
                // The solve budget on the planner's own clock; the job's time is the link's.
                let clock = WallClock::new();
                for job in job_rx {
                    let cycle = worker.plan(&job, &clock);
                    let done = Done {
                        cycle,
                        scan_received_s: job.scan_received_s,
                    };
                    if res_tx.send(done).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self {
            jobs: Some(job_tx),
            results: res_rx,
            handle: Some(handle),
        })
    }

    /// Hands a job over; false when the thread is gone.
    pub fn submit(&self, job: Job) -> bool {
        self.jobs.as_ref().is_some_and(|j| j.send(job).is_ok())
    }

    /// Closes the job channel; the thread ends after its current job.
    pub fn close(&mut self) -> Option<JoinHandle<()>> {
        self.jobs = None;
        self.handle.take()
    }
}
