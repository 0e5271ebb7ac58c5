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
