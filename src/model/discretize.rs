//! The discretized map x_{k+1} = F(x_k, u_k): RK4 over dt with M substeps, and its exact
//! Jacobians by forward-mode differentiation of the same integrator.

use super::dual::{Dual, Real};
use super::dynamics::{f, Input, State, NU, NX};
use super::params::VehicleParams;

const NZ: usize = NX + NU;

/// F(x, u) and its Jacobians A = ∂F/∂x (row-major NX×NX) and B = ∂F/∂u (NX×NU).
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// x_{k+1} = F(x_k, u_k).
    pub next: State,
    /// A = ∂F/∂x.
    pub a: [[f64; NX]; NX],
    /// B = ∂F/∂u.
    pub b: [[f64; NU]; NX],
}

/// An RK4 integrator of `f` over `dt_s` in `substeps` equal steps.
#[derive(Debug, Clone)]
pub struct Discretizer {
    /// The vehicle the dynamics are of.
    pub params: VehicleParams,
    /// Stage length dt, s.
    pub dt_s: f64,
    /// RK4 steps per stage (at least 1).
    pub substeps: usize,
}

fn rk4_step<T: Real>(prm: &VehicleParams, x: &[T; NX], u: &[T; NU], h: f64) -> [T; NX] {
    let axpy =
        |x: &[T; NX], k: &[T; NX], a: f64| -> [T; NX] { std::array::from_fn(|i| x[i] + k[i] * a) };
    let k1 = f(prm, x, u);
    let k2 = f(prm, &axpy(x, &k1, 0.5 * h), u);
    let k3 = f(prm, &axpy(x, &k2, 0.5 * h), u);
    let k4 = f(prm, &axpy(x, &k3, h), u);
    std::array::from_fn(|i| x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0))
}

impl Discretizer {
    /// RK4 over `dt_s` in `substeps` steps (0 counts as 1).
    pub fn new(params: VehicleParams, dt_s: f64, substeps: usize) -> Self {
        Self {
            params,
            dt_s,
            substeps: substeps.max(1),
        }
    }

    pub(super) fn integrate<T: Real>(&self, x: &[T; NX], u: &[T; NU]) -> [T; NX] {
        let h = self.dt_s / self.substeps as f64;
        let mut x = *x;
        for _ in 0..self.substeps {
            x = rk4_step(&self.params, &x, u, h);
        }
        x
    }

    /// F(x, u) alone.
    pub fn step(&self, x: &State, u: &Input) -> State {
        self.integrate(x, u)
    }

    /// F(x, u) with its exact Jacobians (derivatives carried through every RK4 stage).
    pub fn linearize(&self, x: &State, u: &Input) -> Linearization {
        let xd: [Dual<NZ>; NX] = std::array::from_fn(|i| Dual::var(x[i], i));
        let ud: [Dual<NZ>; NU] = std::array::from_fn(|i| Dual::var(u[i], NX + i));
        let out = self.integrate(&xd, &ud);
        Linearization {
            next: std::array::from_fn(|i| out[i].v),
            a: std::array::from_fn(|i| std::array::from_fn(|j| out[i].d[j])),
            b: std::array::from_fn(|i| std::array::from_fn(|j| out[i].d[NX + j])),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::dynamics::{hover_input, hover_state, ix};
    use super::*;
    use proptest::prelude::*;

    fn disc() -> Discretizer {
        Discretizer::new(VehicleParams::default(), 0.1, 2)
    }

    fn sample_state() -> impl Strategy<Value = (State, Input)> {
        (
            proptest::array::uniform14(-1.0f64..1.0),
            proptest::array::uniform5(-1.0f64..1.0),
        )
            .prop_map(|(xs, us)| {
                let mut x = xs;
                x[ix::ROLL] *= 0.5;
                x[ix::PITCH] *= 0.5;
                x[ix::YAW] *= 3.0;
                x[ix::ALPHA] = 0.8 + 0.75 * x[ix::ALPHA];
                let u = [
                    5.5 + 3.0 * us[0],
                    5.5 + 3.0 * us[1],
                    5.5 + 3.0 * us[2],
                    5.5 + 3.0 * us[3],
                    us[4],
                ];
                (x, u)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn jacobians_match_central_differences((x, u) in sample_state()) {
            let d = disc();
            let lin = d.linearize(&x, &u);
            let h = 1e-6;
            for j in 0..NX + NU {
                let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
                if j < NX { xp[j] += h; xm[j] -= h; } else { up[j - NX] += h; um[j - NX] -= h; }
                let (fp, fm) = (d.step(&xp, &up), d.step(&xm, &um));
                for i in 0..NX {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let ad = if j < NX { lin.a[i][j] } else { lin.b[i][j - NX] };
                    let err = (fd - ad).abs() / (1.0 + ad.abs().max(fd.abs()));
                    prop_assert!(err < 1e-6, "d F{i} / d z{j}: ad {ad} fd {fd}");
                }
            }
        }
    }

    #[test]
    fn linearize_value_equals_step() {
        let d = disc();
        let mut x = hover_state([0.3, 0.2, -1.0], 0.4);
        x[ix::P] = 0.2;
        let u = [6.0, 5.0, 4.5, 6.5, 0.2];
        let lin = d.linearize(&x, &u);
        assert_eq!(lin.next, d.step(&x, &u));
    }

    #[test]
    fn rk4_converges_at_fourth_order_to_a_fine_integration() {
        // GIVEN an aggressive manoeuvre over one 0.1 s stage (2 N differential thrust)
        let prm = VehicleParams::default();
        let mut x = hover_state([0.0, 0.0, -1.0], 0.3);
        x[ix::VN] = 1.0;
        x[ix::ROLL] = 0.2;
        x[ix::Q] = 0.5;
        x[ix::ALPHA] = 0.4;
        let u = [7.0, 5.0, 6.0, 4.0, 0.8];
        let fine = Discretizer::new(prm.clone(), 0.1, 2000).step(&x, &u);
        let err = |m: usize| {
            let y = Discretizer::new(prm.clone(), 0.1, m).step(&x, &u);
            (0..NX).map(|i| (y[i] - fine[i]).abs()).fold(0.0, f64::max)
        };
        // THEN halving the step cuts the error ~16x (fourth order) and M = 8 is within 1e-5
        let (e2, e4, e8) = (err(2), err(4), err(8));
        assert!(e2 / e4 > 10.0 && e4 / e8 > 10.0, "{e2} {e4} {e8}");
        assert!(e8 < 1e-5, "{e8}");
    }

    #[test]
    fn hover_is_a_fixed_point_of_the_discrete_map() {
        let d = disc();
        let x = hover_state([1.0, 2.0, -1.2], 1.0);
        let next = d.step(&x, &hover_input(&d.params));
        for i in 0..NX {
            assert!((next[i] - x[i]).abs() < 1e-12);
        }
    }
}
