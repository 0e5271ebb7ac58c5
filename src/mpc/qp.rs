//! The multiple-shooting QP of one SQP iteration, in Clarabel's form
//! min ½ Δzᵀ P Δz + qᵀ Δz  s.t.  A Δz + s = b, s ∈ {0}^{m_eq} × ℝ₊^{m_in}.
//!
//! Variables Δz = [Δx_0, Δu_0, Δx_1, Δu_1, …, Δx_N, σ_1 … σ_N]: the step, then one clearance
//! slack per stage (absolute values, not steps; absent without clearance rows). Equalities
//! (ZeroCone): Δx_0 = x̂_0 − x_0 and Δx_{k+1} − A_k Δx_k − B_k Δu_k = F(x_k, u_k) − x_{k+1}.
//! Inequalities (NonnegativeCone): input bounds on every u_k, state bounds on x_1 … x_N, as
//! ±Δ ≤ distance to the bound; the clearance rows of [`super::clearance`],
//! −∇h·Δx_k − σ_k ≤ h − r_prop − margin, and σ_k ≥ 0. The objective adds ρ_s σ_k.
//!
//! Only the structural nonzeros of A_k and B_k are declared ([`JacobianPattern`], derived from
//! the model once). The sparsity of P and A and the Clarabel solver are built at construction;
//! each iteration overwrites values in place through Clarabel's update API (presolve and
//! equilibration off: the equilibration Clarabel computes at setup would be reapplied to every
//! later problem, whose values differ).

use super::clearance::Row;
use super::ocp::{Bounds, StageDerivs};
use crate::model::{ix, Input, JacobianPattern, Linearization, State, NU, NX};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

const NZ: usize = NX + NU;

/// The state components a clearance row's gradient touches, in [`Row::grad`]'s order.
const CLEARANCE_STATES: [usize; 4] = [ix::PN, ix::PE, ix::YAW, ix::ALPHA];

/// The right-hand side of a clearance row with no segment. Its coefficients are all zero, so
/// it never binds whatever the value; what the value does set is where the interior-point
/// method starts (Clarabel's initial point is a least-squares fit to b, shifted into the cone
/// by one common amount), so it is the scale of a live row: segments are looked for within
/// about a metre. Measured on the two tests/data problems (slack bound scaled, below): 100 m
/// here cost 6 of 38 interior-point iterations.
const INACTIVE_ROW_M: f64 = 1.0;

/// Why a QP gave no usable step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// Clarabel refused the problem at setup.
    #[error("Clarabel setup failed: {0}")]
    Setup(String),
    /// Clarabel refused the new values (e.g. a changed sparsity pattern).
    #[error("Clarabel data update refused: {0}")]
    Update(String),
    /// Clarabel stopped without a solution (its status, e.g. `MaxIterations`, `PrimalInfeasible`).
    #[error("Clarabel returned {0}")]
    Status(String),
    /// A NaN or infinity in the data or in Clarabel's solution.
    #[error("the QP data has a non-finite value")]
    NonFinite,
    /// Clarabel panicked; the solver is rebuilt for the next QP.
    #[error("Clarabel panicked")]
    Panicked,
    /// The cycle's interior-point budget ran out before this QP was solved (see
    /// [`Qp::set_iteration_limit`]); not a failure of the QP.
    #[error("the cycle's interior-point budget ran out inside a QP")]
    Budget,
}

/// The QP's size: horizon, and clearance rows per stage (0: none, and no slacks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QpShape {
    /// Horizon N, stages.
    pub n: usize,
    /// Clearance rows per stage (0: no rows and no slacks).
    pub clearance_rows: usize,
}

/// Positions of the values that change, in the CSC value arrays.
#[derive(Debug, Clone)]
struct Layout {
    shape: QpShape,
    nvar: usize,
    m_eq: usize,
    m_in: usize,
    /// First clearance row.
    clr_row0: usize,
    /// P: diagonal position of each variable; off-diagonal (north, east) position per node.
    p_diag: Vec<usize>,
    p_ne: Vec<usize>,
    /// The declared entries (i, j) of A_k and of B_k, and their positions per stage.
    pat_a: Vec<(usize, usize)>,
    pat_b: Vec<(usize, usize)>,
    a_pos: Vec<Vec<usize>>,
    b_pos: Vec<Vec<usize>>,
    /// Per stage k = 1 … N and row: positions of the four gradient entries.
    clr_pos: Vec<Vec<[usize; 4]>>,
    /// Per stage k = 1 … N and row: position of the slack's entry.
    clr_slack_pos: Vec<Vec<usize>>,
    /// Per stage k = 1 … N: position of the slack's entry in its row σ_k ≥ 0.
    slack_bound_pos: Vec<usize>,
}

