//! `Planner::step`: the one boundary between the planner and the rest of the program.
//!
//! Each cycle: validate the input; warm start from the previous plan shifted by the elapsed
//! stages (cold start: every state = the measured state, every input = hover, as the acados
//! yardstick); build the references; run the SQP under the time budget. A failed
//! or unusable solve flies the previous plan shifted; after K consecutive failures a braking and
//! hold plan. The output is always finite, and nothing here panics on any input.

use super::disturbance::DisturbanceEstimator;
use super::escape::Escape;
use super::ocp::{CostSplit, Ocp};
use super::qp::QpData;
use super::sqp::{Deadline, Sqp, SqpReport, SqpSettings, SqpStatus};
use super::Clock;
use crate::config::Config;
use crate::model::{hover_input, ix, Input, State, VehicleParams, NU, NX};
use crate::perception::Segment;
use crate::reference::{Cycle, Path, ReferenceBuilder, StageRef};

/// What the planner is given each cycle.
pub struct PlannerInput<'a> {
    /// The state estimate (configuration frame, NED).
    pub state: State,
    /// Obstacle segments in the world frame.
    pub segments: &'a [Segment],
    /// Reference waypoints [north, east, altitude], m.
    pub reference: &'a [[f64; 3]],
    /// Time of the state estimate, s (monotonic).
    pub time_s: f64,
    /// Wall clock for the time budget and the phase timings.
    pub clock: &'a dyn Clock,
}

/// How a cycle ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum PlanStatus {
    /// The KKT tolerances were met.
    Converged,
    /// The part flown before the next cycle stopped changing; the next cycle refines the rest.
    Settled,
    /// The iteration cap (cold or warm), or a line search without descent, ended the solve.
    MaxIterations,
    /// The wall-clock budget (`mpc.time_budget_ms`) ended the solve.
    TimeBudget,
    /// The QP (or the solve) failed; the previous plan, shifted, is flown.
    QpFailed {
        /// What failed, or why the iterate could not be flown.
        error: String,
    },
    /// K consecutive failures, or a failure with no previous plan: a braking/hold plan.
    Fallback {
        /// Why the planner fell back.
        reason: String,
    },
    /// No plan keeps the clearance margin: the previous plan and the braking plan both run
    /// deeper into it than this cycle's own (dynamically consistent) iterate, which the
    /// constrained solve drove as far out as it could; that iterate is flown.
    LeastDeep {
        /// How deep each plan runs into the margin, and why the solve was not accepted.
        reason: String,
    },
}

impl PlanStatus {
    /// A new optimized plan came out of this cycle.
    pub fn is_success(&self) -> bool {
        matches!(
            self,
            Self::Converged | Self::Settled | Self::MaxIterations | Self::TimeBudget
        )
    }
}

/// Invalid input: rejected, and the next valid input is planned normally.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerError {
    /// A state component is NaN or infinite.
    #[error("state component {index} is not finite")]
    NonFiniteState {
        /// Which component ([`crate::model::ix`]).
        index: usize,
    },
    /// The reference path cannot be used.
    #[error("invalid reference: {0}")]
    Reference(#[from] crate::reference::ReferenceError),
    /// The input's time is NaN or infinite.
    #[error("time {0} is not finite")]
    NonFiniteTime(f64),
}

/// The planned trajectory: N + 1 states and N inputs at `t_s[k]` = time + k·dt.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Time of each node, s.
    pub t_s: Vec<f64>,
    /// States x_0 … x_N (configuration frame, NED).
    pub x: Vec<State>,
    /// Inputs u_0 … u_{N−1}: rotor thrusts, N, and joint torque, N·m.
    pub u: Vec<Input>,
    /// Acceleration the follower adds to the plan's own to fly it (north, east, down), m/s²:
    /// the estimated disturbance, opposed ([`super::disturbance`]); zero without one.
    pub feedforward_ned_mps2: [f64; 3],
}

/// Wall-clock time per phase, ms.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Timings {
    /// Building the position, yaw and joint references.
    pub reference_ms: f64,
    /// Linearizing dynamics, cost and clearance rows, over all SQP iterations.
    pub linearize_ms: f64,
    /// Solving the QPs.
    pub qp_ms: f64,
    /// Line searches.
    pub line_search_ms: f64,
    /// The whole cycle, from input to output.
    pub total_ms: f64,
}

