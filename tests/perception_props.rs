//! Property tests of the scan → segments pipeline on random scans and random worlds.

mod common;

use common::*;
use morphoplan::config::{LidarConfig, PerceptionConfig};
use morphoplan::geom::point_segment_distance;
use morphoplan::perception::{Scan, ScanPose, Segment, SegmentExtractor};
use morphoplan::sim::World;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

fn extractor() -> SegmentExtractor {
    SegmentExtractor::new(&PerceptionConfig::default(), &LidarConfig::default())
}

/// Up to five boxes and cylinders within 4 m of the origin.
fn random_world() -> impl Strategy<Value = World> {
    let obstacle = (
        any::<bool>(),
        -4.0..4.0f64,
        -4.0..4.0f64,
        0.05..1.0f64,
        0.05..1.5f64,
        -3.2..3.2f64,
    )
        .prop_map(|(is_box, n, e, a, b, yaw)| {
            if is_box {
                boxed([n, e], [a, b], yaw)
            } else {
                cylinder([n, e], 0.5 * a)
            }
        });
    prop::collection::vec(obstacle, 1..6).prop_map(|o| world(&o.concat()))
}

/// A world, a pose outside every obstacle, and a noisy scan from it.
fn random_scene() -> impl Strategy<Value = (World, ScanPose, Scan)> {
    (
        random_world(),
        -1.0..1.0f64,
        -1.0..1.0f64,
        -3.2..3.2f64,
        -0.2..0.2f64,
        any::<u64>(),
    )
        .prop_filter_map("pose inside an obstacle", |(w, n, e, yaw, tilt, seed)| {
            if w.distance_to_obstacles([n, e], 1.2) < 0.05 {
                return None;
            }
            let p = ScanPose {
                p_ned_m: [n, e, -1.2],
                euler_rad: [0.5 * tilt, tilt, yaw],
            };
            let scan = simulate(&w, &p, true, seed);
            Some((w, p, scan))
        })
}

fn finite(s: &Segment) -> bool {
    s.start_m.iter().chain(&s.end_m).all(|v| v.is_finite())
}

/// Clusters as a canonical partition: sorted lists of point coordinates (bit patterns).
fn partition(ex: &SegmentExtractor) -> Vec<Vec<(u64, u64)>> {
    let mut groups: Vec<Vec<(u64, u64)>> = Vec::new();
    for (p, l) in ex.points_ne_m().iter().zip(ex.labels()) {
        if let Some(c) = *l {
            if groups.len() <= c {
                groups.resize(c + 1, Vec::new());
            }
            groups[c].push((p[0].to_bits(), p[1].to_bits()));
        }
    }
    groups.iter_mut().for_each(|g| g.sort_unstable());
    groups.sort();
    groups
}

/// The property of `segments_lie_on_their_clusters_points` for one scan taken at `pose`.
fn segments_lie_on_clusters(pose: &ScanPose, scan: &Scan) -> Result<(), TestCaseError> {
    let mut ex = extractor();
    let segs = ex.extract(scan, pose).to_vec();
    let (pts, labels) = (ex.points_ne_m(), ex.labels());
    for s in &segs {
        prop_assert!(finite(s));
        let members: Vec<[f64; 2]> = pts
            .iter()
            .zip(labels)
            .filter(|(_, l)| **l == Some(s.cluster))
            .map(|(p, _)| *p)
            .collect();
        let near = |q: [f64; 2], tol: f64| {
            members
                .iter()
                .any(|p| (p[0] - q[0]).hypot(p[1] - q[1]) <= tol)
        };
        // Endpoints are projections of cluster points (residual ≲ 3σ + trimming bound).
        prop_assert!(near(s.start_m, 0.05) && near(s.end_m, 0.05), "{s:?}");
        // Every point of the segment lies within ε of its cluster.
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            let q = [
                s.start_m[0] + t * (s.end_m[0] - s.start_m[0]),
                s.start_m[1] + t * (s.end_m[1] - s.start_m[1]),
            ];
            prop_assert!(near(q, 0.2), "{s:?} at {t}");
        }
        // And most points of a cluster of some size lie on a segment of that cluster.
        if members.len() < 20 {
            continue;
        }
        let on = members
            .iter()
            .filter(|p| {
                segs.iter()
                    .filter(|t| t.cluster == s.cluster)
                    .any(|t| point_segment_distance(**p, t.start_m, t.end_m) < 0.05)
            })
            .count();
        prop_assert!(on * 10 >= members.len() * 7, "{on} of {}", members.len());
    }
    Ok(())
}

/// One scan with 1 cm noise and 2 % dropouts of `obstacles` from a level pose at 1.2 m:
/// the property holds and every segment is within 4 cm of an obstacle boundary.
fn check_found_case(obstacles: &str, n: f64, e: f64, noise_seed: u64) {
    let w = world(obstacles);
    let pose = ScanPose {
        p_ned_m: [n, e, -1.2],
        euler_rad: [0.0; 3],
    };
    let scan = simulate(&w, &pose, true, noise_seed);
    segments_lie_on_clusters(&pose, &scan).unwrap_or_else(|err| panic!("{err}"));
    check_accuracy(&w, &pose, true, noise_seed, &PerceptionConfig::default());
}

