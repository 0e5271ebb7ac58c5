//! The obstacle cost with the cost reduction factor (paper Eq. 11, Algorithm 2;
//! docs/ARCHITECTURE.md §4).
//!
//! J_o(p) = W_o · (1 − (μ² − 1)²) · exp(1 − d*²/d0²) = W_o · μ²(2 − μ²) · exp(1 − d*²/d0²)
//!
//! d* is the distance from the stage position p (north, east; m) to the nearest segment point
//! q*. For every other segment i with closest point q_i, Δ_i = q* − q_i and
//! s_i = |v1' + v2'| / (|v1'| + |v2'|), with v1 = q* − p, v2 = q_i − p projected onto Δ_i;
//! μ = min(1, min_i s_i). The projections are only needed up to the common factor |Δ_i|, so
//! with A = v1·Δ_i and B = v2·Δ_i, s_i = |A + B| / (|A| + |B|) — no square root.
//!
//! The search over segments runs in plain f64; only the active pieces (the nearest segment and
//! the one that sets μ) are re-evaluated with `Jet` for the exact gradient and Hessian of the
//! piecewise-smooth cost. The Hessian handed to the QP is that exact 2×2 matrix with its
//! eigenvalues clipped at zero. It is never a square-root residual √(2 J_o): √J_o ∝ |μ| has a
//! kink on the passage centre line, and Gauss–Newton on it stalls (docs/ARCHITECTURE.md §4).

use super::jet::{dot, sub, JVec, Jet};
use crate::config::CostConfig;
use crate::perception::Segment;

/// Below this |Δ_i|², the two closest points are one and the pair forms no passage (s_i = 1).
/// It also keeps s_i finite: |A| + |B| ≥ |A − B| = |Δ_i|², so the denominator is at least
/// this.
const DEGENERATE_DELTA2: f64 = 1e-12;

/// Weights of the obstacle cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleParams {
    /// W_o.
    pub weight: f64,
    /// d0, m.
    pub d0_m: f64,
    /// The cost reduction factor; false = the standard repulsive cost (μ ≡ 1).
    pub crf: bool,
}

impl From<&CostConfig> for ObstacleParams {
    fn from(c: &CostConfig) -> Self {
        Self {
            weight: c.obstacle_weight,
            d0_m: c.d0_m,
            crf: c.crf,
        }
    }
}

/// J_o at one position with its derivatives with respect to (north, east).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObstacleEval {
    /// J_o.
    pub value: f64,
    /// ∂J_o/∂(north, east).
    pub grad: [f64; 2],
    /// The exact Hessian [[xx, xy], [xy, yy]] with eigenvalues clipped at 0 (PSD).
    pub hess_psd: [[f64; 2]; 2],
    /// The cost reduction factor μ ∈ [0, 1] (1 with the baseline cost or one-sided obstacles).
    pub mu: f64,
    /// d*, m (infinite with no segments).
    pub d_star_m: f64,
}

#[derive(Debug, Clone, Copy)]
struct Seg {
    a: [f64; 2],
    d: [f64; 2],
    inv_len2: f64,
    cluster: usize,
}

/// Which pieces are active at p.
#[derive(Debug, Clone, Copy)]
struct Active {
    nearest: usize,
    d2: f64,
    /// The segment that sets μ, with μ² (None: μ = 1).
    mu_from: Option<(usize, f64)>,
}

/// The obstacle cost over one set of segments; buffers are reused across calls.
#[derive(Debug, Clone)]
pub struct ObstacleCost {
    params: ObstacleParams,
    segs: Vec<Seg>,
    closest: Vec<[f64; 2]>,
}

impl ObstacleCost {
    /// The cost with `params`; buffers for 64 segments to start.
    pub fn new(params: ObstacleParams) -> Self {
        Self {
            params,
            segs: Vec::with_capacity(64),
            closest: Vec::with_capacity(64),
        }
    }