/// The QP with its solver; built once per horizon length.
pub struct Qp {
    lay: Layout,
    bounds: Bounds,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    /// The linear cost q, one entry per variable of Δz.
    pub q: Vec<f64>,
    /// The constraint right-hand side b: equalities first, then inequalities.
    pub b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    /// Clarabel's own iteration cap per QP (`mpc.qp_max_iterations`).
    max_iter: u32,
    solver: Option<DefaultSolver<f64>>,
    /// Primal part of the last solution: the step Δz, then the slacks.
    pub step: Vec<f64>,
    /// Dual variables of the last solution, one per row of A.
    pub duals: Vec<f64>,
    /// Clarabel's interior-point iterations on the last QP.
    pub iterations: u32,
}

/// Offset of x_k in Δz.
pub fn x_off(k: usize) -> usize {
    k * NZ
}
/// Offset of u_k in Δz.
pub fn u_off(k: usize) -> usize {
    k * NZ + NX
}

/// Clarabel's settings for the SQP's subproblems.
///
/// An SQP step needs no 1e-8 accuracy (the line search guards it), and iterative refinement
/// costs as much as the factorization here. Measured on the window QP (489 variables, 814
/// rows): 14 IPM iterations at 1.45 ms each with Clarabel's defaults, 11 at 0.88 ms with
/// refinement off and 1e-6 tolerances.
fn settings(qp_max_iter: u32, tol: f64) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .equilibrate_enable(false)
        .iterative_refinement_enable(false)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .max_iter(qp_max_iter)
        .build()
        .expect("static Clarabel settings are valid")
}

impl Qp {
    /// Builds the pattern for `shape` with `bounds` and the Jacobians' structural `pattern`,
    /// and the Clarabel solver on it; `tol` is Clarabel's gap and feasibility tolerance.
    pub fn new(
        shape: QpShape,
        bounds: &Bounds,
        pattern: &JacobianPattern,
        qp_max_iter: u32,
        tol: f64,
    ) -> Self {
        let n = shape.n;
        let n_slack = if shape.clearance_rows > 0 { n } else { 0 };
        let nvar = n * NZ + NX + n_slack;
        let m_eq = NX * (n + 1);
        let clr_row0 = m_eq + n * 2 * NU + n * 2 * bounds.state.len();
        let m_in = clr_row0 - m_eq + n * shape.clearance_rows + n_slack;
        let (p, p_diag, p_ne) = build_p(n, nvar);
        let pat_a: Vec<_> = (0..NX)
            .flat_map(|i| (0..NX).map(move |j| (i, j)))
            .filter(|&(i, j)| pattern.a[i][j])
            .collect();
        let pat_b: Vec<_> = (0..NX)
            .flat_map(|i| (0..NU).map(move |j| (i, j)))
            .filter(|&(i, j)| pattern.b[i][j])
            .collect();
        let mut lay = Layout {
            shape,
            nvar,
            m_eq,
            m_in,
            clr_row0,
            p_diag,
            p_ne,
            a_pos: vec![vec![0; pat_a.len()]; n],
            b_pos: vec![vec![0; pat_b.len()]; n],
            pat_a,
            pat_b,
            clr_pos: vec![vec![[0; 4]; shape.clearance_rows]; n],
            clr_slack_pos: vec![vec![0; shape.clearance_rows]; n],
            slack_bound_pos: vec![0; if shape.clearance_rows > 0 { n } else { 0 }],
        };
        let a = build_a(&mut lay, bounds);
        let mut qp = Self {
            bounds: bounds.clone(),
            p,
            a,
            q: vec![0.0; nvar],
            b: vec![0.0; m_eq + m_in],
            cones: vec![
                SupportedConeT::ZeroConeT(m_eq),
                SupportedConeT::NonnegativeConeT(m_in),
            ],
            settings: settings(qp_max_iter, tol),
            max_iter: qp_max_iter,
            solver: None,
            step: vec![0.0; nvar],
            duals: vec![0.0; m_eq + m_in],
            iterations: 0,
            lay,
        };
        // Valid placeholder values so the solver can be set up now: identity P, bounds wide
        // open, inactive clearance rows. (A setup failure here is retried at the first solve.)
        qp.p.nzval.iter_mut().for_each(|v| *v = 0.0);
        for &d in &qp.lay.p_diag {
            qp.p.nzval[d] = 1.0;
        }
        qp.b[m_eq..].iter_mut().for_each(|v| *v = INACTIVE_ROW_M);
        // σ_k ≥ 0: these rows never change.
        let slack_bounds = m_eq + m_in - n_slack;
        qp.b[slack_bounds..].iter_mut().for_each(|v| *v = 0.0);
        qp.solver = qp.build_solver().ok();
        qp
    }

