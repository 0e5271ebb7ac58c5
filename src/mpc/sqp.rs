//! Gauss–Newton SQP over the multiple-shooting OCP (paper Section III-B/F;
//! docs/ARCHITECTURE.md §4, "The OCP and the SQP").
//!
//! Each iteration: (1) linearize the dynamics (exact RK4 Jacobians), the cost (Gauss–Newton
//! for the least-squares terms, clipped exact obstacle Hessian, Levenberg–Marquardt term) and
//! the clearance rows; (2) stop if the KKT residual of the current iterate, measured with the
//! last QP's multipliers, is within tolerance; (3) solve the QP with Clarabel; (4) globalize
//! with a backtracking line search on the ℓ1 merit φ(z) = f(z) + ρ‖c(z)‖₁ + ρ_s V(z), whose
//! penalty ρ tracks the QP's dynamics multipliers (ρ ≥ 1.1‖λ‖∞ makes the QP step a descent
//! direction of φ) and V is the clearance violation; (5) stop when the step no longer moves the
//! part of the plan flown before the next cycle. Input and state bounds are linear, so every
//! step length in [0, 1] keeps them. A warm solve has its own, smaller iteration cap: one or
//! two QPs a cycle refine a plan that the next cycle's warm start carries on (real-time
//! iteration).

use super::clearance::Row;
use super::ocp::{CostSplit, Ocp};
use super::qp::{u_off, x_off, Qp, QpError, QpShape};
use super::Clock;
use crate::model::{ix, Input, Linearization, State, NU, NX};
use crate::reference::StageRef;

/// The states whose change decides whether the flown part settled: position, yaw, joint.
const SETTLE_STATES: [usize; 5] = [ix::PN, ix::PE, ix::PD, ix::YAW, ix::ALPHA];

/// Step lengths tried: 1, 1/2, … 1/128.
const LINE_SEARCH_TRIES: usize = 8;

/// The largest Levenberg–Marquardt damping the adaptation reaches.
const MAX_DAMPING: f64 = 10.0;

/// Levenberg–Marquardt adaptation, a trust region in effect: after a full step the damping
/// `lm` relaxes fourfold towards the configured `levenberg`; after a shortened or rejected
/// step (`step` below 1 or None) the QP's quadratic model overreached, so the next QP is
/// damped eight times harder (from at least 1e-8, at most `MAX_DAMPING`). Measured in closed
/// loop: with a fixed 1e-4, full steps on a poor warm start raised the merit 15-fold and the
/// line search crawled at step 1/32 for 20 iterations.
fn next_damping(lm: f64, levenberg: f64, step: Option<f64>) -> f64 {
    match step {
        Some(a) if a >= 1.0 => (lm * 0.25).max(levenberg),
        _ => (lm.max(levenberg.max(1e-8)) * 8.0).min(MAX_DAMPING),
    }
}

/// When the SQP must stop: `at_s` on `clock`, or at the iteration cap of a warm solve (from
/// the previous plan) or of a cold one.
#[derive(Clone, Copy)]
pub struct Deadline<'a> {
    /// The clock the deadline is read on.
    pub clock: &'a dyn Clock,
    /// When the solve should end on `clock`, s: no iteration starts that, at the last one's
    /// pace, would end after it.
    pub at_s: f64,
    /// The solve starts from the previous plan: the warm iteration cap applies.
    pub warm: bool,
    /// Interior-point iterations the solve may spend over all its QPs (`u32::MAX`: no
    /// limit): the deterministic budget of `mpc.cycle_qp_iterations`, each iteration one KKT
    /// factorization.
    pub qp_iterations: u32,
}