    /// W_o, d0 and whether the reduction factor is on.
    pub fn params(&self) -> &ObstacleParams {
        &self.params
    }

    /// Replaces the segment set (world frame). Segments with a non-finite coordinate are
    /// skipped; zero-length segments are points.
    pub fn set_segments(&mut self, segments: &[Segment]) {
        self.segs.clear();
        for s in segments {
            let finite = s.start_m.iter().chain(&s.end_m).all(|v| v.is_finite());
            if !finite {
                continue;
            }
            let d = [s.end_m[0] - s.start_m[0], s.end_m[1] - s.start_m[1]];
            let len2 = d[0] * d[0] + d[1] * d[1];
            self.segs.push(Seg {
                a: s.start_m,
                d,
                inv_len2: if len2 > 1e-18 { 1.0 / len2 } else { 0.0 },
                cluster: s.cluster,
            });
        }
        self.closest.resize(self.segs.len(), [0.0; 2]);
    }

    fn locate(&mut self, p: [f64; 2]) -> Option<Active> {
        let mut best = (usize::MAX, f64::INFINITY);
        for (i, s) in self.segs.iter().enumerate() {
            let t = seg_param(s, p);
            let q = [s.a[0] + t * s.d[0], s.a[1] + t * s.d[1]];
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            self.closest[i] = q;
            if d2 < best.1 {
                best = (i, d2);
            }
        }
        if best.0 == usize::MAX {
            return None;
        }
        let (nearest, d2) = best;
        let mu_from = if self.params.crf {
            self.min_ratio(p, nearest)
        } else {
            None
        };
        Some(Active {
            nearest,
            d2,
            mu_from,
        })
    }

    /// Algorithm 2 step 2: the segment with the smallest s_i, with s_i² (None if all are 1).
    fn min_ratio(&self, p: [f64; 2], nearest: usize) -> Option<(usize, f64)> {
        let qs = self.closest[nearest];
        let cluster = self.segs[nearest].cluster;
        let mut best: Option<(usize, f64)> = None;
        for (i, qi) in self.closest.iter().enumerate() {
            if i == nearest || self.segs[i].cluster == cluster {
                continue; // one obstacle never forms a passage with itself
            }
            let delta = [qs[0] - qi[0], qs[1] - qi[1]];
            let delta2 = delta[0] * delta[0] + delta[1] * delta[1];
            if delta2 < DEGENERATE_DELTA2 {
                continue;
            }
            let a = (qs[0] - p[0]) * delta[0] + (qs[1] - p[1]) * delta[1];
            let b = (qi[0] - p[0]) * delta[0] + (qi[1] - p[1]) * delta[1];
            let s2 = ((a + b) / (a.abs() + b.abs())).powi(2);
            if s2 < 1.0 && best.is_none_or(|(_, m)| s2 < m) {
                best = Some((i, s2));
            }
        }
        best
    }

    /// J_o alone (for line searches and cost maps), with μ and d*.
    pub fn value(&mut self, p: [f64; 2]) -> (f64, f64, f64) {
        match self.locate(p) {
            None => (0.0, 1.0, f64::INFINITY),
            Some(act) => {
                let mu2 = act.mu_from.map_or(1.0, |(_, m)| m);
                let w = self.params.weight;
                let j = w * mu2 * (2.0 - mu2) * (1.0 - act.d2 / self.params.d0_m.powi(2)).exp();
                (j, mu2.sqrt(), act.d2.sqrt())
            }
        }
    }

