//! Second-order forward-mode differentiation in two variables (the stage position (x, y)):
//! a value with its gradient and Hessian, so the active pieces of the obstacle cost are
//! differentiated exactly rather than by hand.

use std::ops::{Add, Mul, Sub};

/// f, ∇f and ∇²f (stored as [xx, xy, yy]) of a function of (x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    pub v: f64,
    pub g: [f64; 2],
    pub h: [f64; 3],
}

impl Jet {
    pub const fn cst(v: f64) -> Self {
        Self {
            v,
            g: [0.0; 2],
            h: [0.0; 3],
        }
    }

    /// The independent variable x (i = 0) or y (i = 1) at value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut g = [0.0; 2];
        g[i] = 1.0;
        Self { v, g, h: [0.0; 3] }
    }

    /// φ(self) given φ, φ', φ'' at self.v.
    fn chain(self, f: f64, d1: f64, d2: f64) -> Self {
        let g = self.g;
        Self {
            v: f,
            g: [d1 * g[0], d1 * g[1]],
            h: [
                d1 * self.h[0] + d2 * g[0] * g[0],
                d1 * self.h[1] + d2 * g[0] * g[1],
                d1 * self.h[2] + d2 * g[1] * g[1],
            ],
        }
    }

    pub fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }

    /// |x| with sign(0) = +1, so |x|² keeps its exact derivatives at 0.
    pub fn abs(self) -> Self {
        let s = if self.v < 0.0 { -1.0 } else { 1.0 };
        self.chain(self.v.abs(), s, 0.0)
    }

    pub fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }

    pub fn scale(self, k: f64) -> Self {
        self.chain(self.v * k, k, 0.0)
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet {
            v: self.v + o.v,
            g: [self.g[0] + o.g[0], self.g[1] + o.g[1]],
            h: [self.h[0] + o.h[0], self.h[1] + o.h[1], self.h[2] + o.h[2]],
        }
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        self + o.scale(-1.0)
    }
}

impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        let (a, b) = (self, o);
        Jet {
            v: a.v * b.v,
            g: [a.g[0] * b.v + a.v * b.g[0], a.g[1] * b.v + a.v * b.g[1]],
            h: [
                a.h[0] * b.v + 2.0 * a.g[0] * b.g[0] + a.v * b.h[0],
                a.h[1] * b.v + a.g[0] * b.g[1] + a.g[1] * b.g[0] + a.v * b.h[1],
                a.h[2] * b.v + 2.0 * a.g[1] * b.g[1] + a.v * b.h[2],
            ],
        }
    }
}

/// A 2-vector of jets.
pub type JVec = [Jet; 2];

pub fn dot(a: JVec, b: JVec) -> Jet {
    a[0] * b[0] + a[1] * b[1]
}

pub fn sub(a: JVec, b: JVec) -> JVec {
    [a[0] - b[0], a[1] - b[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_of_exp_and_reciprocal() {
        // GIVEN f(x, y) = exp(x y) / (1 + x²) at (0.4, -0.7)
        let (x0, y0) = (0.4, -0.7);
        let x = Jet::var(x0, 0);
        let y = Jet::var(y0, 1);
        let f = (x * y).exp() * (Jet::cst(1.0) + x * x).recip();
        // THEN value, gradient and Hessian match central differences of the plain function
        let pf = |x: f64, y: f64| (x * y).exp() / (1.0 + x * x);
        let h = 1e-4;
        let fx = (pf(x0 + h, y0) - pf(x0 - h, y0)) / (2.0 * h);
        let fy = (pf(x0, y0 + h) - pf(x0, y0 - h)) / (2.0 * h);
        let fxx = (pf(x0 + h, y0) - 2.0 * pf(x0, y0) + pf(x0 - h, y0)) / (h * h);
        let fxy = (pf(x0 + h, y0 + h) - pf(x0 + h, y0 - h) - pf(x0 - h, y0 + h)
            + pf(x0 - h, y0 - h))
            / (4.0 * h * h);
        assert!((f.v - pf(x0, y0)).abs() < 1e-14);
        assert!((f.g[0] - fx).abs() < 1e-7 && (f.g[1] - fy).abs() < 1e-7);
        assert!((f.h[0] - fxx).abs() < 1e-5 && (f.h[1] - fxy).abs() < 1e-5);
    }
}