/// Tunables of the SQP loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpSettings {
    /// Iteration cap of a cold solve.
    pub max_iterations: usize,
    /// Iteration cap of a warm solve (from the previous plan shifted); 1 is a real-time
    /// iteration scheme.
    pub warm_iterations: usize,
    /// The loop also ends when a step moves no position, yaw or joint angle of nodes
    /// 1 … `settle_nodes` (what is flown before the next plan) by more than this (m, rad) and
    /// the iterate may be flown; 0: off.
    pub settle_tol: f64,
    /// How many nodes after node 0 are flown before the next plan.
    pub settle_nodes: usize,
    /// KKT stationarity tolerance ‖∇f + Jᵀλ‖∞ (cost units).
    pub stationarity_tol: f64,
    /// KKT feasibility tolerance: largest dynamics defect (SI units).
    pub feasibility_tol: f64,
    /// An iterate whose largest dynamics defect is below this may be flown when the budget or
    /// the iteration cap stops the loop …
    pub acceptable_feasibility_tol: f64,
    /// … and whose nodes lie no deeper inside the clearance margin than the measured state
    /// plus this, m.
    pub acceptable_clearance_violation_m: f64,
    /// Levenberg–Marquardt term on the QP Hessian's diagonal, where the adaptation starts.
    pub levenberg: f64,
    /// Clarabel's iteration cap per QP.
    pub qp_max_iterations: u32,
    /// Clarabel's gap and feasibility tolerance.
    pub qp_tolerance: f64,
}

/// How the SQP loop ended.
#[derive(Debug, Clone, PartialEq)]
pub enum SqpStatus {
    /// The KKT tolerances were met.
    Converged,
    /// The part of the plan flown before the next cycle stopped changing (see
    /// [`SqpSettings::settle_tol`]); the rest is refined by the next cycle's warm start.
    Settled,
    /// The iteration cap, or no step length giving descent, stopped the loop first.
    MaxIterations,
    /// A budget stopped the loop: the wall clock's, or the cycle's interior-point iterations
    /// (then before a QP that would not fit, or inside one, whose step is not taken).
    TimeBudget,
    /// A QP failed; the iterate is the last one before it.
    QpFailed(QpError),
}

/// Wall-clock time per phase, s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PhaseTimes {
    /// Linearizing dynamics, cost and clearance rows.
    pub linearize_s: f64,
    /// Solving the QPs.
    pub qp_s: f64,
    /// Line searches.
    pub line_search_s: f64,
}

/// The outcome of one solve; the trajectory is updated in place.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpReport {
    /// How the loop ended.
    pub status: SqpStatus,
    /// SQP iterations (QPs solved).
    pub iterations: usize,
    /// Clarabel's interior-point iterations over all QPs.
    pub qp_iterations: u32,
    /// KKT stationarity of the returned iterate with the last QP's multipliers (∞ before the
    /// first QP).
    pub stationarity: f64,
    /// Largest dynamics defect of the returned iterate (SI units).
    pub feasibility: f64,
    /// The largest violation of the clearance margin at any node of the returned iterate, m:
    /// > 0 when a slack stayed active (0 without clearance constraints).
    pub clearance_slack_m: f64,
    /// The returned iterate is dynamically consistent and clear enough to fly.
    pub acceptable: bool,
    /// The returned iterate's cost by part.
    pub cost: CostSplit,
    /// Time per phase.
    pub times: PhaseTimes,
}

/// The SQP workspace, allocated once per horizon.
pub struct Sqp {
    /// The loop's tunables.
    pub settings: SqpSettings,
    /// The QP, its sparsity and its Clarabel solver.
    pub qp: Qp,
    lin: Vec<Linearization>,
    trial_x: Vec<State>,
    trial_u: Vec<Input>,
    rho: f64,
    /// The current Levenberg–Marquardt damping (adapted within a solve).
    lm: f64,
    /// One stage's clearance rows (scratch).
    rows: Vec<Option<Row>>,
}