// Cases the property found (shrunk) before the end-window fix in `Run::break_at`: each run's
// point farthest from its chord sat in an end window, so the run was not split and one segment
// cut across a corner or from one obstacle to the next.

#[test]
fn a_box_beside_a_cylinder_at_3_m_is_split_between_them() {
    // The run starts with two returns on the box's other face: the chord from the first
    // passes farther from the box corner, in the end window, than from the box–cylinder turn.
    let obstacles = [
        boxed(
            [1.0537845394651553, -3.349796567264041],
            [0.8887144634738591, 1.2365714150954428],
            1.428168631601613,
        ),
        cylinder(
            [1.9359919850875302, -2.9759352228127485],
            0.25872295922691063,
        ),
    ];
    check_found_case(&obstacles.concat(), 0.0, 0.0, 11516954288876542369);
}

#[test]
fn a_cylinder_behind_a_thin_box_end_is_not_one_chord() {
    // The box end and the cylinder are 0.3 m apart, under 2ε: one run from the box end,
    // whose chord passes farthest from the cylinder's first return, in the end window, so
    // the whole arc became one chord inside the cylinder.
    let obstacles = [
        cylinder(
            [-1.3865108914739188, 1.1801884456317724],
            0.38013564707650316,
        ),
        boxed(
            [-0.8086171646350002, 1.418215307164659],
            [0.96213944242848, 0.05],
            -1.6688633172389535,
        ),
    ];
    check_found_case(
        &obstacles.concat(),
        -0.46964646877871735,
        0.0,
        191581155191598526,
    );
}

// Seeds are fixed so CI is deterministic.
proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d6f_7270_686f),
        ..ProptestConfig::default()
    })]

    #[test]
    fn garbage_scans_never_give_nan(
        angles in prop::collection::vec(prop_oneof![-10.0..10.0f64, Just(f64::NAN), Just(f64::INFINITY)], 0..600),
        ranges in prop::collection::vec(prop_oneof![0.0..5.0f64, Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0)], 0..600),
        n in -1e3..1e3f64, e in -1e3..1e3f64, yaw in -10.0..10.0f64,
    ) {
        let scan = Scan { stamp_s: 0.0, angles_rad: angles, ranges_m: ranges, quality: None };
        let mut ex = extractor();
        let segs = ex.extract(&scan, &ScanPose::planar(n, e, yaw));
        prop_assert!(segs.iter().all(finite));
        prop_assert!(segs.len() <= 64);
    }

    #[test]
    fn all_invalid_scan_gives_no_segments(
        ranges in prop::collection::vec(prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(0.0), Just(-2.0), Just(0.01), 3.8..100.0f64], 0..600),
    ) {
        let n = ranges.len().max(1) as f64;
        let angles = (0..ranges.len()).map(|k| std::f64::consts::TAU * k as f64 / n).collect();
        let scan = Scan { stamp_s: 0.0, angles_rad: angles, ranges_m: ranges, quality: None };
        prop_assert!(extractor().extract(&scan, &ScanPose::default()).is_empty());
    }

    #[test]
    fn rotating_the_start_bearing_does_not_change_the_clusters(
        (_w, pose, scan) in random_scene(), shift in 0usize..502, wrap in any::<bool>(),
    ) {
        let mut rotated = scan.clone();
        rotated.angles_rad.rotate_left(shift);
        rotated.ranges_m.rotate_left(shift);
        if wrap {
            // The same bearings written in (−2π, 0] instead of [0, 2π).
            rotated.angles_rad.iter_mut().for_each(|a| *a -= std::f64::consts::TAU);
        }
        let (mut a, mut b) = (extractor(), extractor());
        let mut sa = a.extract(&scan, &pose).to_vec();
        let mut sb = b.extract(&rotated, &pose).to_vec();
        prop_assert_eq!(partition(&a).len(), partition(&b).len());
        // Bearings shifted by 2π map to world points equal to rounding; compare loosely.
        let key = |s: &Segment| (s.start_m[0] * 1e6).round() as i64;
        sa.sort_by_key(key);
        sb.sort_by_key(key);
        prop_assert_eq!(sa.len(), sb.len());
        for (x, y) in sa.iter().zip(&sb) {
            let d = (x.start_m[0] - y.start_m[0]).abs() + (x.start_m[1] - y.start_m[1]).abs() + (x.end_m[0] - y.end_m[0]).abs() + (x.end_m[1] - y.end_m[1]).abs();
            prop_assert!(d < 1e-6, "{x:?} vs {y:?}");
        }
        if !wrap {
            prop_assert_eq!(partition(&a), partition(&b));
        }
    }
}

// 1024 cases (about 0.3 s): the end-window defect above failed about 1 run of 64 cases in 20.
// Measured on 4116 random seeds × 64 cases, about 1 run in 200 still fails (1 in 13 at 1024
// cases) on rarer, older weaknesses: a piece of four points whose shared break point lies on the
// next face, and a short noisy face at 1 cm noise split into pieces too small to keep.
proptest! {
    #![proptest_config(ProptestConfig {
        cases: 1024,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d6f_7270_686f),
        ..ProptestConfig::default()
    })]

    #[test]
    fn segments_lie_on_their_clusters_points((_w, pose, scan) in random_scene()) {
        segments_lie_on_clusters(&pose, &scan)?;
    }
}
