//! Shared helpers for the perception tests: small worlds, simulated scans, and the accuracy
//! measures of issue 3 (segment-to-boundary distance, hit-point coverage).
#![allow(dead_code)] // each test binary uses a different subset

use morphoplan::config::{LidarConfig, PerceptionConfig, SimConfig};
use morphoplan::geom::point_segment_distance;
use morphoplan::perception::{Scan, ScanPose, Segment, SegmentExtractor};
use morphoplan::sim::{LidarSim, World};
use std::path::Path;

/// A world with the given `[[obstacles]]` TOML, 0..2.5 m high unless they say otherwise.
pub fn world(obstacles: &str) -> World {
    let text = format!(
        "name = \"t\"\nduration_s = 1.0\n[start]\nposition_m = [0.0, 0.0]\naltitude_m = 1.2\n\
         yaw_rad = 0.0\n[goal]\nposition_m = [1.0, 0.0]\naltitude_m = 1.2\ntolerance_m = 0.3\n\
         [reference]\nwaypoints_m = [[0.0, 0.0, 1.2]]\n{obstacles}"
    );
    World::from_toml_str(&text, Path::new("test-world.toml")).unwrap_or_else(|e| panic!("{e}"))
}

pub fn boxed(center: [f64; 2], size: [f64; 2], yaw: f64) -> String {
    format!(
        "[[obstacles]]\nshape = \"box\"\ncenter_m = [{}, {}]\nsize_m = [{}, {}]\nyaw_rad = {yaw}\n\
         height_m = [0.0, 2.5]\n",
        center[0], center[1], size[0], size[1]
    )
}

pub fn cylinder(center: [f64; 2], radius: f64) -> String {
    format!(
        "[[obstacles]]\nshape = \"cylinder\"\ncenter_m = [{}, {}]\nradius_m = {radius}\n\
         height_m = [0.0, 2.5]\n",
        center[0], center[1]
    )
}

/// The names of the bundled scenarios (config/scenarios/*.toml), sorted.
pub fn scenario_names() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| {
            let p = e.expect("entry").path();
            let toml = p.extension().is_some_and(|x| x == "toml");
            toml.then(|| p.file_stem().expect("name").to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

pub fn scenario(name: &str) -> World {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/scenarios/{name}.toml"));
    World::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// Sensor noise settings: `noisy` = 1 cm range noise and 2 % dropouts, else none.
pub fn sim_config(noisy: bool, seed: u64) -> SimConfig {
    SimConfig {
        seed,
        lidar_noise_std_m: if noisy { 0.01 } else { 0.0 },
        lidar_dropout_prob: if noisy { 0.02 } else { 0.0 },
        ..SimConfig::default()
    }
}

/// A level pose at altitude `alt` m.
pub fn pose(n: f64, e: f64, alt: f64, yaw: f64) -> ScanPose {
    ScanPose {
        p_ned_m: [n, e, -alt],
        euler_rad: [0.0, 0.0, yaw],
    }
}

pub fn simulate(w: &World, pose: &ScanPose, noisy: bool, seed: u64) -> Scan {
    LidarSim::new(&LidarConfig::default(), &sim_config(noisy, seed)).scan(
        w,
        pose.p_ned_m,
        pose.euler_rad,
        0.0,
    )
}

/// The largest distance from a segment (sampled every 5 mm) to a true obstacle boundary at
/// the sensor's altitude, m.
pub fn worst_boundary_error_m(w: &World, segs: &[Segment], altitude_m: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for s in segs {
        let len = (s.end_m[0] - s.start_m[0]).hypot(s.end_m[1] - s.start_m[1]);
        let n = (len / 0.005).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = [
                s.start_m[0] + t * (s.end_m[0] - s.start_m[0]),
                s.start_m[1] + t * (s.end_m[1] - s.start_m[1]),
            ];
            worst = worst.max(w.distance_to_obstacles(p, altitude_m).abs());
        }
    }
    worst
}

/// The fraction of the valid hit points within `radius_m` (horizontally) of `center` that
/// lie within `tol_m` of some segment; None when there are none (nothing to cover).
pub fn coverage(
    points: &[[f64; 2]],
    segs: &[Segment],
    center: [f64; 2],
    radius_m: f64,
    tol_m: f64,
) -> Option<f64> {
    let near: Vec<&[f64; 2]> = points
        .iter()
        .filter(|p| (p[0] - center[0]).hypot(p[1] - center[1]) <= radius_m)
        .collect();
    if near.is_empty() {
        return None;
    }
    let covered = near
        .iter()
        .filter(|p| {
            segs.iter()
                .any(|s| point_segment_distance(***p, s.start_m, s.end_m) <= tol_m)
        })
        .count();
    Some(covered as f64 / near.len() as f64)
}

/// Runs the extractor on a simulated scan and checks issue 3's accuracy bounds: every
/// segment within 2 cm (4 cm noisy) of a boundary, ≥ 90 % of hits within 2.5 m covered to 5 cm.
/// A scan without hits within 2.5 m passes only when the world has no obstacle there.
/// Returns the segments for further checks.
pub fn check_accuracy(
    w: &World,
    pose: &ScanPose,
    noisy: bool,
    seed: u64,
    cfg: &PerceptionConfig,
) -> Vec<Segment> {
    let scan = simulate(w, pose, noisy, seed);
    let mut ex = SegmentExtractor::new(cfg, &LidarConfig::default());
    let segs = ex.extract(&scan, pose).to_vec();
    let alt = -pose.p_ned_m[2];
    let tol = if noisy { 0.04 } else { 0.02 };
    let err = worst_boundary_error_m(w, &segs, alt);
    assert!(
        err <= tol,
        "segment {err:.4} m from the boundary (tol {tol}) at {pose:?}: {segs:?}"
    );
    let center = [pose.p_ned_m[0], pose.p_ned_m[1]];
    match coverage(ex.points_ne_m(), &segs, center, 2.5, 0.05) {
        Some(c) => assert!(c >= 0.9, "coverage {c:.3} at {pose:?} (noisy {noisy})"),
        None => {
            // 0.1 m of slack for noise at the rim of the 2.5 m disc.
            let d = w.distance_to_obstacles(center, alt);
            assert!(
                d > 2.4,
                "no hit within 2.5 m at {pose:?}, yet an obstacle is {d:.3} m away"
            );
        }
    }
    segs
}

pub fn cluster_count(segs: &[Segment]) -> usize {
    let mut ids: Vec<usize> = segs.iter().map(|s| s.cluster).collect();
    ids.sort_unstable();
    ids.dedup();
    ids.len()
}
