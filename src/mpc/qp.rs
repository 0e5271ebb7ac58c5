//! The multiple-shooting QP of one SQP iteration, in Clarabel's form
//! min ½ Δzᵀ P Δz + qᵀ Δz  s.t.  A Δz + s = b, s ∈ {0}^{m_eq} × ℝ₊^{m_in}.
//!
//! Variables Δz = [Δx_0, Δu_0, Δx_1, Δu_1, …, Δx_N]. Equalities (ZeroCone): Δx_0 = x̂_0 − x_0 and
//! Δx_{k+1} − A_k Δx_k − B_k Δu_k = F(x_k, u_k) − x_{k+1}. Inequalities (NonnegativeCone): input
//! bounds on every u_k and state bounds on x_1 … x_N, as ±Δ ≤ distance to the bound.
//! The sparsity of P and A is built once (structural zeros of the dense A_k, B_k kept); each
//! iteration overwrites their values in place through Clarabel's update API (presolve off).

use super::ocp::{Bounds, StageDerivs};
use crate::model::{Input, Linearization, State, NU, NX};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

const NZ: usize = NX + NU;

/// Why a QP gave no usable step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    #[error("Clarabel setup failed: {0}")]
    Setup(String),
    #[error("Clarabel data update refused: {0}")]
    Update(String),
    #[error("Clarabel returned {0}")]
    Status(String),
    #[error("the QP data has a non-finite value")]
    NonFinite,
    #[error("Clarabel panicked")]
    Panicked,
}

/// Positions of the values that change, in the CSC value arrays.
#[derive(Debug, Clone)]
struct Layout {
    n: usize,
    nvar: usize,
    m_eq: usize,
    m_in: usize,
    /// P: diagonal position of each variable; off-diagonal (north, east) position per node.
    p_diag: Vec<usize>,
    p_ne: Vec<usize>,
    /// A: position of −A_k[i][j] (row-major, per stage) and −B_k[i][j].
    a_pos: Vec<[[usize; NX]; NX]>,
    b_pos: Vec<[[usize; NU]; NX]>,
}

/// The QP with its solver; built once per horizon length.
pub struct Qp {
    lay: Layout,
    bounds: Bounds,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
    /// The last solution: primal step and duals.
    pub step: Vec<f64>,
    pub duals: Vec<f64>,
    pub iterations: u32,
}

/// Offset of x_k / u_k in Δz.
pub fn x_off(k: usize) -> usize {
    k * NZ
}
pub fn u_off(k: usize) -> usize {
    k * NZ + NX
}

impl Qp {
    /// Builds the pattern for horizon `n` with `bounds`; `levenberg` is the LM diagonal.
    pub fn new(n: usize, bounds: &Bounds, qp_max_iter: u32) -> Self {
        let nvar = n * NZ + NX;
        let m_eq = NX * (n + 1);
        let m_in = n * 2 * NU + n * 2 * bounds.state.len();
        let (p, p_diag, p_ne) = build_p(n, nvar);
        let (a, a_pos, b_pos) = build_a(n, nvar, m_eq, bounds);
        // An SQP step needs no 1e-8 accuracy (the line search guards it), and iterative
        // refinement costs as much as the factorization here. Measured on this QP (489
        // variables, 814 rows): 14 IPM iterations at 1.45 ms each with Clarabel's defaults,
        // 11 at 0.88 ms with refinement off and 1e-6 tolerances.
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .iterative_refinement_enable(false)
            .tol_gap_abs(1e-6)
            .tol_gap_rel(1e-6)
            .tol_feas(1e-6)
            .max_iter(qp_max_iter)
            .build()
            .expect("static Clarabel settings are valid");
        Self {
            lay: Layout {
                n,
                nvar,
                m_eq,
                m_in,
                p_diag,
                p_ne,
                a_pos,
                b_pos,
            },
            bounds: bounds.clone(),
            p,
            a,
            q: vec![0.0; nvar],
            b: vec![0.0; m_eq + m_in],
            cones: vec![
                SupportedConeT::ZeroConeT(m_eq),
                SupportedConeT::NonnegativeConeT(m_in),
            ],
            settings,
            solver: None,
            step: vec![0.0; nvar],
            duals: vec![0.0; m_eq + m_in],
            iterations: 0,
        }
    }

    pub fn nvar(&self) -> usize {
        self.lay.nvar
    }

    pub fn m_eq(&self) -> usize {
        self.lay.m_eq
    }

    /// Writes the objective of stage k (k = N is terminal) plus the LM term.
    pub fn set_stage(&mut self, k: usize, d: &StageDerivs, levenberg: f64) {
        let (xo, uo) = (x_off(k), u_off(k));
        self.q[xo..xo + NX].copy_from_slice(&d.gx);
        let pd = &self.lay.p_diag;
        let diag = |i: usize| match i {
            0 => d.h_ne[0][0],
            1 => d.h_ne[1][1],
            2 => d.h_down,
            8 => d.h_yaw,
            12 => d.h_alpha,
            _ => 0.0,
        };
        for i in 0..NX {
            self.p.nzval[pd[xo + i]] = diag(i) + levenberg;
        }
        self.p.nzval[self.lay.p_ne[k]] = d.h_ne[0][1];
        if k < self.lay.n {
            self.q[uo..uo + NU].copy_from_slice(&d.gu);
            for i in 0..NU {
                self.p.nzval[pd[uo + i]] = d.h_u[i] + levenberg;
            }
        }
    }