/// The result of one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerOutput {
    /// How the cycle ended.
    pub status: PlanStatus,
    /// The plan to fly: the new one, the previous one shifted, or a braking plan.
    pub plan: Plan,
    /// SQP iterations this cycle (of both starts when a second start ran).
    pub iterations: usize,
    /// Clarabel's interior-point iterations over all of them.
    pub qp_iterations: u32,
    /// Time per phase.
    pub timings: Timings,
    /// The plan's cost by part (tracking, control, obstacle).
    pub cost: CostSplit,
    /// KKT stationarity ‖∇f + Jᵀλ‖∞ at the returned iterate with the last QP's multipliers
    /// (∞ before a QP was solved).
    pub stationarity: f64,
    /// Largest dynamics defect of the returned iterate (SI units).
    pub feasibility: f64,
    /// The largest violation of the clearance margin at any node of the new plan, m: > 0 when
    /// a clearance slack stayed active (the measured state was already inside the margin, or
    /// the solve stopped early); 0 without clearance constraints.
    pub clearance_slack_m: f64,
    /// The references the plan tracked.
    pub references: Vec<StageRef>,
}

/// The planner and all its buffers, built once from the config.
pub struct Planner {
    ocp: Ocp,
    sqp: Sqp,
    refs: ReferenceBuilder,
    stage_refs: Vec<StageRef>,
    x: Vec<State>,
    u: Vec<Input>,
    /// The plan flown last cycle, shifted to this one: what a failed cycle flies.
    prev_x: Vec<State>,
    prev_u: Vec<Input>,
    have_plan: bool,
    cold_next: bool,
    last_time_s: f64,
    failures: usize,
    fallback_after: usize,
    brake_decel_mps2: f64,
    brake_decel_max_mps2: f64,
    brake_reaction_s: f64,
    budget_s: f64,
    /// Interior-point iterations a cycle may spend (`mpc.cycle_qp_iterations`; u32::MAX: none).
    qp_budget: u32,
    path: Option<(Vec<[f64; 3]>, Path)>,
    failed_qp: Option<QpData>,
    prm: VehicleParams,
    /// Lateral second starts when stalled ([`Escape`]); None: off.
    escape: Option<Escape>,
    /// The nominal solve, kept while a second start runs.
    nominal_x: Vec<State>,
    nominal_u: Vec<Input>,
    /// An iterate not yet fit to fly (its defect too large when the cap stopped it): the next
    /// cycle carries on from it rather than from the plan flown meanwhile.
    carry_x: Vec<State>,
    carry_u: Vec<Input>,
    carry: bool,
    /// The braking plan being flown since the first fallback of a run of failures, and the
    /// time of its node 0: later failures fly it on to its stopping point instead of braking
    /// anew from wherever the vehicle has drifted (re-anchored at the vehicle each cycle, a
    /// follower's integrator walked it along at 0.1 m/s into a pillar).
    hold_x: Vec<State>,
    hold_u: Vec<Input>,
    hold_since_s: Option<f64>,
    /// The horizontal disturbance estimate fed forward to the follower; None: off.
    disturbance: Option<DisturbanceEstimator>,
}

