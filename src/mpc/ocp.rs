//! The optimal control problem (paper Section III-B/F): horizon, bounds, and the
//! objective dt·Σ_{k<N} ℓ_k + ℓ_N with its gradient and (PSD) Gauss–Newton Hessian.
//!
//! ℓ_k = ½‖y_k − y_ref‖²_{W_y} + ½‖u_k − u_hover‖²_{W_u} + J_o(p_k), y = (north, east, down, ψ, α);
//! ℓ_N tracks position, yaw and α only (no obstacle, no control).

use super::clearance::{Clearance, ClearanceParams};
use crate::config::{CostConfig, MpcConfig, SafetyConfig};
use crate::cost::{ObstacleCost, ObstacleParams, TrackingWeights};
use crate::model::{hover_input, ix, Discretizer, Input, State, VehicleParams, NU, NX};
use crate::reference::StageRef;

/// Box bounds on one variable: lower, upper.
pub type Bound = (f64, f64);

/// The state components bounded on x_1 … x_N, with their bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Bounds on u = [u1 … u4 thrusts, N; u_α joint torque, N·m] (the paper's constraints).
    pub input: [Bound; NU],
    /// (state index, bound) pairs.
    pub state: Vec<(usize, Bound)>,
    /// The horizontal speed bound, whose entries in `state` vary with the node.
    pub speed: Option<SpeedBound>,
}

/// |v_N|, |v_E| ≤ `max_mps` on the planned nodes, except where the measured state is faster on
/// an axis: there node k may keep what braking at `decel_mps2` leaves by then,
/// |v₀| − decel·k·dt. A hard bound on node 1 alone would make the QP infeasible whenever a
/// gust or the follower's overshoot puts the vehicle above it (measured: a noisy
/// cluttered_pillars flight then failed ten cycles and touched a pillar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedBound {
    /// The bound per axis, m/s.
    pub max_mps: f64,
    /// The deceleration the relaxed bound allows for, m/s².
    pub decel_mps2: f64,
    /// Stage length, s.
    pub dt_s: f64,
}

impl Bounds {
    /// Thrust and joint-torque bounds of `prm`; roll and pitch within ±`tilt_max_rad`, α in
    /// [0, α_max] and |α̇| within the servo rate.
    pub fn new(prm: &VehicleParams, tilt_max_rad: f64) -> Self {
        let t = (prm.thrust_min_n, prm.thrust_max_n);
        let tau = prm.joint_torque_max_nm;
        Self {
            input: [t, t, t, t, (-tau, tau)],
            state: vec![
                (ix::ROLL, (-tilt_max_rad, tilt_max_rad)),
                (ix::PITCH, (-tilt_max_rad, tilt_max_rad)),
                (ix::ALPHA, (0.0, prm.joint_max_rad)),
                (
                    ix::ALPHA_DOT,
                    (-prm.servo_rate_max_radps, prm.servo_rate_max_radps),
                ),
            ],
            speed: None,
        }
    }

    /// Adds |r| ≤ `max_radps` on the body yaw rate (0: none).
    pub fn with_yaw_rate(mut self, max_radps: f64) -> Self {
        if max_radps > 0.0 {
            self.state.push((ix::R, (-max_radps, max_radps)));
        }
        self
    }

    /// Adds the horizontal speed bound (`max_mps` 0: none; see [`SpeedBound`]).
    pub fn with_speed(mut self, max_mps: f64, decel_mps2: f64, dt_s: f64) -> Self {
        if max_mps > 0.0 {
            self.state.push((ix::VN, (-max_mps, max_mps)));
            self.state.push((ix::VE, (-max_mps, max_mps)));
            self.speed = Some(SpeedBound {
                max_mps,
                decel_mps2,
                dt_s,
            });
        }
        self
    }

    /// The bound of state `i` (listed in `state` with `b`) at node `k` ≥ 1, the measured state
    /// being `x0`.
    pub fn state_at(&self, k: usize, i: usize, b: Bound, x0: &State) -> Bound {
        match self.speed {
            Some(s) if i == ix::VN || i == ix::VE => {
                let braked = x0[i].abs() - s.decel_mps2 * k as f64 * s.dt_s;
                let v = braked.max(s.max_mps);
                (-v, v)
            }
            _ => b,
        }
    }

