//! Break points at close range, where neighbouring beams are closer together than the range
//! noise (3.7 mm apart at 0.3 m with 502 beams): a flat face must stay one segment (or two)
//! instead of a zig-zag of centimetre pieces, and real corners must still split. Measured in
//! closed loop at the narrow_window slot, where the fragments made the obstacle cost jitter.

mod common;

use common::*;
use morphoplan::config::{Config, PerceptionConfig, SimConfig};
use morphoplan::perception::{ScanPose, Segment, SegmentExtractor};
use morphoplan::sim::{LidarSim, World};

/// Segments and valid hit points of one simulated scan with the given noise.
fn extract(w: &World, pose: &ScanPose, sim: &SimConfig) -> (Vec<Segment>, Vec<[f64; 2]>) {
    let cfg = Config::default();
    let scan = LidarSim::new(&cfg.lidar, sim).scan(w, pose.p_ned_m, pose.euler_rad, 0.0);
    let mut ex = SegmentExtractor::new(&cfg.perception, &cfg.lidar);
    let segs = ex.extract(&scan, pose).to_vec();
    (segs, ex.points_ne_m().to_vec())
}

fn len(s: &Segment) -> f64 {
    (s.end_m[0] - s.start_m[0]).hypot(s.end_m[1] - s.start_m[1])
}

/// The straight faces of narrow_window at the sensor height: (name, fixed axis, value,
/// range along the other axis). Axis 0 = a face at constant north, 1 = constant east.
const FACES: [(&str, usize, f64, [f64; 2]); 4] = [
    ("front left", 0, 1.273, [-3.75, -0.1588]),
    ("front right", 0, 1.273, [0.1588, 3.75]),
    ("slot side left", 1, -0.1588, [1.273, 1.527]),
    ("slot side right", 1, 0.1588, [1.273, 1.527]),
];

/// The face a point lies on (within 3 cm of its line and its extent), if any.
fn face_of(p: [f64; 2]) -> Option<usize> {
    FACES.iter().position(|&(_, axis, v, [lo, hi])| {
        let along = p[1 - axis];
        (p[axis] - v).abs() < 0.03 && along > lo - 0.03 && along < hi + 0.03
    })
}

