use super::*;
use proptest::prelude::*;

fn seg(a: [f64; 2], b: [f64; 2], cluster: usize) -> Segment {
    Segment {
        start_m: a,
        end_m: b,
        cluster,
    }
}

fn cost(crf: bool, segs: &[Segment]) -> ObstacleCost {
    let mut c = ObstacleCost::new(ObstacleParams {
        weight: 1.0 / std::f64::consts::E,
        d0_m: 0.6,
        crf,
    });
    c.set_segments(segs);
    c
}

/// Two parallel walls along north at east = ±0.16 (a 0.32 m passage).
fn passage() -> Vec<Segment> {
    vec![
        seg([-1.0, 0.16], [1.0, 0.16], 0),
        seg([-1.0, -0.16], [1.0, -0.16], 1),
    ]
}

#[test]
fn mu_is_zero_midway_between_parallel_walls() {
    let e = cost(true, &passage()).eval([0.3, 0.0]);
    assert!(e.mu.abs() < 1e-9, "mu {}", e.mu);
    assert!(e.value.abs() < 1e-12);
}

#[test]
fn mu_is_one_beside_a_single_wall() {
    let e = cost(true, &[seg([-1.0, 0.5], [1.0, 0.5], 0)]).eval([0.0, 0.2]);
    assert_eq!(e.mu, 1.0);
    // J = W_o exp(1 − 0.3²/0.6²) with W_o = 1/e
    assert!((e.value - (-0.09f64 / 0.36).exp()).abs() < 1e-12);
}

#[test]
fn same_cluster_never_forms_a_passage() {
    let mut walls = passage();
    walls[1].cluster = 0;
    assert_eq!(cost(true, &walls).eval([0.3, 0.0]).mu, 1.0);
}

#[test]
fn baseline_ignores_the_passage() {
    let e = cost(false, &passage()).eval([0.3, 0.0]);
    assert_eq!(e.mu, 1.0);
    assert!((e.value - (-(0.16f64.powi(2)) / 0.36).exp()).abs() < 1e-12);
}

#[test]
fn mu_grows_off_centre_towards_the_wall() {
    let mut c = cost(true, &passage());
    // GIVEN p at east = 0.08 (a = 0.08·0.32, b = −0.24·0.32) THEN s = 0.16/0.32 = 0.5
    let e = c.eval([0.0, 0.08]);
    assert!((e.mu - 0.5).abs() < 1e-12, "{}", e.mu);
}

#[test]
fn no_segments_costs_nothing() {
    let e = cost(true, &[]).eval([0.0, 0.0]);
    assert_eq!((e.value, e.grad, e.mu), (0.0, [0.0; 2], 1.0));
    assert_eq!((e.hess_psd, e.d_star_m), ([[0.0; 2]; 2], f64::INFINITY));
    assert_eq!(cost(true, &[]).value([0.0, 0.0]), (0.0, 1.0, f64::INFINITY));
}

#[test]
fn a_position_that_is_not_finite_costs_nothing_and_is_nowhere_near() {
    // GIVEN the passage and positions a broken estimate could hold
    let mut c = cost(true, &passage());
    for p in [
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
        [f64::NEG_INFINITY, f64::NAN],
    ] {
        // THEN no cost, no derivatives, μ = 1 and no distance (never 0 m: that is a contact)
        let e = c.eval(p);
        assert_eq!(
            (e.value, e.grad, e.hess_psd),
            (0.0, [0.0; 2], [[0.0; 2]; 2]),
            "{p:?}"
        );
        assert_eq!((e.mu, e.d_star_m), (1.0, f64::INFINITY), "{p:?}");
        assert_eq!(c.value(p), (0.0, 1.0, f64::INFINITY), "{p:?}");
    }
}