impl Sqp {
    /// The workspace for `ocp`'s horizon and clearance rows.
    pub fn new(ocp: &Ocp, settings: SqpSettings) -> Self {
        let n = ocp.n;
        let zero = ocp.disc.linearize(&[0.0; NX], &[0.0; NU]);
        let per_stage = ocp.clearance.as_ref().map_or(0, |c| c.rows_per_stage());
        let shape = QpShape {
            n,
            clearance_rows: per_stage,
        };
        let pattern = ocp.disc.jacobian_pattern();
        Self {
            settings,
            qp: Qp::new(
                shape,
                &ocp.bounds,
                &pattern,
                settings.qp_max_iterations,
                settings.qp_tolerance,
            ),
            lin: vec![zero; n],
            trial_x: vec![[0.0; NX]; n + 1],
            trial_u: vec![[0.0; NU]; n],
            rho: 0.0,
            lm: settings.levenberg,
            rows: vec![None; per_stage],
        }
    }

    fn linearize(
        &mut self,
        ocp: &mut Ocp,
        x0: &State,
        x: &[State],
        u: &[Input],
        refs: &[StageRef],
    ) {
        let lm = self.lm;
        for k in 0..ocp.n {
            self.lin[k] = ocp.disc.linearize(&x[k], &u[k]);
            self.qp.set_dynamics(k, &self.lin[k], &x[k + 1]);
            let d = ocp.stage_derivs(k, &x[k], Some(&u[k]), &refs[k]);
            self.qp.set_stage(k, &d, lm);
        }
        let d = ocp.stage_derivs(ocp.n, &x[ocp.n], None, &refs[ocp.n]);
        self.qp.set_stage(ocp.n, &d, lm);
        self.qp.set_initial_and_bounds(x0, x, u);
        if let Some(c) = ocp.clearance.as_mut() {
            let penalty = c.params().penalty;
            for k in 1..=ocp.n {
                c.stage_rows(&x[k], &mut self.rows);
                self.qp.set_clearance(k, &self.rows, penalty, lm);
            }
        }
    }

    /// ρ_s, the clearance slack's ℓ1 penalty (0 without clearance constraints).
    fn clearance_penalty(ocp: &Ocp) -> f64 {
        ocp.clearance.as_ref().map_or(0.0, |c| c.params().penalty)
    }

    fn merit(
        &self,
        ocp: &mut Ocp,
        x0: &State,
        x: &[State],
        u: &[Input],
        refs: &[StageRef],
    ) -> (f64, f64) {
        let f = ocp.cost(x, u, refs).total();
        let (l1, _) = ocp.defects(x0, x, u);
        let v = ocp.clearance_violation(x);
        (f + self.rho * l1 + Self::clearance_penalty(ocp) * v, l1)
    }

