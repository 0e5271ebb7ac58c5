//! Algorithm 1 end to end on ray-cast scans of small worlds and of the shared scenarios,
//! noise-free and with 1 cm noise and 2 % dropouts (issue 3's acceptance bounds).

mod common;

use common::*;
use morphoplan::config::PerceptionConfig;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

fn both(
    w: &morphoplan::sim::World,
    p: &morphoplan::perception::ScanPose,
) -> Vec<morphoplan::perception::Segment> {
    let cfg = PerceptionConfig::default();
    for seed in 1..=3 {
        check_accuracy(w, p, true, seed, &cfg);
    }
    check_accuracy(w, p, false, 1, &cfg)
}

#[test]
fn a_wall_is_one_segment() {
    // Wall face at north 1.5, 10 m wide; the 3.75 m crop leaves east ±3.4 of it.
    let w = world(&boxed([1.55, 0.0], [0.1, 10.0], 0.0));
    let segs = both(&w, &pose(0.0, 0.0, 1.2, 0.3));
    assert_eq!(segs.len(), 1, "{segs:?}");
    let s = segs[0];
    assert!((s.start_m[0] - 1.5).abs() < 1e-6 && (s.end_m[0] - 1.5).abs() < 1e-6);
}

#[test]
fn walls_along_each_axis() {
    // A 4 × 3 m room around the vehicle, seen from off-centre with a yaw.
    let room = [
        boxed([2.0, 0.0], [0.1, 3.2], 0.0),
        boxed([-2.0, 0.0], [0.1, 3.2], 0.0),
        boxed([0.0, 1.5], [4.2, 0.1], 0.0),
        boxed([0.0, -1.5], [4.2, 0.1], 0.0),
    ]
    .concat();
    let w = world(&room);
    for p in [pose(0.3, -0.2, 1.2, 0.7), pose(-1.0, 0.8, 1.0, -2.0)] {
        let segs = both(&w, &p);
        // Four walls and their four corners: at least four segments, one cluster.
        assert!(segs.len() >= 4, "{segs:?}");
        assert_eq!(cluster_count(&segs), 1);
    }
}

#[test]
fn an_l_corner_is_two_segments_meeting_at_the_corner() {
    let l = [
        boxed([2.05, 0.5], [0.1, 3.0], 0.0),
        boxed([0.5, 2.05], [3.1, 0.1], 0.0),
    ]
    .concat();
    let w = world(&l);
    let segs = both(&w, &pose(0.0, 0.0, 1.2, 0.0));
    assert_eq!(segs.len(), 2, "{segs:?}");
    // The inner corner is at (2.0, 2.0): both segments end within 3 cm of it.
    let near_corner = |p: [f64; 2]| (p[0] - 2.0).hypot(p[1] - 2.0) < 0.03;
    assert!(
        segs.iter()
            .all(|s| near_corner(s.start_m) || near_corner(s.end_m)),
        "{segs:?}"
    );
}

#[test]
fn a_box_seen_across_its_corner_is_two_faces() {
    let w = world(&boxed([2.0, 0.0], [0.6, 0.6], FRAC_PI_4));
    let segs = both(&w, &pose(0.0, 0.0, 1.2, 0.0));
    assert_eq!(segs.len(), 2, "{segs:?}");
    assert_eq!(cluster_count(&segs), 1);
}

#[test]
fn a_cylinder_becomes_a_chain_of_short_segments() {
    let w = world(&cylinder([1.5, 0.5], 0.5));
    let segs = both(&w, &pose(0.0, 0.0, 1.2, FRAC_PI_2));
    assert!(segs.len() >= 3, "{segs:?}");
    assert_eq!(cluster_count(&segs), 1);
}