    /// Number of variables: the steps of x_0 … x_N and u_0 … u_{N−1}, then the slacks.
    pub fn nvar(&self) -> usize {
        self.lay.nvar
    }

    /// Number of equality rows (initial state and dynamics).
    pub fn m_eq(&self) -> usize {
        self.lay.m_eq
    }

    /// The horizon and clearance rows the QP was built for.
    pub fn shape(&self) -> QpShape {
        self.lay.shape
    }

    /// Index of stage k's slack σ_k (k = 1 … N) in Δz.
    fn slack_col(&self, k: usize) -> usize {
        self.lay.shape.n * NZ + NX + (k - 1)
    }

    /// Σ σ_k of the last solution, m (0 without clearance rows).
    pub fn slack_sum(&self) -> f64 {
        if self.lay.shape.clearance_rows == 0 {
            return 0.0;
        }
        (1..=self.lay.shape.n)
            .map(|k| self.step[self.slack_col(k)].max(0.0))
            .sum()
    }

    /// Writes the objective of stage k (k = N is terminal) plus the LM term.
    pub fn set_stage(&mut self, k: usize, d: &StageDerivs, levenberg: f64) {
        let (xo, uo) = (x_off(k), u_off(k));
        self.q[xo..xo + NX].copy_from_slice(&d.gx);
        let pd = &self.lay.p_diag;
        let diag = |i: usize| match i {
            ix::PN => d.h_ne[0][0],
            ix::PE => d.h_ne[1][1],
            ix::PD => d.h_down,
            ix::YAW => d.h_yaw,
            ix::ALPHA => d.h_alpha,
            _ => 0.0,
        };
        for i in 0..NX {
            self.p.nzval[pd[xo + i]] = diag(i) + levenberg;
        }
        self.p.nzval[self.lay.p_ne[k]] = d.h_ne[0][1];
        if k < self.lay.shape.n {
            self.q[uo..uo + NU].copy_from_slice(&d.gu);
            for i in 0..NU {
                self.p.nzval[pd[uo + i]] = d.h_u[i] + levenberg;
            }
        }
    }

    /// Writes the dynamics of stage k: −A_k, −B_k on their declared entries and the defect
    /// F(x_k, u_k) − x_{k+1}.
    pub fn set_dynamics(&mut self, k: usize, lin: &Linearization, x_next: &State) {
        for (&(i, j), &pos) in self.lay.pat_a.iter().zip(&self.lay.a_pos[k]) {
            self.a.nzval[pos] = -lin.a[i][j];
        }
        for (&(i, j), &pos) in self.lay.pat_b.iter().zip(&self.lay.b_pos[k]) {
            self.a.nzval[pos] = -lin.b[i][j];
        }
        for i in 0..NX {
            self.b[NX * (k + 1) + i] = lin.next[i] - x_next[i];
        }
    }

