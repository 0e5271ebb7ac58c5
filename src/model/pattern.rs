//! Structural sparsity of the discretized map's Jacobians, derived from the model itself.
//!
//! [`Deps`] is a [`Real`] that carries no value, only the set of independent variables it
//! depends on (a bit per state and input). Running the same RK4 integrator on it gives, for
//! each output, every variable that can reach it through some operation: the structural
//! nonzeros of A = ∂F/∂x and B = ∂F/∂u. The pattern is conservative (a product with a zero
//! constant still counts), so no nonzero of any Jacobian lies outside it; the QP declares only
//! these entries.

use super::discretize::Discretizer;
use super::dual::Real;
use super::dynamics::{NU, NX};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The variables a quantity depends on: bit i for state i, bit NX + j for input j.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Deps(u32);

impl Deps {
    fn var(i: usize) -> Self {
        Self(1 << i)
    }

    fn has(self, i: usize) -> bool {
        self.0 & (1 << i) != 0
    }
}

macro_rules! union_op {
    ($tr:ident, $f:ident) => {
        impl $tr for Deps {
            type Output = Self;
            // Any arithmetic combines dependencies: the result depends on both operands.
            #[allow(clippy::suspicious_arithmetic_impl)]
            fn $f(self, o: Self) -> Self {
                Self(self.0 | o.0)
            }
        }
        impl $tr<f64> for Deps {
            type Output = Self;
            fn $f(self, _: f64) -> Self {
                self
            }
        }
    };
}
union_op!(Add, add);
union_op!(Sub, sub);
union_op!(Mul, mul);
union_op!(Div, div);

impl Neg for Deps {
    type Output = Self;
    fn neg(self) -> Self {
        self
    }
}

impl Real for Deps {
    fn cst(_: f64) -> Self {
        Self(0)
    }
    /// A dependency set has no value; the model must not branch on it.
    fn re(&self) -> f64 {
        0.0
    }
    fn sin(self) -> Self {
        self
    }
    fn cos(self) -> Self {
        self
    }
}

/// Which entries of A (NX × NX) and B (NX × NU) can be nonzero.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JacobianPattern {
    /// `a[i][j]`: whether ∂F_i/∂x_j can be nonzero.
    pub a: [[bool; NX]; NX],
    /// `b[i][j]`: whether ∂F_i/∂u_j can be nonzero.
    pub b: [[bool; NU]; NX],
}

impl JacobianPattern {
    /// Structural nonzeros of A and B.
    pub fn count(&self) -> usize {
        let n = |rows: &[bool]| rows.iter().filter(|v| **v).count();
        self.a.iter().map(|r| n(r)).sum::<usize>() + self.b.iter().map(|r| n(r)).sum::<usize>()
    }
}

impl Discretizer {
    /// The structural pattern of this integrator's Jacobians (the same RK4 steps, run on
    /// dependency sets).
    pub fn jacobian_pattern(&self) -> JacobianPattern {
        let x: [Deps; NX] = std::array::from_fn(Deps::var);
        let u: [Deps; NU] = std::array::from_fn(|j| Deps::var(NX + j));
        let out = self.integrate(&x, &u);
        JacobianPattern {
            a: std::array::from_fn(|i| std::array::from_fn(|j| out[i].has(j))),
            b: std::array::from_fn(|i| std::array::from_fn(|j| out[i].has(NX + j))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::dynamics::ix;
    use super::super::params::VehicleParams;
    use super::*;

    /// A deterministic spread of states and inputs over the flight envelope.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn no_jacobian_entry_lies_outside_the_pattern() {
        // GIVEN 2000 states and inputs across the envelope (tilts to ±0.8 rad, any yaw, the
        // whole joint range, rates ±3 rad/s, thrusts within bounds)
        for substeps in [1, 3] {
            let d = Discretizer::new(VehicleParams::default(), 0.1, substeps);
            let pat = d.jacobian_pattern();
            let mut seed = 7u64;
            let mut seen = JacobianPattern {
                a: [[false; NX]; NX],
                b: [[false; NU]; NX],
            };
            for _ in 0..2000 {
                let mut x: [f64; NX] = std::array::from_fn(|_| 3.0 * lcg(&mut seed));
                x[ix::ROLL] *= 0.27;
                x[ix::PITCH] *= 0.27;
                x[ix::ALPHA] = 0.8 + 0.78 * lcg(&mut seed);
                let u = std::array::from_fn(|j| {
                    if j < 4 {
                        5.5 + 3.0 * lcg(&mut seed)
                    } else {
                        lcg(&mut seed)
                    }
                });
                let lin = d.linearize(&x, &u);
                for i in 0..NX {
                    for j in 0..NX {
                        // THEN every nonzero is declared
                        assert!(pat.a[i][j] || lin.a[i][j] == 0.0, "A[{i}][{j}]");
                        seen.a[i][j] |= lin.a[i][j] != 0.0;
                    }
                    for j in 0..NU {
                        assert!(pat.b[i][j] || lin.b[i][j] == 0.0, "B[{i}][{j}]");
                        seen.b[i][j] |= lin.b[i][j] != 0.0;
                    }
                }
            }
            // AND the pattern is tight: every declared entry was nonzero somewhere, and it is
            // far from dense (266 entries).
            assert_eq!(seen, pat, "substeps {substeps}");
            assert!(pat.count() < 200, "{} entries", pat.count());
        }
    }
}
