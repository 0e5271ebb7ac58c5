//! Two synthetic example figures: a cost map between two parallel walls and a flight through a
//! narrow window (top view with a contact, and the panel over time). The ignored test writes
//! them as PNG and SVG for a visual check:
//!
//! `MORPHOPLAN_PLOT_DIR=/tmp cargo test --release --test plot_examples -- --ignored`

use morphoplan::model::footprint::Footprint;
use morphoplan::model::VehicleParams;
use morphoplan::plot::{
    encode_png, render_rgb, render_svg, save, ContactMark, CostmapPicture, Timeline, TopView,
};
use std::f64::consts::{E, FRAC_PI_2};

/// Walls at east ±0.2 m from north −1 to 1 m: a 0.4 m passage, narrower than the unfolded
/// vehicle (0.48 m).
const WALLS: [([f64; 2], [f64; 2]); 2] = [([-1.0, -0.2], [1.0, -0.2]), ([-1.0, 0.2], [1.0, 0.2])];

fn closest(p: [f64; 2], (a, b): ([f64; 2], [f64; 2])) -> [f64; 2] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
        .clamp(0.0, 1.0);
    [a[0] + t * d[0], a[1] + t * d[1]]
}

/// The paper's obstacle cost (Eq. 11) for two segments: J_o = W_o (1 − (μ² − 1)²) exp(1 − d*²/d0²), W_o = 1/e,
/// d0 = 0.6 m; with `reduction` false μ ≡ 1 (the standard repulsive cost).
fn obstacle_cost(p: [f64; 2], reduction: bool) -> f64 {
    let q = WALLS.map(|s| closest(p, s));
    let dist = |q: [f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
    let (qs, qi) = if dist(q[0]) <= dist(q[1]) {
        (q[0], q[1])
    } else {
        (q[1], q[0])
    };
    let delta = [qs[0] - qi[0], qs[1] - qi[1]];
    let n = delta[0].hypot(delta[1]);
    let proj = |v: [f64; 2]| ((v[0] - p[0]) * delta[0] + (v[1] - p[1]) * delta[1]) / n;
    let (v1, v2) = (proj(qs), proj(qi));
    let mu = if reduction {
        ((v1 + v2).abs() / (v1.abs() + v2.abs()).max(1e-12)).min(1.0)
    } else {
        1.0
    };
    let d = dist(qs);
    (1.0 / E) * (1.0 - (mu * mu - 1.0).powi(2)) * (1.0 - d * d / 0.36).exp()
}

fn costmap(reduction: bool) -> CostmapPicture {
    let (n, res) = (100, 0.02);
    let mut values = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let p = [(i as f64 + 0.5 - 50.0) * res, (j as f64 + 0.5 - 50.0) * res];
            values.push(obstacle_cost(p, reduction));
        }
    }
    let title = if reduction {
        "Obstacle cost with reduction factor"
    } else {
        "Standard repulsive cost"
    };
    CostmapPicture {
        title: title.into(),
        center_ne_m: [0.0, 0.0],
        extent_m: 1.0,
        resolution_m: res,
        values,
        nx: n,
        ny: n,
        value_range: (0.0, 1.0),
        value_label: "obstacle cost J_o".into(),
        segments: WALLS.to_vec(),
        vehicle: Some(Footprint::at(
            &VehicleParams::default(),
            [-0.55, 0.0],
            0.0,
            FRAC_PI_2,
        )),
        size_px: [900, 760],
    }
}

fn rect(n0: f64, n1: f64, e0: f64, e1: f64) -> Vec<[f64; 2]> {
    vec![[n0, e0], [n0, e1], [n1, e1], [n1, e0]]
}