impl Planner {
    /// The planner for `cfg`: the OCP, the QP sparsity and the Clarabel solver built once.
    pub fn new(cfg: &Config) -> Self {
        let prm = VehicleParams::from(&cfg.vehicle);
        let m = &cfg.mpc;
        let ocp = Ocp::new(&prm, m, &cfg.cost, &cfg.safety);
        let settings = SqpSettings {
            max_iterations: m.max_sqp_iterations,
            warm_iterations: m.warm_sqp_iterations,
            settle_tol: m.settle_tol,
            // What the follower flies of this plan before the next one replaces it: one
            // period (a stage) plus the setpoint lead, and the node after.
            settle_nodes: ((m.dt_s + cfg.link.setpoint_lead_s) / m.dt_s).ceil() as usize + 1,
            stationarity_tol: m.stationarity_tol,
            feasibility_tol: m.feasibility_tol,
            acceptable_feasibility_tol: m.acceptable_feasibility_tol,
            acceptable_clearance_violation_m: m.acceptable_clearance_violation_m,
            levenberg: m.levenberg_marquardt,
            qp_max_iterations: m.qp_max_iterations,
            qp_tolerance: m.qp_tolerance,
        };
        let sqp = Sqp::new(&ocp, settings);
        let n = m.horizon_steps;
        Self {
            refs: ReferenceBuilder::new(&cfg.reference, &prm, m.dt_s),
            stage_refs: Vec::with_capacity(n + 1),
            x: vec![[0.0; NX]; n + 1],
            u: vec![[0.0; NU]; n],
            prev_x: vec![[0.0; NX]; n + 1],
            prev_u: vec![[0.0; NU]; n],
            have_plan: false,
            cold_next: false,
            last_time_s: 0.0,
            failures: 0,
            fallback_after: cfg.safety.fallback_after_failures,
            brake_decel_mps2: cfg.safety.brake_decel_mps2,
            brake_decel_max_mps2: cfg.safety.brake_decel_max_mps2,
            brake_reaction_s: cfg.safety.brake_reaction_s,
            budget_s: m.time_budget_ms / 1000.0,
            qp_budget: if m.cycle_qp_iterations == 0 {
                u32::MAX
            } else {
                m.cycle_qp_iterations
            },
            path: None,
            failed_qp: None,
            prm,
            escape: m.stall_escape.then(Escape::default),
            nominal_x: vec![[0.0; NX]; n + 1],
            nominal_u: vec![[0.0; NU]; n],
            carry_x: vec![[0.0; NX]; n + 1],
            carry_u: vec![[0.0; NU]; n],
            carry: false,
            hold_x: vec![[0.0; NX]; n + 1],
            hold_u: vec![[0.0; NU]; n],
            hold_since_s: None,
            disturbance: m.disturbance_feedforward.then(|| {
                DisturbanceEstimator::new(
                    m.disturbance_time_constant_s,
                    m.disturbance_max_mps2,
                    cfg.vehicle.gravity_mps2,
                )
            }),
            ocp,
            sqp,
        }
    }

    /// Forgets the previous plan: the next step is a cold start.
    pub fn reset(&mut self) {
        self.refs.reset();
        self.have_plan = false;
        self.failures = 0;
        self.hold_since_s = None;
        if let Some(d) = self.disturbance.as_mut() {
            d.reset();
        }
    }

    /// The data of the last QP that failed, for writing it out (the core does no I/O).
    pub fn take_failed_qp(&mut self) -> Option<QpData> {
        self.failed_qp.take()
    }