#[test]
fn degenerate_geometry_is_finite() {
    // Zero-length, duplicated, and clusters sharing an endpoint.
    let segs = [
        seg([0.5, 0.5], [0.5, 0.5], 0),
        seg([0.0, 1.0], [1.0, 1.0], 1),
        seg([0.0, 1.0], [1.0, 1.0], 2),
        seg([1.0, 1.0], [1.0, 0.0], 3),
    ];
    let mut c = cost(true, &segs);
    for p in [[0.5, 0.5], [1.0, 1.0], [0.5, 1.0], [0.0, 0.0], [0.5, 0.7]] {
        let e = c.eval(p);
        assert!(e.value.is_finite() && e.mu.is_finite(), "{p:?}: {e:?}");
        assert!(e
            .grad
            .iter()
            .chain(e.hess_psd.iter().flatten())
            .all(|v| v.is_finite()));
    }
}

#[test]
fn clip_psd_keeps_psd_and_clips_indefinite() {
    assert_eq!(clip_psd([2.0, 0.0, 3.0]), [[2.0, 0.0], [0.0, 3.0]]);
    assert_eq!(clip_psd([-2.0, 0.0, -3.0]), [[0.0; 2]; 2]);
    let m = clip_psd([1.0, 0.0, -1.0]);
    assert!((m[0][0] - 1.0).abs() < 1e-15 && m[1][1].abs() < 1e-15);
    let m = clip_psd([1.0, 2.0, 1.0]); // eigenvalues 3 and −1, eigenvector (1, 1)/√2 for 3
    assert!((m[0][0] - 1.5).abs() < 1e-12 && (m[0][1] - 1.5).abs() < 1e-12);
    // Any entry that is not finite, the others finite: no curvature rather than NaN.
    for h in [
        [f64::NAN, 0.0, 1.0],
        [1.0, f64::INFINITY, 1.0],
        [2.0, 0.5, f64::NEG_INFINITY],
    ] {
        assert_eq!(clip_psd(h), [[0.0; 2]; 2], "{h:?}");
    }
}

fn fd_check(c: &mut ObstacleCost, p: [f64; 2]) {
    let e = c.eval(p);
    let h = 1e-6;
    for k in 0..2 {
        let (mut pp, mut pm) = (p, p);
        pp[k] += h;
        pm[k] -= h;
        let fd = (c.value(pp).0 - c.value(pm).0) / (2.0 * h);
        assert!(
            (fd - e.grad[k]).abs() < 1e-6 * (1.0 + fd.abs()),
            "{p:?} d{k}: fd {fd} vs {}",
            e.grad[k]
        );
    }
}

#[test]
fn gradient_matches_finite_differences_in_a_passage_and_near_a_corner() {
    let mut c = cost(true, &passage());
    for p in [[0.1, 0.03], [0.0, -0.1], [1.2, 0.05], [-1.3, 0.4]] {
        fd_check(&mut c, p);
    }
    let mut c = cost(
        true,
        &[
            seg([0.0, 0.0], [1.0, 0.0], 0),
            seg([0.0, 0.5], [0.0, 1.5], 1),
        ],
    );
    for p in [[0.4, 0.3], [-0.2, 0.2], [0.7, 0.9]] {
        fd_check(&mut c, p);
    }
}

#[test]
fn hessian_matches_finite_differences_where_psd() {
    let mut c = cost(true, &passage());
    let p = [0.2, 0.05];
    let e = c.eval(p);
    let h = 1e-5;
    let g = |c: &mut ObstacleCost, q: [f64; 2]| c.eval(q).grad;
    let (gp, gm) = (g(&mut c, [p[0], p[1] + h]), g(&mut c, [p[0], p[1] - h]));
    let hyy = (gp[1] - gm[1]) / (2.0 * h);
    // Across the passage the cost is convex near the centre line: no clipping there.
    assert!(
        hyy > 0.0 && (hyy - e.hess_psd[1][1]).abs() < 1e-5 * (1.0 + hyy.abs()),
        "{hyy} {:?}",
        e.hess_psd
    );
}