    /// Writes the dynamics of stage k: −A_k, −B_k and the defect F(x_k, u_k) − x_{k+1}.
    pub fn set_dynamics(&mut self, k: usize, lin: &Linearization, x_next: &State) {
        for i in 0..NX {
            for j in 0..NX {
                self.a.nzval[self.lay.a_pos[k][i][j]] = -lin.a[i][j];
            }
            for j in 0..NU {
                self.a.nzval[self.lay.b_pos[k][i][j]] = -lin.b[i][j];
            }
            self.b[NX * (k + 1) + i] = lin.next[i] - x_next[i];
        }
    }

    /// Writes the initial-state row and all bound rows for the current iterate.
    pub fn set_initial_and_bounds(&mut self, x0: &State, x: &[State], u: &[Input]) {
        for i in 0..NX {
            self.b[i] = x0[i] - x[0][i];
        }
        let mut row = self.lay.m_eq;
        for uk in u.iter().take(self.lay.n) {
            for (v, (lo, hi)) in uk.iter().zip(self.bounds.input) {
                self.b[row] = hi - v;
                self.b[row + 1] = v - lo;
                row += 2;
            }
        }
        for xk in x.iter().take(self.lay.n + 1).skip(1) {
            for &(i, (lo, hi)) in &self.bounds.state {
                self.b[row] = hi - xk[i];
                self.b[row + 1] = xk[i] - lo;
                row += 2;
            }
        }
    }

    /// Solves the QP with the current data. The first call builds the Clarabel solver; later
    /// calls update its values in place.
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
            None => {
                let s = DefaultSolver::new(
                    &self.p,
                    &self.q,
                    &self.a,
                    &self.b,
                    &self.cones,
                    self.settings.clone(),
                )
                .map_err(|e| QpError::Setup(e.to_string()))?;
                self.solver = Some(s);
            }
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
            other => Err(QpError::Status(format!("{other:?}"))),
        }
    }

    /// ‖q + Aᵀ y‖∞ for multipliers `y` (the stationarity part of the KKT residual).
    pub fn stationarity(&self, y: &[f64]) -> f64 {
        let a = &self.a;
        let mut worst: f64 = 0.0;
        for j in 0..a.n {
            let mut g = self.q[j];
            for p in a.colptr[j]..a.colptr[j + 1] {
                g += a.nzval[p] * y[a.rowval[p]];
            }
            worst = worst.max(g.abs());
        }
        worst
    }

    /// The QP's data, for dumping a failed problem to JSON.
    pub fn data(&self) -> QpData {
        QpData {
            n: self.lay.n,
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
    pub n: usize,
    pub p_colptr: Vec<usize>,
    pub p_rowval: Vec<usize>,
    pub p_nzval: Vec<f64>,
    pub a_colptr: Vec<usize>,
    pub a_rowval: Vec<usize>,
    pub a_nzval: Vec<f64>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    pub m_eq: usize,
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
        if i == 1 {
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

type APos = (
    CscMatrix<f64>,
    Vec<[[usize; NX]; NX]>,
    Vec<[[usize; NU]; NX]>,
);

/// A column by column, rows ascending: identity rows, −A_k/−B_k blocks, then bound rows.
fn build_a(n: usize, nvar: usize, m_eq: usize, bounds: &Bounds) -> APos {
    let ns = bounds.state.len();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let mut a_pos = vec![[[0; NX]; NX]; n];
    let mut b_pos = vec![[[0; NU]; NX]; n];
    let u_rows = m_eq;
    let x_rows = m_eq + n * 2 * NU;
    for col in 0..nvar {
        let (k, i) = (col / NZ, col % NZ);
        let mut push = |r: usize, v: f64| {
            rowval.push(r);
            nzval.push(v);
            rowval.len() - 1
        };
        if i < NX {
            push(NX * k + i, 1.0); // Δx_0 row, or +I on x_k in the dynamics of stage k−1
            if k < n {
                for r in 0..NX {
                    a_pos[k][r][i] = push(NX * (k + 1) + r, 0.0);
                }
            }
            if k >= 1 {
                if let Some(s) = bounds.state.iter().position(|&(si, _)| si == i) {
                    let row = x_rows + (k - 1) * 2 * ns + 2 * s;
                    push(row, 1.0);
                    push(row + 1, -1.0);
                }
            }
        } else {
            let j = i - NX;
            for r in 0..NX {
                b_pos[k][r][j] = push(NX * (k + 1) + r, 0.0);
            }
            let row = u_rows + k * 2 * NU + 2 * j;
            push(row, 1.0);
            push(row + 1, -1.0);
        }
        colptr.push(rowval.len());
    }
    let m = m_eq + n * 2 * NU + n * 2 * ns;
    (CscMatrix::new(m, nvar, colptr, rowval, nzval), a_pos, b_pos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;

    #[test]
    fn patterns_are_valid_csc_with_sorted_rows() {
        let bounds = Bounds::new(&VehicleParams::default(), 0.5);
        let qp = Qp::new(3, &bounds, 50);
        for m in [&qp.p, &qp.a] {
            assert!(m.check_format().is_ok());
        }
        assert_eq!(qp.nvar(), 3 * 19 + 14);
        assert_eq!(qp.a.m, 14 * 4 + 3 * 10 + 3 * 8);
        // P is upper triangular: every row index ≤ its column.
        for j in 0..qp.p.n {
            for p in qp.p.colptr[j]..qp.p.colptr[j + 1] {
                assert!(qp.p.rowval[p] <= j);
            }
        }
    }
}