    /// Plans one cycle.
    ///
    /// # Errors
    /// A non-finite state or time, or an empty or non-finite reference: nothing is planned,
    /// the planner's memory is untouched, and the next valid input is planned normally.
    pub fn step(&mut self, input: &PlannerInput) -> Result<PlannerOutput, PlannerError> {
        let t_start = input.clock.now_s();
        if let Some(index) = input.state.iter().position(|v| !v.is_finite()) {
            return Err(PlannerError::NonFiniteState { index });
        }
        if !input.time_s.is_finite() {
            return Err(PlannerError::NonFiniteTime(input.time_s));
        }
        self.update_path(input.reference)?;
        let push = self
            .disturbance
            .as_mut()
            .map_or([0.0; 2], |d| d.update(&input.state, input.time_s));
        let warm = self.warm_start(&input.state, input.time_s);
        let path = &self.path.as_ref().expect("set by update_path").1;
        let guess = warm.then_some(&self.x[..]);
        let cycle = Cycle {
            path,
            x0: &input.state,
            guess,
            segments: input.segments,
            time_s: input.time_s,
        };
        self.refs
            .build(&cycle, self.ocp.n + 1, &mut self.stage_refs);
        self.ocp.obstacle.set_segments(input.segments);
        if let Some(c) = self.ocp.clearance.as_mut() {
            c.set_segments(input.segments, [input.state[ix::PN], input.state[ix::PE]]);
        }
        let t_ref = input.clock.now_s();
        let deadline = t_start + self.budget_s;
        let deadline = Deadline {
            clock: input.clock,
            at_s: deadline,
            warm,
            qp_iterations: self.qp_budget,
        };
        let mut rep = self.sqp.solve(
            &mut self.ocp,
            &input.state,
            &self.stage_refs,
            &mut self.x,
            &mut self.u,
            deadline,
        );
        let stalled = Escape::stalled(path, &input.state, &self.x, &self.stage_refs);
        if stalled && rep.acceptable && self.escape.is_some() && rep.qp_iterations < self.qp_budget
        {
            rep = self.second_start(&input.state, deadline, rep);
        }
        let finite = self
            .x
            .iter()
            .flatten()
            .chain(self.u.iter().flatten())
            .all(|v| v.is_finite());
        // An unfinished iterate warm-starts the next cycle only after a good cycle: carried on
        // from failure to failure, four warm iterations a cycle never caught up with the
        // moving problem (forest_5, 3 cm noise, seed 7: 101 failures in a row, the vehicle
        // held for 46 s), where a cold start under the cold cap converges.
        self.carry = finite
            && !rep.acceptable
            && !matches!(rep.status, SqpStatus::QpFailed(_))
            && self.failures == 0;
        if self.carry {
            self.carry_x.copy_from_slice(&self.x);
            self.carry_u.copy_from_slice(&self.u);
        }
        let status = match (&rep.status, rep.acceptable && finite) {
            (SqpStatus::Converged, true) => PlanStatus::Converged,
            (SqpStatus::Settled, true) => PlanStatus::Settled,
            (SqpStatus::MaxIterations, true) => PlanStatus::MaxIterations,
            (SqpStatus::TimeBudget, true) => PlanStatus::TimeBudget,
            (SqpStatus::QpFailed(e), _) => {
                self.fail(warm, &input.state, input.time_s, e.to_string(), false)
            }
            (s, _) => {
                let consistent =
                    finite && rep.feasibility <= self.sqp.settings.acceptable_feasibility_tol;
                let why = format!(
                    "{s:?} with dynamics defect {:.2e}, {:.3} m inside the clearance margin",
                    rep.feasibility, rep.clearance_slack_m
                );
                self.fail(warm, &input.state, input.time_s, why, consistent)
            }
        };
        if status.is_success() {
            self.failures = 0;
            self.hold_since_s = None;
        }
        self.have_plan = true;
        self.last_time_s = input.time_s;
        let t_end = input.clock.now_s();
        let ms = |s: f64| s * 1000.0;
        Ok(PlannerOutput {
            plan: Plan {
                t_s: (0..=self.ocp.n)
                    .map(|k| input.time_s + k as f64 * self.ocp.dt_s)
                    .collect(),
                x: self.x.clone(),
                u: self.u.clone(),
                feedforward_ned_mps2: [-push[0], -push[1], 0.0],
            },
            status,
            iterations: rep.iterations,
            qp_iterations: rep.qp_iterations,
            timings: Timings {
                reference_ms: ms(t_ref - t_start),
                linearize_ms: ms(rep.times.linearize_s),
                qp_ms: ms(rep.times.qp_s),
                line_search_ms: ms(rep.times.line_search_s),
                total_ms: ms(t_end - t_start),
            },
            cost: if finite {
                rep.cost
            } else {
                CostSplit::default()
            },
            stationarity: rep.stationarity,
            feasibility: rep.feasibility,
            clearance_slack_m: rep.clearance_slack_m,
            references: self.stage_refs.clone(),
        })
    }

    /// Solves the cycle again from the nominal plan shifted sideways ([`Escape`]) and keeps
    /// whichever has the lower objective (cost plus clearance penalty); the report counts
    /// both solves' iterations and times.
    fn second_start(&mut self, x0: &State, deadline: Deadline, nominal: SqpReport) -> SqpReport {
        let Some(escape) = self.escape.as_mut() else {
            return nominal;
        };
        self.nominal_x.copy_from_slice(&self.x);
        self.nominal_u.copy_from_slice(&self.u);
        escape.shift(&self.stage_refs, &mut self.x);
        self.ocp.bounds.clamp(&mut self.x, &mut self.u);
        // A second start is a warm solve (one cap) from the shifted plan.
        let stop = Deadline {
            warm: true,
            qp_iterations: deadline.qp_iterations.saturating_sub(nominal.qp_iterations),
            ..deadline
        };
        let second = self.sqp.solve(
            &mut self.ocp,
            x0,
            &self.stage_refs,
            &mut self.x,
            &mut self.u,
            stop,
        );
        let penalty = self
            .ocp
            .clearance
            .as_ref()
            .map_or(0.0, |c| c.params().penalty);
        let score = |r: &SqpReport| r.cost.total() + penalty * r.clearance_slack_m;
        let better = second.acceptable
            && !matches!(second.status, SqpStatus::QpFailed(_))
            && score(&second) < score(&nominal) - 1e-9;
        let (mut kept, other) = if better {
            (second, nominal)
        } else {
            self.x.copy_from_slice(&self.nominal_x);
            self.u.copy_from_slice(&self.nominal_u);
            (nominal, second)
        };
        kept.iterations += other.iterations;
        kept.qp_iterations += other.qp_iterations;
        kept.times.linearize_s += other.times.linearize_s;
        kept.times.qp_s += other.times.qp_s;
        kept.times.line_search_s += other.times.line_search_s;
        kept
    }

