//! Forward-mode automatic differentiation: a scalar trait implemented by `f64` and by
//! [`Dual`], so the dynamics are written once and the discretized map's Jacobians are exact
//! (no finite differences outside tests).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic the dynamics need.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The constant `v` (zero derivatives for a dual).
    fn cst(v: f64) -> Self;
    /// The value, without derivatives.
    fn re(&self) -> f64;
    /// sin, with its derivative.
    fn sin(self) -> Self;
    /// cos, with its derivative.
    fn cos(self) -> Self;
}

impl Real for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn re(&self) -> f64 {
        *self
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// A value with its derivatives along `N` seed directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub v: f64,
    /// Its derivatives along each seed direction.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The `i`-th independent variable with value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut d = [0.0; N];
        d[i] = 1.0;
        Self { v, d }
    }

    fn chain(self, v: f64, dv: f64) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= dv);
        Self { v, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        self.d.iter_mut().zip(o.d).for_each(|(a, b)| *a += b);
        self
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        self.d.iter_mut().zip(o.d).for_each(|(a, b)| *a -= b);
        self
    }
}

// The product rule adds: (ab)' = a'b + ab'.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // The product rule (a + a'ε)(b + b'ε) = ab + (a'b + ab')ε needs the `+`.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(mut self, o: Self) -> Self {
        let (a, b) = (self.v, o.v);
        self.d
            .iter_mut()
            .zip(o.d)
            .for_each(|(x, y)| *x = *x * b + a * y);
        self.v = a * b;
        self
    }
}

// The quotient rule subtracts: (a/b)' = (a' − (a/b) b') / b.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    fn div(mut self, o: Self) -> Self {
        let (a, b) = (self.v, o.v);
        let inv = 1.0 / b;
        let q = a * inv;
        self.d
            .iter_mut()
            .zip(o.d)
            .for_each(|(x, y)| *x = (*x - q * y) * inv);
        self.v = q;
        self
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.chain(-self.v, -1.0)
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    fn add(mut self, o: f64) -> Self {
        self.v += o;
        self
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    fn sub(mut self, o: f64) -> Self {
        self.v -= o;
        self
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        self.chain(self.v * o, o)
    }
}

impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    fn div(self, o: f64) -> Self {
        self.chain(self.v / o, 1.0 / o)
    }
}

impl<const N: usize> Real for Dual<N> {
    fn cst(v: f64) -> Self {
        Self { v, d: [0.0; N] }
    }
    fn re(&self) -> f64 {
        self.v
    }
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_quotient_and_trig_rules() {
        // GIVEN y = sin(x0) * x1 / (x0 + 2) at (0.3, 1.7)
        let x0 = Dual::<2>::var(0.3, 0);
        let x1 = Dual::<2>::var(1.7, 1);
        let y = x0.sin() * x1 / (x0 + 2.0);
        // THEN dy/dx0 = x1 (cos x0 (x0+2) − sin x0) / (x0+2)², dy/dx1 = sin x0 / (x0+2)
        let (a, b) = (0.3f64, 1.7f64);
        let d0 = b * (a.cos() * (a + 2.0) - a.sin()) / (a + 2.0).powi(2);
        let d1 = a.sin() / (a + 2.0);
        assert!((y.d[0] - d0).abs() < 1e-15 && (y.d[1] - d1).abs() < 1e-15);
        assert!((y.v - a.sin() * b / (a + 2.0)).abs() < 1e-15);
    }
}