    /// Writes the clearance rows of stage k (1 … N) and the penalty of its slack; `None`
    /// rows are made inactive.
    pub fn set_clearance(&mut self, k: usize, rows: &[Option<Row>], penalty: f64, levenberg: f64) {
        let per = self.lay.shape.clearance_rows;
        let row0 = self.lay.clr_row0 + (k - 1) * per;
        for (r, row) in rows.iter().enumerate().take(per) {
            let pos = self.lay.clr_pos[k - 1][r];
            // A row with no segment has no coefficient at all, its slack's included: with the
            // slack in it, σ_k's start was pulled to −b_row (see INACTIVE_ROW_M).
            let (g, v, slack) =
                row.map_or(([0.0; 4], INACTIVE_ROW_M, 0.0), |w| (w.grad, w.value, -1.0));
            for (p, gi) in pos.iter().zip(g) {
                self.a.nzval[*p] = -gi;
            }
            self.a.nzval[self.lay.clr_slack_pos[k - 1][r]] = slack;
            self.b[row0 + r] = v;
        }
        let col = self.slack_col(k);
        self.q[col] = penalty;
        // σ_k ≥ 0 is written as −ρ_s σ_k + s = 0, the same constraint, scaled so that its
        // multiplier (ρ_s − the stage's clearance multipliers, divided by the scale) is of
        // order one like the others'. Unscaled, Clarabel's least-squares start (ρ_s on σ_k's
        // cost against unit weights on its rows) put every σ_k far below zero, a first
        // iterate costing −7·10⁶ where the solution costs 62, and about ten iterations went
        // to recovering from it: measured on the tests/data window and pillars problems, 19
        // interior-point iterations per QP unscaled, 10-11 scaled, the same plans.
        self.a.nzval[self.lay.slack_bound_pos[k - 1]] = -penalty.max(1.0);
        self.p.nzval[self.lay.p_diag[col]] = levenberg.max(1e-8);
    }

    /// Writes the initial-state row and all bound rows for the current iterate.
    pub fn set_initial_and_bounds(&mut self, x0: &State, x: &[State], u: &[Input]) {
        for i in 0..NX {
            self.b[i] = x0[i] - x[0][i];
        }
        let n = self.lay.shape.n;
        let mut row = self.lay.m_eq;
        for uk in u.iter().take(n) {
            for (v, (lo, hi)) in uk.iter().zip(self.bounds.input) {
                self.b[row] = hi - v;
                self.b[row + 1] = v - lo;
                row += 2;
            }
        }
        for (k, xk) in x.iter().enumerate().take(n + 1).skip(1) {
            for &(i, b) in &self.bounds.state {
                let (lo, hi) = self.bounds.state_at(k, i, b, x0);
                self.b[row] = hi - xk[i];
                self.b[row + 1] = xk[i] - lo;
                row += 2;
            }
        }
    }

    /// Lets the next QPs spend at most `limit` interior-point iterations (never more than
    /// `mpc.qp_max_iterations`): what is left of the cycle's budget. A QP stopped by this
    /// limit rather than by its own cap ends in [`QpError::Budget`].
    pub fn set_iteration_limit(&mut self, limit: u32) {
        let limit = limit.clamp(1, self.max_iter);
        if limit == self.settings.max_iter {
            return;
        }
        self.settings.max_iter = limit;
        if let Some(s) = self.solver.as_mut() {
            if s.update_settings(self.settings.clone()).is_err() {
                // A refused update (it cannot be: only the cap changed) rebuilds the solver.
                self.solver = None;
            }
        }
    }

    fn build_solver(&self) -> Result<DefaultSolver<f64>, QpError> {
        DefaultSolver::new(
            &self.p,
            &self.q,
            &self.a,
            &self.b,
            &self.cones,
            self.settings.clone(),
        )
        .map_err(|e| QpError::Setup(e.to_string()))
    }

