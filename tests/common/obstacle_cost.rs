//! An independent obstacle cost J_o (the paper's Eq. 11 with the cost reduction
//! factor of Algorithm 2), written from the formulas with the projections spelled out, to
//! check the crate's `ObstacleCost` and what the CLI prints. Included with
//! `#[path = "common/obstacle_cost.rs"] mod obstacle_cost;`.
//!
//! J_o = W_o (1 − (μ² − 1)²) exp(1 − d*²/d0²). d* = |p − q*|, q* the nearest point of any
//! segment. For each segment i of another cluster, with q_i its point nearest p and
//! Δ = q* − q_i: v1' and v2' are q* − p and q_i − p projected onto Δ, and
//! s_i = |v1' + v2'| / (|v1'| + |v2'|); s_i = 1 when |Δ|² < 1e-12 or |v1'| + |v2'| < 1e-12.
//! μ = min(1, min_i s_i); μ = 1 without the reduction factor.
#![allow(dead_code)] // each test binary uses a different subset

use morphoplan::perception::Segment;

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn norm(a: [f64; 2]) -> f64 {
    dot(a, a).sqrt()
}

/// The point of segment a–b nearest p.
pub fn closest(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * ab[0], a[1] + t * ab[1]]
}

/// (J_o, μ, d*) at p (north, east; m); (0, 1, ∞) without segments.
pub fn obstacle_cost(
    p: [f64; 2],
    segs: &[Segment],
    w_o: f64,
    d0_m: f64,
    crf: bool,
) -> (f64, f64, f64) {
    let q: Vec<[f64; 2]> = segs
        .iter()
        .map(|s| closest(p, s.start_m, s.end_m))
        .collect();
    let Some(nearest) =
        (0..q.len()).min_by(|&i, &j| norm(sub(p, q[i])).total_cmp(&norm(sub(p, q[j]))))
    else {
        return (0.0, 1.0, f64::INFINITY);
    };
    let q_star = q[nearest];
    let d_star = norm(sub(p, q_star));
    let mut mu: f64 = 1.0;
    if crf {
        for (i, qi) in q.iter().enumerate() {
            if segs[i].cluster == segs[nearest].cluster {
                continue; // one obstacle never forms a passage with itself
            }
            let delta = sub(q_star, *qi);
            if dot(delta, delta) < 1e-12 {
                continue;
            }
            let u = [delta[0] / norm(delta), delta[1] / norm(delta)];
            let (a, b) = (dot(sub(q_star, p), u), dot(sub(*qi, p), u));
            let (v1, v2) = ([a * u[0], a * u[1]], [b * u[0], b * u[1]]);
            let den = norm(v1) + norm(v2);
            if den < 1e-12 {
                continue;
            }
            mu = mu.min(norm([v1[0] + v2[0], v1[1] + v2[1]]) / den);
        }
    }
    let shape = 1.0 - (mu * mu - 1.0).powi(2);
    (
        w_o * shape * (1.0 - d_star * d_star / (d0_m * d0_m)).exp(),
        mu,
        d_star,
    )
}