fn arb_segments() -> impl Strategy<Value = Vec<Segment>> {
    let pt = (-2.0f64..2.0, -2.0f64..2.0).prop_map(|(a, b)| [a, b]);
    let one = (pt.clone(), pt, 0usize..4, 0u8..4).prop_map(|(a, b, k, kind)| match kind {
        0 => seg(a, a, k), // zero-length
        1 => seg(
            [a[0].round(), a[1].round()],
            [b[0].round(), b[1].round()],
            k,
        ), // shared ends
        _ => seg(a, b, k),
    });
    proptest::collection::vec(one, 0..12).prop_map(|mut v| {
        if let Some(first) = v.first().copied() {
            v.push(first); // a duplicate
        }
        v
    })
}

proptest! {
    #[test]
    fn cost_and_mu_are_bounded_and_finite(segs in arb_segments(), x in -3.0f64..3.0, y in -3.0f64..3.0, crf: bool) {
        let mut c = cost(crf, &segs);
        let e = c.eval([x, y]);
        prop_assert!(e.mu >= 0.0 && e.mu <= 1.0);
        prop_assert!(e.value >= 0.0 && e.value.is_finite());
        prop_assert!(e.value <= c.params().weight * std::f64::consts::E + 1e-12);
        prop_assert!(e.grad.iter().chain(e.hess_psd.iter().flatten()).all(|v| v.is_finite()));
        let h = e.hess_psd;
        prop_assert!(h[0][0] >= -1e-12 && h[1][1] >= -1e-12);
        prop_assert!(h[0][0] * h[1][1] - h[0][1] * h[1][0] >= -1e-9 * (1.0 + h[0][0].abs() + h[1][1].abs()).powi(2));
        let (v, mu, _) = c.value([x, y]);
        prop_assert!((v - e.value).abs() < 1e-12 && (mu - e.mu).abs() < 1e-9);
    }
}

/// The Hessian of J_o at p by central differences of the exact gradient, symmetrized.
fn fd_hessian(c: &mut ObstacleCost, p: [f64; 2]) -> [f64; 3] {
    let h = 1e-5;
    let g = |c: &mut ObstacleCost, k: usize, s: f64| {
        let mut q = p;
        q[k] += s * h;
        c.eval(q).grad
    };
    let (xp, xm, yp, ym) = (g(c, 0, 1.0), g(c, 0, -1.0), g(c, 1, 1.0), g(c, 1, -1.0));
    let xx = (xp[0] - xm[0]) / (2.0 * h);
    let yy = (yp[1] - ym[1]) / (2.0 * h);
    let xy = 0.5 * ((xp[1] - xm[1]) + (yp[0] - ym[0])) / (2.0 * h);
    [xx, xy, yy]
}

#[test]
fn every_hessian_entry_is_the_clipped_finite_difference_of_the_gradient() {
    // GIVEN points inside the passage (off the centre line, past its ends), beside the corner
    // of two obstacles and near a lone post, each inside one smooth piece of the cost
    let corner = [
        seg([0.0, 0.0], [1.0, 0.0], 0),
        seg([0.0, 0.5], [0.0, 1.5], 1),
    ];
    let post = [seg([0.3, 0.2], [0.3, 0.2], 0)];
    let cases: [(&[Segment], [f64; 2]); 7] = [
        (&passage(), [0.2, 0.05]),
        (&passage(), [-0.4, -0.11]),
        (&passage(), [1.15, 0.04]),
        (&corner, [0.4, 0.3]),
        (&corner, [-0.2, 0.2]),
        (&post, [0.0, 0.0]),
        (&post, [0.6, 0.5]),
    ];
    let mut clipped = 0;
    for (segs, p) in cases {
        let mut c = cost(true, segs);
        let e = c.eval(p);
        let fd = fd_hessian(&mut c, p);
        let want = clip_psd(fd);
        if want != [[fd[0], fd[1]], [fd[1], fd[2]]] {
            clipped += 1;
        }
        // THEN the handed-over Hessian is that matrix with its negative eigenvalue clipped
        let scale = 1.0 + fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            assert!(
                (e.hess_psd[i][j] - want[i][j]).abs() < 1e-5 * scale,
                "{p:?} [{i}][{j}]: {:?} against {want:?}",
                e.hess_psd
            );
        }
        assert!(e.value > 0.0, "{p:?}: the cost is live there");
    }
    // AND both kinds were checked: convex points and clipped ones
    assert!(clipped > 0 && clipped < cases.len(), "{clipped} clipped");
}