    fn update_path(&mut self, wps: &[[f64; 3]]) -> Result<(), PlannerError> {
        if self.path.as_ref().is_some_and(|(w, _)| w.as_slice() == wps) {
            return Ok(());
        }
        let p = Path::new(wps, self.refs.speeds())?;
        self.path = Some((wps.to_vec(), p));
        Ok(())
    }

    /// Shifts the previous plan by the elapsed stages (true), or lays the cold guess (false).
    fn warm_start(&mut self, x0: &State, t_s: f64) -> bool {
        let n = self.ocp.n;
        let shift = ((t_s - self.last_time_s) / self.ocp.dt_s).round();
        let warm = self.have_plan && !self.cold_next && shift >= 0.0 && shift <= n as f64;
        self.cold_next = false;
        if warm {
            let s = shift as usize;
            shift_plan(&mut self.x, &mut self.u, s, &self.ocp.disc);
            self.prev_x.copy_from_slice(&self.x);
            self.prev_u.copy_from_slice(&self.u);
            self.prev_x[0] = *x0;
            self.ocp.bounds.clamp(&mut self.prev_x, &mut self.prev_u);
            if self.carry {
                self.x.copy_from_slice(&self.carry_x);
                self.u.copy_from_slice(&self.carry_u);
                shift_plan(&mut self.x, &mut self.u, s, &self.ocp.disc);
            }
        } else {
            self.x.fill(*x0);
            self.u.fill(hover_input(&self.prm));
        }
        self.x[0] = *x0;
        if !self
            .x
            .iter()
            .flatten()
            .chain(self.u.iter().flatten())
            .all(|v| v.is_finite())
        {
            self.x.fill(*x0);
            self.u.fill(hover_input(&self.prm));
        }
        self.ocp.bounds.clamp(&mut self.x, &mut self.u);
        warm
    }

    /// A failed cycle: fly the shifted previous plan, or brake and hold after K failures.
    /// `consistent`: this cycle's iterate has an acceptable dynamics defect, so it may be
    /// flown when every other plan goes deeper into the clearance margin.
    fn fail(
        &mut self,
        warm: bool,
        x0: &State,
        t_s: f64,
        error: String,
        consistent: bool,
    ) -> PlanStatus {
        self.failed_qp = Some(self.sqp.qp.data());
        self.failures += 1;
        // The previous plan is flown again only while the part of it that can still be flown
        // before the braking plan takes over (K cycles and the setpoint lead) stays clear of
        // what this cycle's scan shows; a plan the new segments cut through is not flown.
        let reach = (self.sqp.settings.settle_nodes + self.fallback_after).min(self.ocp.n);
        let prev_clear = warm
            && self
                .sqp
                .clearance_acceptable(&self.ocp, x0, &self.prev_x[..=reach]);
        if warm && prev_clear && self.failures < self.fallback_after {
            self.x.copy_from_slice(&self.prev_x);
            self.u.copy_from_slice(&self.prev_u);
            return PlanStatus::QpFailed { error };
        }
        // The braking plan knows nothing of obstacles: where it runs into the margin (an
        // obstacle seen late, at speed) and this cycle's iterate, which the constrained solve
        // pushed out as far as it could, runs less deep, the iterate is flown instead. Both
        // are judged over the whole horizon: the braking plan's depth is where it stops.
        // Measured: with 3 cm range noise a pillar that reappeared 1 m ahead at 1.5 m/s had
        // the braking plan fly 0.2 m into it while the iterate ran 0.02 m into the pillar.
        let iterate_depth = if consistent {
            self.ocp.clearance_slack_m(&self.x)
        } else {
            f64::INFINITY
        };
        self.nominal_x.copy_from_slice(&self.x);
        self.nominal_u.copy_from_slice(&self.u);
        self.fly_hold(x0, t_s);
        let brake_depth = self.ocp.clearance_slack_m(&self.x);
        if brake_depth > 0.0 && iterate_depth < brake_depth {
            self.x.copy_from_slice(&self.nominal_x);
            self.u.copy_from_slice(&self.nominal_u);
            // Braking starts afresh from wherever this plan leads; the iterate warm-starts
            // the next cycle.
            self.hold_since_s = None;
            self.carry = false;
            return PlanStatus::LeastDeep {
                reason: format!(
                    "the braking plan runs {brake_depth:.3} m into the clearance margin, \
                     this plan {iterate_depth:.3} m; {error}"
                ),
            };
        }
        // The braking plan is not dynamically consistent: warm-starting from it would hand
        // the SQP large defects, so the next cycle carries on from the unfinished iterate, or
        // else starts cold.
        self.cold_next = !self.carry;
        let why = if !warm {
            format!("no previous plan; {error}")
        } else if !prev_clear {
            format!("the previous plan runs into the clearance margin; {error}")
        } else {
            format!("{} consecutive failures; last: {error}", self.failures)
        };
        PlanStatus::Fallback { reason: why }
    }