#[test]
fn two_pillars_with_a_0_30_m_gap_split_at_eps_0_2_and_merge_at_0_35() {
    // Faces 0.254 m square, inner faces at east ±0.15: a 0.30 m gap.
    let pillars = [
        boxed([1.5, 0.277], [0.254, 0.254], 0.0),
        boxed([1.5, -0.277], [0.254, 0.254], 0.0),
    ]
    .concat();
    let w = world(&pillars);
    let p = pose(0.0, 0.0, 1.2, 0.0);
    for noisy in [false, true] {
        let narrow = PerceptionConfig::default();
        assert_eq!(cluster_count(&check_accuracy(&w, &p, noisy, 4, &narrow)), 2);
        let wide = PerceptionConfig {
            dbscan_eps_m: 0.35,
            ..PerceptionConfig::default()
        };
        assert_eq!(cluster_count(&check_accuracy(&w, &p, noisy, 4, &wide)), 1);
    }
}

#[test]
fn shared_scenarios_from_start_and_along_the_reference() {
    let names = scenario_names();
    assert!(names.len() >= 7, "bundled scenarios: {names:?}");
    for name in &names {
        let w = scenario(name);
        let wps = &w.reference.waypoints_m;
        let mut poses = vec![pose(
            w.start.position_m[0],
            w.start.position_m[1],
            w.start.altitude_m,
            w.start.yaw_rad,
        )];
        // Points along the reference polyline, a third and two thirds of each leg.
        for leg in wps.windows(2) {
            for t in [1.0 / 3.0, 2.0 / 3.0] {
                let p: Vec<f64> = (0..3)
                    .map(|i| leg[0][i] + t * (leg[1][i] - leg[0][i]))
                    .collect();
                let yaw = (leg[1][1] - leg[0][1]).atan2(leg[1][0] - leg[0][0]);
                poses.push(pose(p[0], p[1], p[2], yaw));
            }
        }
        let mut checked = 0;
        let mut segments = 0;
        for p in &poses {
            // Skip poses inside an obstacle (the straight references run into some).
            if w.distance_to_obstacles([p.p_ned_m[0], p.p_ned_m[1]], -p.p_ned_m[2]) < 0.3 {
                continue;
            }
            let segs = both(&w, p);
            if name == "open_field" {
                assert!(segs.is_empty());
            }
            checked += 1;
            segments += segs.len();
        }
        // The start is always clear, and every world but the open field shows something.
        assert!(checked >= 1, "{name}: no pose checked of {}", poses.len());
        assert_eq!(
            segments == 0,
            name == "open_field",
            "{name}: {segments} segments"
        );
    }
}

#[test]
fn the_cap_keeps_the_nearest_segments_in_order() {
    let cfg = PerceptionConfig {
        max_segments: 3,
        ..PerceptionConfig::default()
    };
    let w = scenario("cluttered_pillars");
    let p = pose(0.8, 0.0, 1.2, 0.0);
    let segs = check_accuracy(&w, &p, false, 1, &PerceptionConfig::default());
    assert!(segs.len() > 3);
    let capped = check_accuracy_capped(&w, &p, &cfg);
    assert_eq!(capped.len(), 3);
    assert_eq!(&capped[..], &segs[..3]);
}

fn check_accuracy_capped(
    w: &morphoplan::sim::World,
    p: &morphoplan::perception::ScanPose,
    cfg: &PerceptionConfig,
) -> Vec<morphoplan::perception::Segment> {
    let scan = simulate(w, p, false, 1);
    let mut ex = morphoplan::perception::SegmentExtractor::new(cfg, &Default::default());
    ex.extract(&scan, p).to_vec()
}

#[test]
fn a_tilted_vehicle_still_places_the_walls_right() {
    // Roll 0.15, pitch −0.2: beams hit the walls at other heights, and only the full
    // attitude in body → world puts the hits back on the walls' outlines.
    let l = [
        boxed([2.05, 0.5], [0.1, 3.0], 0.0),
        boxed([0.5, 2.05], [3.1, 0.1], 0.0),
    ]
    .concat();
    let w = world(&l);
    let p = morphoplan::perception::ScanPose {
        p_ned_m: [0.0, 0.0, -1.2],
        euler_rad: [0.15, -0.2, 0.4],
    };
    let segs = both(&w, &p);
    assert_eq!(segs.len(), 2, "{segs:?}");
}