    /// Moves a trajectory inside the bounds (the line search keeps it there); `x[0]` is the
    /// measured state.
    pub fn clamp(&self, x: &mut [State], u: &mut [Input]) {
        for uk in u.iter_mut() {
            for (v, (lo, hi)) in uk.iter_mut().zip(self.input) {
                *v = v.clamp(lo, hi);
            }
        }
        let Some((x0, rest)) = x.split_first_mut() else {
            return;
        };
        for (k, xk) in rest.iter_mut().enumerate() {
            for &(i, b) in &self.state {
                let (lo, hi) = self.state_at(k + 1, i, b, x0);
                xk[i] = xk[i].clamp(lo, hi);
            }
        }
    }
}

/// The cost split the planner reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CostSplit {
    /// J_y: position, yaw and joint-angle tracking (Eq. 9).
    pub tracking: f64,
    /// J_u: thrust and joint-torque effort (Eq. 10).
    pub control: f64,
    /// J_o: the obstacle cost (Eq. 11).
    pub obstacle: f64,
}

impl CostSplit {
    /// J_y + J_u + J_o (Eq. 8).
    pub fn total(&self) -> f64 {
        self.tracking + self.control + self.obstacle
    }
}

/// Gradient and Hessian of one stage's cost (already scaled by dt where it applies).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageDerivs {
    /// Gradient in x.
    pub gx: [f64; NX],
    /// Gradient in u.
    pub gu: [f64; NU],
    /// The (north, east) block.
    pub h_ne: [[f64; 2]; 2],
    /// Diagonal entry for down …
    pub h_down: f64,
    /// … ψ.
    pub h_yaw: f64,
    /// … α.
    pub h_alpha: f64,
    /// Diagonal of the Hessian in u.
    pub h_u: [f64; NU],
}

/// Everything that defines the OCP except the data that changes every cycle.
#[derive(Debug, Clone)]
pub struct Ocp {
    /// Horizon N, stages.
    pub n: usize,
    /// Stage length, s.
    pub dt_s: f64,
    /// The RK4 discretization F with its Jacobians.
    pub disc: Discretizer,
    /// Input and state bounds.
    pub bounds: Bounds,
    /// The tracking and control weights.
    pub weights: TrackingWeights,
    /// The obstacle cost J_o with the reduction factor.
    pub obstacle: ObstacleCost,
    /// The footprint clearance rows (None: the soft obstacle cost alone).
    pub clearance: Option<Clearance>,
    /// The hover input u_hover, the reference the control cost weighs deviations from.
    pub u_hover: Input,
}

impl Ocp {
    /// `safety`: the clearance margin every prop disc keeps beyond its radius, and the braking
    /// deceleration the speed bound allows for.
    pub fn new(
        prm: &VehicleParams,
        mpc: &MpcConfig,
        cost: &CostConfig,
        safety: &SafetyConfig,
    ) -> Self {
        let margin_m = safety.clearance_margin_m;
        let clearance = mpc
            .clearance_constraints
            .then(|| Clearance::new(ClearanceParams::new(mpc, margin_m), prm));
        let tilt_max_rad = mpc.tilt_max_deg.to_radians();
        Self {
            n: mpc.horizon_steps,
            dt_s: mpc.dt_s,
            disc: Discretizer::new(prm.clone(), mpc.dt_s, mpc.rk4_substeps),
            bounds: Bounds::new(prm, tilt_max_rad)
                .with_yaw_rate(mpc.yaw_rate_max_radps)
                .with_speed(mpc.speed_max_mps, safety.brake_decel_mps2, mpc.dt_s),
            weights: TrackingWeights::from(cost),
            obstacle: ObstacleCost::new(ObstacleParams::from(cost)),
            clearance,
            u_hover: hover_input(prm),
        }
    }

    fn tracking_terms(&self, x: &State, r: &StageRef) -> ([f64; 2], [[f64; 2]; 2], [f64; 3]) {
        let e = [x[ix::PN] - r.p_ned_m[0], x[ix::PE] - r.p_ned_m[1]];
        let w = self.weights.horizontal(r.path_dir_rad, r.at_goal);
        let rest = [
            x[ix::PD] - r.p_ned_m[2],
            x[ix::YAW] - r.yaw_rad,
            x[ix::ALPHA] - r.alpha_rad,
        ];
        (e, w, rest)
    }