    /// Flies the braking plan: the one already being flown, on from where it has got to, or
    /// a new one from the measured state.
    fn fly_hold(&mut self, x0: &State, t_s: f64) {
        let elapsed = self
            .hold_since_s
            .map(|t0| ((t_s - t0) / self.ocp.dt_s).round());
        match elapsed {
            Some(k) if k >= 0.0 => {
                let k = k as usize;
                shift_plan(
                    &mut self.hold_x,
                    &mut self.hold_u,
                    k.min(self.ocp.n),
                    &self.ocp.disc,
                );
                // Past its end the plan is at rest at its stopping point: the shift's model
                // step from a hover input keeps it there.
                self.hold_since_s = Some(t_s);
                self.x.copy_from_slice(&self.hold_x);
                self.u.copy_from_slice(&self.hold_u);
                self.x[0] = *x0;
            }
            _ => {
                self.hold_plan(x0);
                self.hold_x.copy_from_slice(&self.x);
                self.hold_u.copy_from_slice(&self.u);
                self.hold_since_s = Some(t_s);
            }
        }
    }

    /// Brake at `brake_decel_mps2` against the velocity, then hold; yaw and joint angle held
    /// (never unfold inside a slot), level attitude, hover inputs.
    ///
    /// The horizontal acceleration the measured tilt gives (a₀ = −g z_h / z_d, the body z
    /// axis z, altitude held) does not vanish when braking starts: the autopilot must turn
    /// the vehicle first. It is taken to fade linearly over `brake_reaction_s` on top of the
    /// braking, so the plan stops where the vehicle will. Measured: at 0.6 m/s and +2.2 m/s²
    /// towards a pillar, a braking plan that ignored a₀ stopped 0.12 m short of where the
    /// vehicle did, and the vehicle's prop touched the pillar past the held point.
    ///
    /// Where braking at `brake_decel_mps2` runs deeper into the clearance margin of the seen
    /// segments than the measured state is, it brakes harder, ×1.5 a step up to
    /// `brake_decel_max_mps2`. Measured on a random forest: at 1.1 m/s with a pillar 0.5 m
    /// ahead, the gentle plan braked through the pillar and the vehicle followed it in.
    fn hold_plan(&mut self, x0: &State) {
        let start = self.ocp.clearance.as_ref().map_or(0.0, |c| c.violation(x0));
        let max = self.brake_decel_max_mps2.max(self.brake_decel_mps2);
        let mut decel = self.brake_decel_mps2;
        // ×1.5 from any positive start reaches any maximum the config allows well within
        // the step cap; the cap only bounds the loop.
        for _ in 0..32 {
            self.braking_line(x0, decel);
            let depth = self.ocp.clearance_slack_m(&self.x);
            if depth <= start + 1e-3 || decel >= max {
                break;
            }
            decel = (decel * 1.5).min(max);
        }
        // Where the line still ends inside the margin (the vehicle drifted there, or it
        // brakes towards a face it cannot stop short of), each node is moved the shortest
        // way out, so the point held is clear. Measured: a gust drifted a folded vehicle into
        // narrow_window's slot side and the held point, 0.11 m off the slot's centre, kept
        // its arm in the wall for 30 s.
        if let Some(c) = self.ocp.clearance.as_ref() {
            for xk in self.x.iter_mut().skip(1) {
                c.push_out(xk, MAX_HOLD_SHIFT_M);
            }
        }
    }