    /// Runs the SQP from the iterate (x, u), which must lie inside the bounds, until the KKT
    /// tolerances, the flown part settling, the iteration cap (of a cold or, with `warm`, a
    /// warm solve) or the deadline stop it.
    pub fn solve(
        &mut self,
        ocp: &mut Ocp,
        x0: &State,
        refs: &[StageRef],
        x: &mut [State],
        u: &mut [Input],
        deadline: Deadline,
    ) -> SqpReport {
        let (clock, deadline_s, warm) = (deadline.clock, deadline.at_s, deadline.warm);
        let mut times = PhaseTimes::default();
        let mut qp_iterations = 0;
        let mut iterations = 0;
        let mut stationarity = f64::INFINITY;
        let mut have_duals = false;
        let max_iter = if warm {
            self.settings.warm_iterations
        } else {
            self.settings.max_iterations
        }
        .max(1);
        let mut last_iter_s: f64 = 0.0;
        let mut last_qp_iterations = 0;
        // Each solve starts from the configured damping and a fresh penalty: the last cycle's
        // multipliers say nothing about this problem's scale.
        self.lm = self.settings.levenberg;
        self.rho = 0.0;
        let status = loop {
            let t0 = clock.now_s();
            self.linearize(ocp, x0, x, u, refs);
            let t1 = clock.now_s();
            times.linearize_s += t1 - t0;
            let (_, feas) = ocp.defects(x0, x, u);
            if have_duals {
                stationarity = self.qp.stationarity(&self.qp.duals);
                // A clearance violation counts as converged only where the last QP could not
                // remove it either (its slacks carry it): the measured state inside the margin.
                let clear_gap = ocp.clearance_violation(x) - self.qp.slack_sum();
                if stationarity <= self.settings.stationarity_tol
                    && feas <= self.settings.feasibility_tol
                    && clear_gap <= self.settings.feasibility_tol
                {
                    break SqpStatus::Converged;
                }
            }
            if iterations >= max_iter {
                break SqpStatus::MaxIterations;
            }
            // No iteration starts that, at the last one's pace (on the clock, or in
            // interior-point iterations), would end past its budget.
            let qp_left = deadline.qp_iterations.saturating_sub(qp_iterations);
            if iterations > 0 && (t1 + last_iter_s > deadline_s || last_qp_iterations > qp_left) {
                break SqpStatus::TimeBudget;
            }
            if qp_left == 0 {
                break SqpStatus::TimeBudget;
            }
            self.qp.set_iteration_limit(qp_left);
            let r = self.qp.solve();
            let t2 = clock.now_s();
            times.qp_s += t2 - t1;
            qp_iterations += self.qp.iterations;
            last_qp_iterations = self.qp.iterations;
            match r {
                Ok(()) => {}
                Err(QpError::Budget) => break SqpStatus::TimeBudget,
                Err(e) => break SqpStatus::QpFailed(e),
            }
            have_duals = true;
            iterations += 1;
            let step = self.line_search(ocp, x0, refs, x, u);
            self.lm = next_damping(self.lm, self.settings.levenberg, step);
            let t3 = clock.now_s();
            times.line_search_s += t3 - t2;
            last_iter_s = t3 - t0;
            match step {
                None => break SqpStatus::MaxIterations,
                Some(a) if self.settled(ocp, x0, x, u, a) => break SqpStatus::Settled,
                Some(_) => {}
            }
        };
        let (_, feasibility) = ocp.defects(x0, x, u);
        let clearance_slack_m = ocp.clearance_slack_m(x);
        SqpReport {
            acceptable: feasibility <= self.settings.acceptable_feasibility_tol
                && self.clearance_acceptable(ocp, x0, x)
                && !matches!(status, SqpStatus::QpFailed(_)),
            status,
            iterations,
            qp_iterations,
            stationarity,
            feasibility,
            clearance_slack_m,
            cost: ocp.cost(x, u, refs),
            times,
        }
    }

    /// Whether plan `x` may be flown as far as clearance goes: no node inside the margin by
    /// more than `acceptable_clearance_violation_m` beyond what the measured state already is.
    pub fn clearance_acceptable(&self, ocp: &Ocp, x0: &State, x: &[State]) -> bool {
        let v0 = ocp.clearance.as_ref().map_or(0.0, |c| c.violation(x0));
        ocp.clearance_slack_m(x) <= v0 + self.settings.acceptable_clearance_violation_m
    }

    /// Whether the step just taken (length `a`) left the flown part of the plan in place: no
    /// position, yaw or joint angle of nodes 1 … settle_nodes moved more than settle_tol, and
    /// the new iterate may be flown (defect and clearance as for a stopped solve).
    fn settled(&self, ocp: &Ocp, x0: &State, x: &[State], u: &[Input], a: f64) -> bool {
        let tol = self.settings.settle_tol;
        if tol <= 0.0 {
            return false;
        }
        let d = &self.qp.step;
        let moved = (1..=self.settings.settle_nodes.min(ocp.n))
            .flat_map(|k| SETTLE_STATES.map(|i| (a * d[x_off(k) + i]).abs()))
            .fold(0.0, f64::max);
        if moved > tol {
            return false;
        }
        let (_, feas) = ocp.defects(x0, x, u);
        let clear_gap = ocp.clearance_violation(x) - self.qp.slack_sum();
        feas <= self.settings.acceptable_feasibility_tol
            && clear_gap <= self.settings.feasibility_tol
    }