#[test]
fn obstacles_all_on_one_side_cost_what_the_standard_cost_does_with_its_derivatives() {
    let flat = |e: &ObstacleEval| {
        let h = e.hess_psd;
        [e.value, e.grad[0], e.grad[1], h[0][0], h[0][1], h[1][1]]
    };
    // GIVEN two obstacles east of p (no passage between them and p) and a third far behind
    let walls = [
        seg([-1.0, 0.3], [1.0, 0.3], 0),
        seg([-1.0, 0.6], [1.0, 0.6], 1),
        seg([-1.0, 0.9], [1.0, 0.9], 2),
    ];
    for p in [[0.0, 0.0], [0.5, 0.1], [-0.3, -0.2], [0.9, 0.25]] {
        let (a, b) = (cost(true, &walls).eval(p), cost(false, &walls).eval(p));
        // THEN μ = 1 and the reduction factor changes neither the value nor its derivatives
        assert_eq!(a.mu, 1.0, "{p:?}");
        let (va, vb) = (flat(&a), flat(&b));
        for (x, y) in va.iter().zip(&vb) {
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                "{p:?}: {va:?} vs {vb:?}"
            );
        }
        assert!(
            b.value > 0.0 && (a.d_star_m - (0.3 - p[1])).abs() < 1e-12,
            "{p:?}"
        );
    }
}

/// p turned by θ about the origin, then moved by `shift`.
fn moved(p: [f64; 2], th: f64, shift: [f64; 2]) -> [f64; 2] {
    let (s, c) = th.sin_cos();
    [
        c * p[0] - s * p[1] + shift[0],
        s * p[0] + c * p[1] + shift[1],
    ]
}

#[test]
fn the_cost_is_the_same_in_a_turned_and_moved_world_its_derivatives_turned_with_it() {
    // GIVEN the passage, the corner and a post (axis-aligned, where a wrong component often
    // cancels), and the same world turned by θ and moved
    let corner = vec![
        seg([0.0, 0.0], [1.0, 0.0], 0),
        seg([0.0, 0.5], [0.0, 1.5], 1),
        seg([0.3, 0.2], [0.3, 0.2], 2),
    ];
    // (none on a piece boundary: at north 0 the corner's floor ends, and rounding in the
    // turned world may take either side)
    let points = [
        [0.2, 0.05],
        [0.05, 0.08],
        [-0.4, -0.11],
        [1.15, 0.04],
        [0.4, 0.3],
        [-0.2, 0.7],
    ];
    let mut checked = 0;
    for world in [passage(), corner] {
        for (th, shift) in [(0.5, [2.0, -1.0]), (2.2, [-0.7, 3.1]), (-1.3, [0.0, 0.4])] {
            let turned: Vec<Segment> = world
                .iter()
                .map(|s| {
                    seg(
                        moved(s.start_m, th, shift),
                        moved(s.end_m, th, shift),
                        s.cluster,
                    )
                })
                .collect();
            let (mut c0, mut c1) = (cost(true, &world), cost(true, &turned));
            for p in points {
                let (e0, e1) = (c0.eval(p), c1.eval(moved(p, th, shift)));
                // THEN value, μ and d* agree, and the gradient and Hessian are turned by θ
                let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * (1.0 + b.abs());
                assert!(
                    close(e1.value, e0.value)
                        && close(e1.mu, e0.mu)
                        && close(e1.d_star_m, e0.d_star_m),
                    "θ {th}, {p:?}: {e1:?} vs {e0:?}"
                );
                let g = moved(e0.grad, th, [0.0; 2]);
                assert!(
                    close(e1.grad[0], g[0]) && close(e1.grad[1], g[1]),
                    "θ {th}, {p:?}: gradient"
                );
                // R H Rᵀ applied to both unit vectors
                let (s, c) = th.sin_cos();
                let r = [[c, -s], [s, c]];
                let h = e0.hess_psd;
                for i in 0..2 {
                    for j in 0..2 {
                        let want: f64 = (0..2)
                            .flat_map(|k| (0..2).map(move |l| (k, l)))
                            .map(|(k, l)| r[i][k] * h[k][l] * r[j][l])
                            .sum();
                        assert!(
                            close(e1.hess_psd[i][j], want),
                            "θ {th}, {p:?}: H[{i}][{j}] {} vs {want}; {:?}",
                            e1.hess_psd[i][j],
                            e0.hess_psd
                        );
                    }
                }
                if e0.value > 1e-6 {
                    checked += 1;
                }
            }
        }
    }
    assert!(
        checked >= 24,
        "only {checked} points where the cost is live"
    );
}