    /// The braking line at `decel` from `x0` (see [`Self::hold_plan`]), into `self.x`/`self.u`.
    fn braking_line(&mut self, x0: &State, decel: f64) {
        const SUBSTEPS: usize = 20;
        let decel = decel.max(0.0);
        let a0 = tilt_acceleration(x0, self.prm.gravity_mps2);
        let tau = self.brake_reaction_s;
        let alpha = x0[ix::ALPHA].clamp(0.0, self.prm.joint_max_rad);
        let mut p = [x0[ix::PN], x0[ix::PE], x0[ix::PD]];
        let mut v = [x0[ix::VN], x0[ix::VE], x0[ix::VD]];
        let h = self.ocp.dt_s / SUBSTEPS as f64;
        let mut t = 0.0;
        for (k, xk) in self.x.iter_mut().enumerate() {
            if k > 0 {
                for _ in 0..SUBSTEPS {
                    // Over one substep: the fading tilt term (its mean over the substep) and
                    // the braking term against the velocity, exact for a constant direction;
                    // a speed the braking removes within the substep stops there.
                    let fade = |t: f64| {
                        if tau > 0.0 {
                            (1.0 - t / tau).max(0.0)
                        } else {
                            0.0
                        }
                    };
                    let w = 0.5 * (fade(t) + fade(t + h));
                    let a_res = a0.map(|a| a * w);
                    let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if speed > 0.0 && speed <= decel * h {
                        let ts = speed / decel;
                        for i in 0..3 {
                            p[i] += 0.5 * v[i] * ts + 0.5 * a_res[i] * h * h;
                            v[i] = a_res[i] * h;
                        }
                    } else {
                        let brake: [f64; 3] = if speed > 0.0 {
                            std::array::from_fn(|i| -decel * v[i] / speed)
                        } else {
                            [0.0; 3]
                        };
                        for i in 0..3 {
                            let a = brake[i] + a_res[i];
                            p[i] += v[i] * h + 0.5 * a * h * h;
                            v[i] += a * h;
                        }
                    }
                    t += h;
                }
            }
            let mut s = [0.0; NX];
            s[..3].copy_from_slice(&p);
            s[3..6].copy_from_slice(&v);
            s[ix::YAW] = x0[ix::YAW];
            s[ix::ALPHA] = alpha;
            *xk = s;
        }
        self.x[0] = *x0;
        self.u.fill(hover_input(&self.prm));
    }
}

/// The horizontal acceleration the tilt of `x` gives with altitude held: −g z_h / z_d for
/// the body z axis z in NED (zero when tilted past 60°, where that no longer holds).
fn tilt_acceleration(x: &State, g: f64) -> [f64; 3] {
    let z = crate::model::dynamics::body_z_ned(x);
    if z[2] < 0.5 {
        return [0.0; 3];
    }
    [-g * z[0] / z[2], -g * z[1] / z[2], 0.0]
}

/// How far the braking plan's nodes may be moved out of the clearance margin, m: about the
/// vehicle's folded half-length, beyond which the margin was not a drift but a wrong map.
const MAX_HOLD_SHIFT_M: f64 = 0.3;

/// Shifts a plan by `s` stages: stage k becomes stage k + s of the old one; past the old
/// horizon the last input is held and the model integrated.
fn shift_plan(x: &mut [State], u: &mut [Input], s: usize, disc: &crate::model::Discretizer) {
    let n = u.len();
    let last_u = u[n - 1];
    x.rotate_left(s.min(n));
    u.rotate_left(s % n);
    for k in (n - s.min(n))..n {
        u[k] = last_u;
    }
    for k in (n + 1 - s.min(n))..=n {
        x[k] = disc.step(&x[k - 1], &last_u);
    }
}