    /// Backtracking on the ℓ1 merit along the QP step; returns the accepted step length, or
    /// None when none gives sufficient decrease (the iterate is then left unchanged).
    fn line_search(
        &mut self,
        ocp: &mut Ocp,
        x0: &State,
        refs: &[StageRef],
        x: &mut [State],
        u: &mut [Input],
    ) -> Option<f64> {
        let m_eq = self.qp.m_eq();
        let lam = self.qp.duals[..m_eq]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        self.rho = self.rho.max(1.1 * lam + 1e-3);
        let (phi0, l1) = self.merit(ocp, x0, x, u, refs);
        let slope = self.model_slope(ocp, x, l1);
        // Round-off allowance: a (near) zero step at a stationary point must be accepted.
        let slack = 1e-12 * (1.0 + phi0.abs());
        let mut alpha = 1.0;
        for _ in 0..LINE_SEARCH_TRIES {
            self.trial(alpha, x, u);
            let (phi, _) = self.merit(ocp, x0, &self.trial_x, &self.trial_u, refs);
            if phi <= phi0 + 1e-4 * alpha * slope.min(0.0) + slack {
                x.copy_from_slice(&self.trial_x);
                u.copy_from_slice(&self.trial_u);
                return Some(alpha);
            }
            alpha *= 0.5;
        }
        None
    }

    /// The merit's slope along the QP step as the QP models it, at the iterate `x` whose
    /// defects have ℓ1 norm `l1`: ∇f·Δz − ρ‖c‖₁ − ρ_s V (the step removes the linearized
    /// defects). q·Δz includes ρ_s Σσ (the QP's model of the violation after the step), so
    /// the model's change of ρ_s V is q·Δz's slack part minus ρ_s V now.
    fn model_slope(&self, ocp: &Ocp, x: &[State], l1: f64) -> f64 {
        let grad_dot: f64 = self
            .qp
            .q
            .iter()
            .zip(&self.qp.step)
            .map(|(g, d)| g * d)
            .sum();
        let v = ocp.clearance_violation(x);
        grad_dot - self.rho * l1 - Self::clearance_penalty(ocp) * v
    }