/// A flight north through a 0.33 m window in a wall at north 3 m, folding on the way.
fn top_view() -> TopView {
    let prm = VehicleParams::default();
    let window_e = 0.965;
    let l_shape = vec![
        [1.0, -1.6],
        [1.0, -0.4],
        [1.4, -0.4],
        [1.4, -1.2],
        [2.2, -1.2],
        [2.2, -1.6],
    ];
    let obstacles = vec![
        rect(2.9, 3.1, -2.0, window_e - 0.165),
        rect(2.9, 3.1, window_e + 0.165, 3.0),
        l_shape,
        vec![[4.3, 2.0], [5.2, 2.6], [4.2, 2.9]],
    ];
    // Flown: north(s) = s, east(s) through the window centre at s = 3.
    let east = |s: f64| {
        let calm = 1.0 - (-(s - 3.0).powi(2) / 1.5).exp(); // no wiggle at the window
        window_e * (s / 3.0).min(1.0) + 0.35 * (1.3 * s).sin() * calm
    };
    let flown: Vec<[f64; 2]> = (0..=120)
        .map(|k| 6.0 * k as f64 / 120.0)
        .map(|s| [s, east(s)])
        .collect();
    let footprints = flown
        .windows(2)
        .step_by(5)
        .map(|w| {
            let yaw = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            let alpha = FRAC_PI_2 * (-(w[0][0] - 3.0).powi(2) / 0.6).exp();
            (Footprint::at(&prm, w[0], yaw, alpha), alpha)
        })
        .collect();
    let timeline = Timeline {
        t_s: (0..=60).map(|k| 0.1 * f64::from(k)).collect(),
        joint_rad: (0..=60)
            .map(|k| FRAC_PI_2 * (-(0.1 * f64::from(k) - 3.0).powi(2) / 0.6).exp())
            .collect(),
        clearance_m: (0..=60)
            .map(|k| (0.1 * f64::from(k) - 3.0).abs() * 0.4 - 0.01)
            .collect(),
        speed_mps: vec![0.3; 61],
        solve_ms: (0..=60)
            .map(|k| (0.1 * f64::from(k), 10.0 + f64::from(k % 7)))
            .collect(),
        contact_t_s: Some(3.0),
    };
    TopView {
        title: "Flight through a 0.33 m window".into(),
        contact: Some(ContactMark {
            p_ne_m: [3.0, window_e],
            label: "prop 1 at 3.0 s, 0.010 m deep".into(),
        }),
        timeline: Some(timeline),
        size_px: [1600, 800],
        obstacles,
        reference_ne_m: vec![[0.0, 0.0], [2.4, window_e], [3.6, window_e], [6.0, 1.2]],
        flown_ne_m: flown,
        footprints,
        start_ne_m: Some([0.0, 0.0]),
        goal_ne_m: Some([6.0, 1.2]),
        goal_tolerance_m: 0.25,
        ..TopView::default()
    }
}

#[test]
fn examples_render_as_png_and_svg() {
    let (c, t) = (costmap(true), top_view());
    for img in [render_rgb(&c).unwrap(), render_rgb(&t).unwrap()] {
        let png = encode_png(&img).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 1000);
    }
    for svg in [render_svg(&c).unwrap(), render_svg(&t).unwrap()] {
        assert!(svg.starts_with("<svg"), "{:.80}", svg);
        assert!(svg.contains("east (m)"), "axis titles are text");
    }
    assert!(render_svg(&t).unwrap().contains("solve (ms)"));
}

#[test]
#[ignore = "writes PNG and SVG files for a visual check; set MORPHOPLAN_PLOT_DIR"]
fn write_example_figures() {
    let dir = std::env::var_os("MORPHOPLAN_PLOT_DIR").map_or_else(std::env::temp_dir, Into::into);
    for ext in ["png", "svg"] {
        save(
            &costmap(true),
            &dir.join(format!("morphoplan_costmap.{ext}")),
        )
        .unwrap();
        save(
            &costmap(false),
            &dir.join(format!("morphoplan_costmap_baseline.{ext}")),
        )
        .unwrap();
        save(&top_view(), &dir.join(format!("morphoplan_top_view.{ext}"))).unwrap();
    }
}