    /// Solves the QP with the current data, updating the solver's values in place (it is
    /// rebuilt only after a setup failure or a panic).
    ///
    /// # Errors
    /// A non-finite datum, a refused update, a Clarabel status other than (Almost)Solved, or a
    /// panic inside Clarabel (caught: the planner must never go down).
    pub fn solve(&mut self) -> Result<(), QpError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&self.p.nzval) && finite(&self.a.nzval) && finite(&self.q) && finite(&self.b)) {
            return Err(QpError::NonFinite);
        }
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.solve_inner()));
        match outcome {
            Ok(r) => r,
            Err(_) => {
                self.solver = None; // rebuild from scratch next time
                Err(QpError::Panicked)
            }
        }
    }

    fn solve_inner(&mut self) -> Result<(), QpError> {
        match self.solver.as_mut() {
            None => self.solver = Some(self.build_solver()?),
            Some(s) => {
                s.update_P(&self.p.nzval)
                    .map_err(|e| QpError::Update(e.to_string()))?;
                s.update_A(&self.a.nzval)
                    .map_err(|e| QpError::Update(e.to_string()))?;
                s.update_q(&self.q)
                    .map_err(|e| QpError::Update(e.to_string()))?;
                s.update_b(&self.b)
                    .map_err(|e| QpError::Update(e.to_string()))?;
            }
        }
        let s = self
            .solver
            .as_mut()
            .ok_or_else(|| QpError::Setup("no solver".into()))?;
        s.solve();
        let sol = &s.solution;
        self.iterations = sol.iterations;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                if !(sol.x.iter().chain(&sol.z).all(|v| v.is_finite())) {
                    return Err(QpError::NonFinite);
                }
                self.step.copy_from_slice(&sol.x);
                self.duals.copy_from_slice(&sol.z);
                Ok(())
            }
            SolverStatus::MaxIterations if self.settings.max_iter < self.max_iter => {
                Err(QpError::Budget)
            }
            other => Err(QpError::Status(format!("{other:?}"))),
        }
    }

    /// ‖q + Aᵀ y‖∞ over the state and input columns for multipliers `y` (the stationarity
    /// part of the KKT residual; the slacks are not part of the iterate).
    pub fn stationarity(&self, y: &[f64]) -> f64 {
        let a = &self.a;
        let mut worst: f64 = 0.0;
        for j in 0..self.lay.shape.n * NZ + NX {
            let mut g = self.q[j];
            for p in a.colptr[j]..a.colptr[j + 1] {
                g += a.nzval[p] * y[a.rowval[p]];
            }
            worst = worst.max(g.abs());
        }
        worst
    }

    /// The KKT matrix's declared nonzeros: P (upper triangle) and A.
    pub fn nonzeros(&self) -> (usize, usize) {
        (self.p.nzval.len(), self.a.nzval.len())
    }

    /// The QP's data, for dumping a failed problem to JSON.
    pub fn data(&self) -> QpData {
        QpData {
            n: self.lay.shape.n,
            p_colptr: self.p.colptr.clone(),
            p_rowval: self.p.rowval.clone(),
            p_nzval: self.p.nzval.clone(),
            a_colptr: self.a.colptr.clone(),
            a_rowval: self.a.rowval.clone(),
            a_nzval: self.a.nzval.clone(),
            q: self.q.clone(),
            b: self.b.clone(),
            m_eq: self.lay.m_eq,
            m_in: self.lay.m_in,
        }
    }
}

/// A QP as plain data (CSC arrays), serializable for replay in a test.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QpData {
    /// Horizon N, stages.
    pub n: usize,
    /// P (upper triangle): column pointers.
    pub p_colptr: Vec<usize>,
    /// P: row index of each nonzero.
    pub p_rowval: Vec<usize>,
    /// P: value of each nonzero.
    pub p_nzval: Vec<f64>,
    /// A: column pointers.
    pub a_colptr: Vec<usize>,
    /// A: row index of each nonzero.
    pub a_rowval: Vec<usize>,
    /// A: value of each nonzero.
    pub a_nzval: Vec<f64>,
    /// The linear cost q.
    pub q: Vec<f64>,
    /// The constraint right-hand side b.
    pub b: Vec<f64>,
    /// Equality rows (the first `m_eq` of A).
    pub m_eq: usize,
    /// Inequality rows (the rest of A).
    pub m_in: usize,
}

/// Upper-triangular P: every diagonal, plus (north, east) per node.
fn build_p(n: usize, nvar: usize) -> (CscMatrix<f64>, Vec<usize>, Vec<usize>) {
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut diag = vec![0; nvar];
    let mut ne = vec![0; n + 1];
    for j in 0..nvar {
        let (k, i) = (j / NZ, j % NZ);
        if i == 1 && j < n * NZ + NX {
            ne[k] = rowval.len();
            rowval.push(j - 1);
        }
        diag[j] = rowval.len();
        rowval.push(j);
        colptr.push(rowval.len());
    }
    let nz = rowval.len();
    (
        CscMatrix::new(nvar, nvar, colptr, rowval, vec![0.0; nz]),
        diag,
        ne,
    )
}