    fn tracking_value(&self, x: &State, r: &StageRef) -> f64 {
        let (e, w, rest) = self.tracking_terms(x, r);
        let wt = &self.weights;
        0.5 * (e[0] * (w[0][0] * e[0] + w[0][1] * e[1]) + e[1] * (w[1][0] * e[0] + w[1][1] * e[1]))
            + 0.5
                * (wt.altitude * rest[0].powi(2)
                    + wt.yaw * rest[1].powi(2)
                    + wt.joint * rest[2].powi(2))
    }

    fn control_value(&self, u: &Input) -> f64 {
        let wu = self.weights.control();
        (0..NU)
            .map(|i| 0.5 * wu[i] * (u[i] - self.u_hover[i]).powi(2))
            .sum()
    }

    /// The objective split into its parts (the obstacle segments must be set on `obstacle`).
    pub fn cost(&mut self, x: &[State], u: &[Input], refs: &[StageRef]) -> CostSplit {
        let mut c = CostSplit::default();
        for k in 0..self.n {
            c.tracking += self.dt_s * self.tracking_value(&x[k], &refs[k]);
            c.control += self.dt_s * self.control_value(&u[k]);
            c.obstacle += self.dt_s * self.obstacle.value([x[k][ix::PN], x[k][ix::PE]]).0;
        }
        c.tracking += self.tracking_value(&x[self.n], &refs[self.n]);
        c
    }

    /// Gradient and PSD Hessian of stage k (k = N: the terminal cost).
    pub fn stage_derivs(
        &mut self,
        k: usize,
        x: &State,
        u: Option<&Input>,
        r: &StageRef,
    ) -> StageDerivs {
        let terminal = k == self.n;
        let s = if terminal { 1.0 } else { self.dt_s };
        let (e, w, rest) = self.tracking_terms(x, r);
        let wt = self.weights;
        let mut d = StageDerivs::default();
        d.gx[ix::PN] = s * (w[0][0] * e[0] + w[0][1] * e[1]);
        d.gx[ix::PE] = s * (w[1][0] * e[0] + w[1][1] * e[1]);
        d.gx[ix::PD] = s * wt.altitude * rest[0];
        d.gx[ix::YAW] = s * wt.yaw * rest[1];
        d.gx[ix::ALPHA] = s * wt.joint * rest[2];
        d.h_ne = [[s * w[0][0], s * w[0][1]], [s * w[1][0], s * w[1][1]]];
        d.h_down = s * wt.altitude;
        d.h_yaw = s * wt.yaw;
        d.h_alpha = s * wt.joint;
        if !terminal {
            let o = self.obstacle.eval([x[ix::PN], x[ix::PE]]);
            d.gx[ix::PN] += s * o.grad[0];
            d.gx[ix::PE] += s * o.grad[1];
            for (i, row) in o.hess_psd.iter().enumerate() {
                for (j, h) in row.iter().enumerate() {
                    d.h_ne[i][j] += s * h;
                }
            }
        }
        if let Some(u) = u {
            let wu = wt.control();
            for i in 0..NU {
                d.gu[i] = s * wu[i] * (u[i] - self.u_hover[i]);
                d.h_u[i] = s * wu[i];
            }
        }
        d
    }

    /// The clearance violation V = Σ_{k=1..N} (r_prop + margin − min h(x_k))⁺ against every
    /// seen segment, m (0 without clearance constraints).
    pub fn clearance_violation(&self, x: &[State]) -> f64 {
        self.clearance
            .as_ref()
            .map_or(0.0, |c| x.iter().skip(1).map(|xk| c.violation(xk)).sum())
    }

    /// The largest single-stage violation of the margin, m (0 without constraints).
    pub fn clearance_slack_m(&self, x: &[State]) -> f64 {
        self.clearance.as_ref().map_or(0.0, |c| {
            x.iter()
                .skip(1)
                .map(|xk| c.violation(xk))
                .fold(0.0, f64::max)
        })
    }

    /// Dynamics defects c_k = F(x_k, u_k) − x_{k+1} and the initial-state defect, as their
    /// ℓ1 and ℓ∞ norms.
    pub fn defects(&self, x0: &State, x: &[State], u: &[Input]) -> (f64, f64) {
        let mut l1 = 0.0;
        let mut linf: f64 = 0.0;
        let mut add = |v: f64| {
            l1 += v.abs();
            linf = linf.max(v.abs());
        };
        for i in 0..NX {
            add(x0[i] - x[0][i]);
        }
        for k in 0..self.n {
            let next = self.disc.step(&x[k], &u[k]);
            for i in 0..NX {
                add(next[i] - x[k + 1][i]);
            }
        }
        (l1, linf)
    }
}
