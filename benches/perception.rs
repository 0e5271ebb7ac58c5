//! Algorithm 1 on one 502-return scan of cluttered_pillars (goal: median ≤ 100 µs), and
//! the simulated LiDAR that makes the scan.

use criterion::{criterion_group, criterion_main, Criterion};
use morphoplan::config::Config;
use morphoplan::perception::{ScanPose, SegmentExtractor};
use morphoplan::sim::{LidarSim, World};
use std::hint::black_box;
use std::path::Path;

fn bench_perception(c: &mut Criterion) {
    let cfg = Config::default();
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/cluttered_pillars.toml");
    let world = World::load(&file).expect("scenario");
    // Among the pillars, slightly tilted, with the default 5 mm noise and 1 % dropouts.
    let pose = ScanPose {
        p_ned_m: [1.0, 0.1, -1.2],
        euler_rad: [0.02, -0.05, 0.1],
    };
    let mut lidar = LidarSim::new(&cfg.lidar, &cfg.sim);
    let scan = lidar.scan(&world, pose.p_ned_m, pose.euler_rad, 0.0);
    assert_eq!(scan.ranges_m.len(), 502);
    let mut extractor = SegmentExtractor::new(&cfg.perception, &cfg.lidar);
    let n = extractor.extract(&scan, &pose).len();
    assert!(n > 0, "the scene has obstacles in range");
    c.bench_function("perception/extract_502_cluttered_pillars", |b| {
        b.iter(|| extractor.extract(black_box(&scan), black_box(&pose)).len())
    });
    c.bench_function("sim/lidar_scan_502_cluttered_pillars", |b| {
        b.iter(|| lidar.scan(black_box(&world), pose.p_ned_m, pose.euler_rad, 0.0))
    });
}

criterion_group!(benches, bench_perception);
criterion_main!(benches);