    /// J_o with its gradient and clipped exact Hessian at p (north, east; m).
    pub fn eval(&mut self, p: [f64; 2]) -> ObstacleEval {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return ObstacleEval {
                mu: 1.0,
                d_star_m: f64::INFINITY,
                ..Default::default()
            };
        }
        let Some(act) = self.locate(p) else {
            return ObstacleEval {
                mu: 1.0,
                d_star_m: f64::INFINITY,
                ..Default::default()
            };
        };
        let pj = [Jet::var(p[0], 0), Jet::var(p[1], 1)];
        let qs = closest_jet(&self.segs[act.nearest], pj);
        let vs = sub(qs, pj);
        let d2 = dot(vs, vs);
        let mu2 = match act.mu_from {
            None => Jet::cst(1.0),
            Some((i, _)) => {
                let qi = closest_jet(&self.segs[i], pj);
                let delta = sub(qs, qi);
                let a = dot(vs, delta);
                let b = dot(sub(qi, pj), delta);
                let num = a + b;
                let den = a.abs() + b.abs();
                let r = num * den.recip();
                r * r
            }
        };
        let inv_d02 = 1.0 / self.params.d0_m.powi(2);
        let shape = mu2 * (Jet::cst(2.0) - mu2);
        let radial = (Jet::cst(1.0) - d2.scale(inv_d02)).exp();
        let j = (shape * radial).scale(self.params.weight);
        let mu = mu2.v.clamp(0.0, 1.0).sqrt();
        ObstacleEval {
            value: j.v,
            grad: j.g,
            hess_psd: clip_psd(j.h),
            mu,
            d_star_m: d2.v.max(0.0).sqrt(),
        }
    }
}

/// Closest-point parameter t ∈ [0, 1] of p on segment s (0 for a zero-length segment).
fn seg_param(s: &Seg, p: [f64; 2]) -> f64 {
    let t = ((p[0] - s.a[0]) * s.d[0] + (p[1] - s.a[1]) * s.d[1]) * s.inv_len2;
    t.clamp(0.0, 1.0)
}

/// The closest point of s to p as a function of p: linear in p inside the segment, constant
/// at an endpoint.
fn closest_jet(s: &Seg, p: JVec) -> JVec {
    let t_raw = ((p[0].v - s.a[0]) * s.d[0] + (p[1].v - s.a[1]) * s.d[1]) * s.inv_len2;
    if t_raw > 0.0 && t_raw < 1.0 {
        let t = ((p[0] - Jet::cst(s.a[0])).scale(s.d[0]) + (p[1] - Jet::cst(s.a[1])).scale(s.d[1]))
            .scale(s.inv_len2);
        [
            Jet::cst(s.a[0]) + t.scale(s.d[0]),
            Jet::cst(s.a[1]) + t.scale(s.d[1]),
        ]
    } else {
        let t = t_raw.clamp(0.0, 1.0);
        [Jet::cst(s.a[0] + t * s.d[0]), Jet::cst(s.a[1] + t * s.d[1])]
    }
}

/// The symmetric 2×2 matrix [xx, xy, yy] with its eigenvalues clipped at 0.
pub fn clip_psd(h: [f64; 3]) -> [[f64; 2]; 2] {
    let (a, b, c) = (h[0], h[1], h[2]);
    if !(a.is_finite() && b.is_finite() && c.is_finite()) {
        return [[0.0; 2]; 2];
    }
    let mean = 0.5 * (a + c);
    let rad = (0.25 * (a - c).powi(2) + b * b).sqrt();
    let (l1, l2) = (mean + rad, mean - rad);
    if l2 >= 0.0 {
        return [[a, b], [b, c]];
    }
    if l1 <= 0.0 {
        return [[0.0; 2]; 2];
    }
    // Keep only the positive eigenpair: l1 v vᵀ with v the unit eigenvector of l1.
    let v = if b.abs() > 1e-300 {
        [b, l1 - a]
    } else if a >= c {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let n2 = v[0] * v[0] + v[1] * v[1];
    let k = l1 / n2;
    [
        [k * v[0] * v[0], k * v[0] * v[1]],
        [k * v[0] * v[1], k * v[1] * v[1]],
    ]
}

#[cfg(test)]
#[path = "obstacle_tests.rs"]
mod tests;