/// A column by column, rows ascending: identity rows, −A_k/−B_k blocks, bound rows, then the
/// clearance rows and the slacks' bounds. Records the positions of the changing values.
fn build_a(lay: &mut Layout, bounds: &Bounds) -> CscMatrix<f64> {
    let n = lay.shape.n;
    let per = lay.shape.clearance_rows;
    let ns = bounds.state.len();
    let mut csc = CscBuilder::default();
    let mut push = |r: usize, v: f64| csc.push(r, v);
    let u_rows = lay.m_eq;
    let x_rows = lay.m_eq + n * 2 * NU;
    for col in 0..n * NZ + NX {
        let (k, i) = (col / NZ, col % NZ);
        if i < NX {
            push(NX * k + i, 1.0); // Δx_0 row, or +I on x_k in the dynamics of stage k−1
            if k < n {
                for (e, &(r, j)) in lay.pat_a.iter().enumerate() {
                    if j == i {
                        lay.a_pos[k][e] = push(NX * (k + 1) + r, 0.0);
                    }
                }
            }
            if k >= 1 {
                if let Some(s) = bounds.state.iter().position(|&(si, _)| si == i) {
                    let row = x_rows + (k - 1) * 2 * ns + 2 * s;
                    push(row, 1.0);
                    push(row + 1, -1.0);
                }
                if let Some(g) = CLEARANCE_STATES.iter().position(|&si| si == i) {
                    for r in 0..per {
                        lay.clr_pos[k - 1][r][g] = push(lay.clr_row0 + (k - 1) * per + r, 0.0);
                    }
                }
            }
        } else {
            let j = i - NX;
            for (e, &(r, jj)) in lay.pat_b.iter().enumerate() {
                if jj == j {
                    lay.b_pos[k][e] = push(NX * (k + 1) + r, 0.0);
                }
            }
            let row = u_rows + k * 2 * NU + 2 * j;
            push(row, 1.0);
            push(row + 1, -1.0);
        }
        push(usize::MAX, 0.0);
    }
    if per > 0 {
        let slack_bounds = lay.clr_row0 + n * per;
        for k in 1..=n {
            for r in 0..per {
                lay.clr_slack_pos[k - 1][r] = push(lay.clr_row0 + (k - 1) * per + r, -1.0);
            }
            lay.slack_bound_pos[k - 1] = push(slack_bounds + k - 1, -1.0);
            push(usize::MAX, 0.0);
        }
    }
    csc.finish(lay.m_eq + lay.m_in, lay.nvar)
}

/// Column-by-column CSC assembly: `push(row, value)` adds an entry to the current column and
/// returns its position; `push(usize::MAX, _)` closes the column.
#[derive(Default)]
struct CscBuilder {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    nzval: Vec<f64>,
}

impl CscBuilder {
    fn push(&mut self, row: usize, v: f64) -> usize {
        if self.colptr.is_empty() {
            self.colptr.push(0);
        }
        if row == usize::MAX {
            self.colptr.push(self.rowval.len());
            return self.rowval.len();
        }
        self.rowval.push(row);
        self.nzval.push(v);
        self.rowval.len() - 1
    }

    fn finish(self, m: usize, n: usize) -> CscMatrix<f64> {
        CscMatrix::new(m, n, self.colptr, self.rowval, self.nzval)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;

    #[test]
    fn patterns_are_valid_csc_with_sorted_rows() {
        let prm = VehicleParams::default();
        let bounds = Bounds::new(&prm, 0.5);
        let pattern = crate::model::Discretizer::new(prm, 0.1, 1).jacobian_pattern();
        for rows in [0, 8] {
            let shape = QpShape {
                n: 3,
                clearance_rows: rows,
            };
            let qp = Qp::new(shape, &bounds, &pattern, 50, 1e-6);
            for m in [&qp.p, &qp.a] {
                assert!(m.check_format().is_ok());
            }
            let slacks = if rows > 0 { 3 } else { 0 };
            assert_eq!(qp.nvar(), 3 * 19 + 14 + slacks);
            assert_eq!(qp.a.m, 14 * 4 + 3 * 10 + 3 * 8 + 3 * rows + slacks);
            // P is upper triangular: every row index ≤ its column.
            for j in 0..qp.p.n {
                for p in qp.p.colptr[j]..qp.p.colptr[j + 1] {
                    assert!(qp.p.rowval[p] <= j);
                }
            }
            // A holds exactly: identities, the declared Jacobian entries, one per bound row,
            // five per clearance row (four gradients, one slack) and one per slack bound.
            let expect = 14 * 4 + 3 * pattern.count() + (3 * 10 + 3 * 8) + 3 * rows * 5 + slacks;
            assert_eq!(qp.a.nzval.len(), expect);
            assert!(qp.solver.is_some(), "the solver is built at construction");
        }
    }
}