#[test]
fn two_obstacles_whose_ends_nearly_touch_form_no_passage() {
    // GIVEN a corner split between two obstacles (as two clusters of one scan may split it):
    // a floor to the north-east of the origin and a wall whose end is 1e-7 m north of the
    // floor's, and p 0.2 m west of the corner, midway across the 1e-7 m gap
    let walls = [
        seg([0.0, 0.0], [1.0, 0.0], 0),
        seg([0.0, 1e-7], [0.0, 1.0], 1),
    ];
    let p = [-0.2, 0.5e-7];
    // THEN the two ends are one point as far as passages go: μ = 1 and the full cost
    // (taken as a passage, its projections ±5e-15 would give μ = 0 and no cost at all)
    let e = cost(true, &walls).eval(p);
    assert_eq!(e.mu, 1.0);
    let standard = cost(false, &walls).eval(p);
    assert!(
        e.value > 0.5 && (e.value - standard.value).abs() < 1e-12,
        "{e:?}"
    );
}

#[test]
fn clip_psd_keeps_the_positive_eigenpair_of_any_symmetric_matrix() {
    // GIVEN symmetric matrices [[a, b], [b, c]] over a grid, definite, semidefinite and not
    let vals = [-3.0, -1.0, -0.25, 0.0, 0.5, 2.0];
    let mut indefinite = 0;
    for a in vals {
        for b in vals {
            for c in vals {
                let m = clip_psd([a, b, c]);
                let (tr, det) = (a + c, a * c - b * b);
                let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
                let (hi, lo) = (0.5 * tr + disc, 0.5 * tr - disc);
                let at = |i: usize, j: usize| m[i][j];
                assert_eq!(at(0, 1), at(1, 0), "{a} {b} {c}: symmetric");
                let near = |x: f64, y: f64| (x - y).abs() < 1e-12 * (1.0 + y.abs());
                if lo >= 0.0 {
                    // THEN a PSD matrix is kept as it is
                    assert_eq!(m, [[a, b], [b, c]], "{a} {b} {c}");
                } else if hi <= 0.0 {
                    // a negative semidefinite one has no curvature left
                    assert_eq!(m, [[0.0; 2]; 2], "{a} {b} {c}");
                } else {
                    // and an indefinite one keeps λ₊ u uᵀ: trace λ₊, rank one, u its eigenvector
                    indefinite += 1;
                    assert!(near(at(0, 0) + at(1, 1), hi), "{a} {b} {c}: trace {m:?}");
                    assert!(
                        near(at(0, 0) * at(1, 1) - at(0, 1) * at(1, 0), 0.0),
                        "{a} {b} {c}: rank"
                    );
                    // u ∝ (b, λ₊ − a) or, with b = 0, the axis of the positive diagonal entry
                    let u = if b != 0.0 {
                        [hi - c, b]
                    } else if a > c {
                        [1.0, 0.0]
                    } else {
                        [0.0, 1.0]
                    };
                    let n = u[0].hypot(u[1]);
                    let u = [u[0] / n, u[1] / n];
                    for i in 0..2 {
                        let mu = at(i, 0) * u[0] + at(i, 1) * u[1];
                        assert!(
                            near(mu, hi * u[i]),
                            "{a} {b} {c}: M u = λ₊ u, row {i}: {m:?}"
                        );
                    }
                }
            }
        }
    }
    assert!(indefinite > 20, "{indefinite} indefinite matrices checked");
}