    fn trial(&mut self, alpha: f64, x: &[State], u: &[Input]) {
        let d = &self.qp.step;
        for (k, xk) in x.iter().enumerate() {
            let o = x_off(k);
            self.trial_x[k] = std::array::from_fn(|i| xk[i] + alpha * d[o + i]);
        }
        for (k, uk) in u.iter().enumerate() {
            let o = u_off(k);
            self.trial_u[k] = std::array::from_fn(|i| uk[i] + alpha * d[o + i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::{hover_input, hover_state, VehicleParams};

    /// The default planner's OCP with no segment, a hover start with two nodes off the
    /// dynamics, and a reference 1 m north: (ocp, sqp, x0, x, u, refs).
    fn off_hover_problem() -> (Ocp, Sqp, State, Vec<State>, Vec<Input>, Vec<StageRef>) {
        let cfg = Config::default();
        let prm = VehicleParams::from(&cfg.vehicle);
        let ocp = Ocp::new(&prm, &cfg.mpc, &cfg.cost, &cfg.safety);
        let n = ocp.n;
        let settings = SqpSettings {
            max_iterations: 1,
            warm_iterations: 1,
            settle_tol: 0.0,
            settle_nodes: 1,
            stationarity_tol: 1e-3,
            feasibility_tol: 1e-6,
            acceptable_feasibility_tol: 1e-3,
            acceptable_clearance_violation_m: 0.0,
            levenberg: 1e-4,
            qp_max_iterations: 50,
            qp_tolerance: 1e-6,
        };
        let sqp = Sqp::new(&ocp, settings);
        let x0 = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut x = vec![x0; n + 1];
        // Defects of 0.1 m and 0.03 m (each counted twice, into and out of its node).
        x[3][ix::PN] += 0.1;
        x[7][ix::PE] -= 0.03;
        let u = vec![hover_input(&prm); n];
        let r = StageRef {
            p_ned_m: [1.0, 0.0, -1.0],
            yaw_rad: 0.0,
            alpha_rad: 0.0,
            path_dir_rad: 0.0,
            at_goal: false,
        };
        (ocp, sqp, x0, x, u, vec![r; n + 1])
    }

    /// Along an overshooting step the line search halves to the longest step length of 1,
    /// 1/2, … whose ℓ1 merit decreases sufficiently (Armijo, 1e-4 of the model's slope): for
    /// the QP step ×6, ×1.5 of it, α = 1/4, where ×3 (α = 1/2) doubles the defects and
    /// overshoots the cost's minimum. The penalty is raised just above the dynamics
    /// multipliers, and every node moves along the step by α.
    #[test]
    fn the_line_search_takes_the_longest_halving_with_sufficient_decrease_of_the_merit() {
        // ×8.8: ×1.1 the QP step, α = 1/8; ×2.2 (α = 1/4) raises the merit by less than the
        // merit itself, so only the sufficient-decrease test rejects it, not a tolerance.
        for (scale, expected) in [(6.0, 0.25), (8.8, 0.125)] {
            line_search_along_a_scaled_step(scale, expected);
        }
    }

    /// The iterate (x, u) moved by `a` along the step `d`.
    fn along(x: &[State], u: &[Input], d: &[f64], a: f64) -> (Vec<State>, Vec<Input>) {
        let xs = (0..x.len())
            .map(|k| std::array::from_fn(|i| x[k][i] + a * d[x_off(k) + i]))
            .collect();
        let us = (0..u.len())
            .map(|k| std::array::from_fn(|i| u[k][i] + a * d[u_off(k) + i]))
            .collect();
        (xs, us)
    }

    /// ‖λ‖∞ of the last QP's dynamics multipliers.
    fn largest_dynamics_multiplier(sqp: &Sqp) -> f64 {
        let m_eq = sqp.qp.m_eq();
        sqp.qp.duals[..m_eq]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// The merit's slope the line search is given is its directional derivative along the QP
    /// step, ∇f·Δz − ρ‖c‖₁ (no segment: V = 0), to a finite difference's precision.
    #[test]
    fn the_model_slope_is_the_merit_s_derivative_along_the_step() {
        let (mut ocp, mut sqp, x0, x, u, refs) = off_hover_problem();
        sqp.linearize(&mut ocp, &x0, &x, &u, &refs);
        sqp.qp.solve().expect("the QP solves");
        sqp.rho = 20.0;
        let (phi0, l1) = sqp.merit(&mut ocp, &x0, &x, &u, &refs);
        let slope = sqp.model_slope(&ocp, &x, l1);
        let eps = 1e-6;
        let (xs, us) = along(&x, &u, &sqp.qp.step, eps);
        let fd = (sqp.merit(&mut ocp, &x0, &xs, &us, &refs).0 - phi0) / eps;
        // The defects' part is a good share of it, so a wrong sign there shows.
        assert!(20.0 * l1 > 0.2 * slope.abs(), "{slope} {l1}");
        assert!(
            (slope - fd).abs() <= 1e-3 * slope.abs(),
            "{slope} against {fd}"
        );
    }

    /// The hover problem with its QP step ×k, the penalty as the line search sets it.
    fn scaled_step(k: f64) -> (Ocp, Sqp, State, Vec<State>, Vec<Input>, Vec<StageRef>) {
        let (mut ocp, mut sqp, x0, x, u, refs) = off_hover_problem();
        sqp.linearize(&mut ocp, &x0, &x, &u, &refs);
        sqp.qp.solve().expect("the QP solves");
        for d in &mut sqp.qp.step {
            *d *= k;
        }
        sqp.rho = 1.1 * largest_dynamics_multiplier(&sqp) + 1e-3;
        (ocp, sqp, x0, x, u, refs)
    }

    /// Along the QP step ×k at step length α: the merit's change, and the sufficient decrease
    /// 1e-4·α·slope the line search asks for there.
    fn change_and_sufficient(k: f64, alpha: f64) -> (f64, f64) {
        let (mut ocp, mut sqp, x0, x, u, refs) = scaled_step(k);
        let (phi0, l1) = sqp.merit(&mut ocp, &x0, &x, &u, &refs);
        let slope = sqp.model_slope(&ocp, &x, l1);
        sqp.trial(alpha, &x, &u);
        let (tx, tu) = (sqp.trial_x.clone(), sqp.trial_u.clone());
        let change = sqp.merit(&mut ocp, &x0, &tx, &tu, &refs).0 - phi0;
        (change, 1e-4 * alpha * slope)
    }

    /// The scale k in [lo, hi] at which step length α lowers the merit by `frac` of the
    /// sufficient decrease (bisection; the change rises with k there).
    fn scale_for(alpha: f64, frac: f64, (mut lo, mut hi): (f64, f64)) -> f64 {
        let gap = |k: f64| {
            let (change, sufficient) = change_and_sufficient(k, alpha);
            change - frac * sufficient
        };
        assert!(gap(lo) < 0.0 && gap(hi) > 0.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if gap(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// A step whose merit falls, but by only half the sufficient decrease (1e-4 of the
    /// model's slope), is not taken: the line search halves it. The step is the QP step
    /// scaled by k, k found by bisection between 1 (far more than enough) and 2.2 (a rise).
    #[test]
    fn a_step_that_lowers_the_merit_too_little_is_halved() {
        let k = scale_for(1.0, 0.5, (1.0, 2.2));
        let (change, sufficient) = change_and_sufficient(k, 1.0);
        assert!(
            change < 0.0 && change > sufficient,
            "{change} against {sufficient}"
        );
        let (mut ocp, mut sqp, x0, mut x, mut u, refs) = scaled_step(k);
        let alpha = sqp.line_search(&mut ocp, &x0, &refs, &mut x, &mut u);
        assert_eq!(alpha, Some(0.5));
    }

    /// The sufficient decrease shrinks with the step length (1e-4·α·slope): after the full
    /// step raised the merit, a halved step that lowers it by twice what α = 1/2 asks for is
    /// taken (a 1e-4·slope/α would ask for four times as much).
    #[test]
    fn the_sufficient_decrease_shrinks_with_the_step_length() {
        let k = scale_for(0.5, 2.0, (2.0, 4.4));
        let (full, _) = change_and_sufficient(k, 1.0);
        assert!(full > 0.0, "{full}");
        let (mut ocp, mut sqp, x0, mut x, mut u, refs) = scaled_step(k);
        let alpha = sqp.line_search(&mut ocp, &x0, &refs, &mut x, &mut u);
        assert_eq!(alpha, Some(0.5));
    }

    fn line_search_along_a_scaled_step(scale: f64, expected: f64) {
        let (mut ocp, mut sqp, x0, mut x, mut u, refs) = off_hover_problem();
        sqp.linearize(&mut ocp, &x0, &x, &u, &refs);
        sqp.qp.solve().expect("the QP solves");
        for d in &mut sqp.qp.step {
            *d *= scale;
        }
        let d = sqp.qp.step.clone();
        let (x_start, u_start) = (x.clone(), u.clone());
        let lam = largest_dynamics_multiplier(&sqp);
        assert!(lam > 0.0);
        let alpha = sqp.line_search(&mut ocp, &x0, &refs, &mut x, &mut u);
        let rho = sqp.rho;
        assert!(
            rho >= 1.1 * lam && rho <= 1.1 * lam + 0.01,
            "ρ = {rho}, ‖λ‖∞ = {lam}"
        );
        assert_eq!(alpha, Some(expected), "×{scale}");
        let (xa, ua) = along(&x_start, &u_start, &d, expected);
        assert!(x
            .iter()
            .flatten()
            .zip(xa.iter().flatten())
            .all(|(a, b)| (a - b).abs() <= 1e-12));
        assert!(u
            .iter()
            .flatten()
            .zip(ua.iter().flatten())
            .all(|(a, b)| (a - b).abs() <= 1e-12));
        // The Armijo test, from the merit's parts: holds at the step taken, fails at twice it.
        let (phi0, l1) = sqp.merit(&mut ocp, &x0, &x_start, &u_start, &refs);
        let q_d: f64 = sqp.qp.q.iter().zip(&d).map(|(g, di)| g * di).sum();
        let slope = q_d - rho * l1;
        assert!(slope < 0.0, "{slope}");
        let decrease = |ocp: &mut Ocp, a: f64| {
            let (xs, us) = along(&x_start, &u_start, &d, a);
            sqp.merit(ocp, &x0, &xs, &us, &refs).0 - (phi0 + 1e-4 * a * slope)
        };
        assert!(decrease(&mut ocp, expected) <= 0.0);
        assert!(decrease(&mut ocp, 2.0 * expected) > 0.0);
    }

    /// The merit is f + ρ‖c‖₁ + ρ_s V: exact in the penalty ρ, each unit of ρ adding one ℓ1
    /// norm of the defects (a defect of 0.1 m is not 1, so a sum ρ + ‖c‖₁ would not do).
    #[test]
    fn the_merit_adds_rho_times_the_l1_defect_to_the_cost() {
        let (mut ocp, mut sqp, x0, x, u, refs) = off_hover_problem();
        let (l1, _) = ocp.defects(&x0, &x, &u);
        assert!((l1 - 0.26).abs() < 1e-3, "{l1}");
        let f = ocp.cost(&x, &u, &refs).total();
        sqp.rho = 0.0;
        let (phi0, l1_0) = sqp.merit(&mut ocp, &x0, &x, &u, &refs);
        sqp.rho = 40.0;
        let (phi40, _) = sqp.merit(&mut ocp, &x0, &x, &u, &refs);
        assert_eq!(l1_0, l1);
        // No segment: V = 0, so ρ = 0 leaves the cost alone.
        assert!((phi0 - f).abs() <= 1e-12 * f.abs(), "{phi0} against {f}");
        let per_rho = (phi40 - phi0) / 40.0;
        assert!((per_rho - l1).abs() <= 1e-9, "{per_rho} against {l1}");
    }

    #[test]
    fn the_damping_rises_eightfold_after_a_short_step_and_relaxes_fourfold_after_a_full_one() {
        let base = 1e-4;
        // A shortened step, then a rejected one: ×8 each time.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        let lm = next_damping(base, base, Some(0.5));
        assert!(close(lm, 8e-4), "{lm}");
        let lm = next_damping(lm, base, None);
        assert!(close(lm, 6.4e-3), "{lm}");
        // A full step relaxes it fourfold, never below the configured value.
        let lm = next_damping(lm, base, Some(1.0));
        assert!(close(lm, 1.6e-3), "{lm}");
        assert_eq!(next_damping(2e-4, base, Some(1.0)), base);
        // Rejections saturate at the cap; a zero configured damping still grows from 1e-8.
        let mut lm = base;
        for _ in 0..20 {
            lm = next_damping(lm, base, None);
        }
        assert_eq!(lm, MAX_DAMPING);
        assert!(close(next_damping(0.0, 0.0, Some(0.25)), 8e-8));
        assert_eq!(next_damping(0.0, 0.0, Some(1.0)), 0.0);
    }
}