#[test]
fn narrow_window_faces_at_close_range_are_not_shredded() {
    let w = scenario("narrow_window");
    let mut checked = 0;
    for (n, e) in [
        (0.955, -0.10),
        (1.0, -0.10),
        (1.05, -0.10),
        (0.955, 0.2),
        (0.955, -0.2),
        (1.0, 0.2),
        (1.0, -0.2),
        (1.05, 0.2),
        (1.05, -0.2),
    ] {
        let p = pose(n, e, 1.2, 0.0);
        for seed in 1..=10 {
            let sim = SimConfig {
                seed,
                ..SimConfig::default()
            };
            let (segs, pts) = extract(&w, &p, &sim);
            let ctx = format!("pose ({n}, {e}) seed {seed}: {segs:?}");
            // Visible extent of each face along its line, from its hit points.
            let mut extent = [[f64::INFINITY, f64::NEG_INFINITY]; 4];
            for q in &pts {
                if let Some(f) = face_of(*q) {
                    let along = q[1 - FACES[f].1];
                    extent[f] = [extent[f][0].min(along), extent[f][1].max(along)];
                }
            }
            let mut per_face = [0; 4];
            for s in &segs {
                let mid = [
                    0.5 * (s.start_m[0] + s.end_m[0]),
                    0.5 * (s.start_m[1] + s.end_m[1]),
                ];
                let Some(f) = face_of(mid) else { continue };
                per_face[f] += 1;
                let visible = extent[f][1] - extent[f][0];
                assert!(
                    len(s) >= 0.03 || visible < 0.05,
                    "{} cm piece of {} ({visible:.3} m visible) at {ctx}",
                    (len(s) * 100.0).round(),
                    FACES[f].0
                );
            }
            for (f, &k) in per_face.iter().enumerate() {
                assert!(k <= 2, "{} segments on {} at {ctx}", k, FACES[f].0);
            }
            let front = if e < 0.0 { 0 } else { 1 };
            assert!(
                per_face[front] >= 1,
                "no segment on the face ahead at {ctx}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 90);
}

/// A wall face at north 0.3 from east −width/2 to width/2, 0.1 m thick.
fn near_wall(width_m: f64) -> World {
    world(&boxed([0.35, 0.0], [0.1, width_m], 0.0))
}

#[test]
fn a_flat_wall_at_0_3_m_is_one_segment_with_5_mm_and_1_cm_noise() {
    // A 0.6 m wall seen square on, and a 1.6 m wall seen from 0.1 m inside its end.
    for (width, east) in [(0.6, 0.0), (1.6, 0.7)] {
        let w = near_wall(width);
        let p = pose(0.0, east, 1.2, 0.3);
        for (noise, dropout) in [(0.005, 0.01), (0.01, 0.02)] {
            for seed in 1..=10 {
                let sim = SimConfig {
                    seed,
                    lidar_noise_std_m: noise,
                    lidar_dropout_prob: dropout,
                    ..SimConfig::default()
                };
                let (segs, _) = extract(&w, &p, &sim);
                // No dropout run opens a gap wider than 2ε at this range: exactly one.
                let ctx = format!("width {width} noise {noise} seed {seed}: {segs:?}");
                assert_eq!(segs.len(), 1, "{ctx}");
                let s = segs[0];
                assert!((s.start_m[0] - 0.3).abs() < 0.01, "{ctx}");
                assert!((s.end_m[0] - 0.3).abs() < 0.01, "{ctx}");
                assert!(len(&s) > 0.8 * width, "{ctx}");
            }
        }
        // Also within the accuracy bounds, noise-free and noisy.
        for seed in 1..=3 {
            check_accuracy(&w, &p, true, seed, &PerceptionConfig::default());
        }
        let clean = check_accuracy(&w, &p, false, 1, &PerceptionConfig::default());
        assert_eq!(clean.len(), 1, "{clean:?}");
    }
}

#[test]
fn an_l_corner_at_0_3_m_is_still_two_segments_meeting_at_the_corner() {
    // Inner corner at (c, c), 0.3 m from the sensor; faces north = c and east = c, 1 m long.
    let c = 0.3 / std::f64::consts::SQRT_2;
    let l = [
        boxed([c + 0.05, (c + 0.1 - 0.8) / 2.0], [0.1, c + 0.9], 0.0),
        boxed([(c + 0.1 - 0.8) / 2.0, c + 0.05], [c + 0.9, 0.1], 0.0),
    ]
    .concat();
    let w = world(&l);
    let p = pose(0.0, 0.0, 1.2, 0.0);
    // Within 2 cm up to the simulator's default 5 mm noise; with 1 cm noise a return at the
    // corner itself can sit 3σ out, so 3 cm as in perception_worlds' L corner.
    for (noise, dropout, tol) in [(0.0, 0.0, 0.02), (0.005, 0.01, 0.02), (0.01, 0.02, 0.03)] {
        let near_corner = |q: [f64; 2]| (q[0] - c).hypot(q[1] - c) < tol;
        for seed in 1..=10 {
            let sim = SimConfig {
                seed,
                lidar_noise_std_m: noise,
                lidar_dropout_prob: dropout,
                ..SimConfig::default()
            };
            let (segs, _) = extract(&w, &p, &sim);
            assert_eq!(segs.len(), 2, "noise {noise} seed {seed}: {segs:?}");
            assert!(
                segs.iter()
                    .all(|s| near_corner(s.start_m) || near_corner(s.end_m)),
                "noise {noise} seed {seed}: {segs:?}"
            );
        }
    }
}
