//! The obstacle cost on segments that perception extracts from ray-cast scans, and the
//! `costmap` CLI's CSV against an independent J_o (tests/common/obstacle_cost.rs).

#[path = "common/obstacle_cost.rs"]
mod obstacle_cost;

use morphoplan::config::Config;
use morphoplan::cost::{ObstacleCost, ObstacleParams};
use morphoplan::perception::{ScanPose, Segment, SegmentExtractor};
use morphoplan::sim::{LidarSim, World};
use std::path::Path;
use std::process::Command;

fn segments(world: &World, cfg: &Config, at: [f64; 3]) -> Vec<Segment> {
    let pose = ScanPose {
        p_ned_m: [at[0], at[1], -world.start.altitude_m],
        euler_rad: [0.0, 0.0, at[2]],
    };
    let scan = LidarSim::new(&cfg.lidar, &cfg.sim).scan(world, pose.p_ned_m, pose.euler_rad, 0.0);
    SegmentExtractor::new(&cfg.perception, &cfg.lidar)
        .extract(&scan, &pose)
        .to_vec()
}

fn cost_at(segs: &[Segment], crf: bool, p: [f64; 2]) -> f64 {
    let mut c = ObstacleCost::new(ObstacleParams {
        weight: 1.0 / std::f64::consts::E,
        d0_m: 0.6,
        crf,
    });
    c.set_segments(segs);
    c.value(p).0
}

#[test]
fn slot_centre_costs_under_five_percent_of_the_baseline() {
    let world = World::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/scenarios/narrow_window.toml"
    )))
    .unwrap();
    let cfg = Config::default();
    let segs = segments(&world, &cfg, [0.6, 0.0, 0.0]);
    let (with, without) = (
        cost_at(&segs, true, [1.4, 0.0]),
        cost_at(&segs, false, [1.4, 0.0]),
    );
    assert!(without > 0.5, "the baseline walls the slot shut: {without}");
    assert!(with < 0.05 * without, "with {with} vs without {without}");
}

#[test]
fn in_front_of_a_plain_wall_both_costs_are_equal() {
    let text = "name='wall'\ndescription=''\nduration_s=1.0\n[start]\nposition_m=[0.0,0.0]\naltitude_m=1.0\nyaw_rad=0.0\n\
                [goal]\nposition_m=[1.0,0.0]\naltitude_m=1.0\ntolerance_m=0.3\n[reference]\nwaypoints_m=[[0.0,0.0,1.0],[1.0,0.0,1.0]]\n\
                [[obstacles]]\nshape='box'\ncenter_m=[1.0,0.0]\nsize_m=[0.2,4.0]\nyaw_rad=0.0\nheight_m=[0.0,2.0]\n";
    let world = World::from_toml_str(text, Path::new("wall.toml")).unwrap();
    let segs = segments(&world, &Config::default(), [0.0, 0.0, 0.0]);
    let p = [0.9 - 0.3, 0.0];
    let (with, without) = (cost_at(&segs, true, p), cost_at(&segs, false, p));
    assert!(without > 0.1);
    assert!((with - without).abs() < 1e-12, "{with} vs {without}");
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_morphoplan"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn costmap_cli_writes_png_and_csv() {
    let dir = std::env::temp_dir().join(format!("morphoplan-costmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (png, csv) = (dir.join("c.png"), dir.join("c.csv"));
    let out = bin()
        .args([
            "costmap",
            "config/scenarios/narrow_window.toml",
            "--at",
            "0.6,0,0",
            "--extent",
            "0.5",
            "--resolution",
            "0.05",
        ])
        .arg("--png")
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("north_m,east_m,cost,mu,d_star_m"));
    assert_eq!(lines.count(), 20 * 20);
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn costmap_cli_rejects_a_bad_pose() {
    let out = bin()
        .args([
            "costmap",
            "config/scenarios/narrow_window.toml",
            "--at",
            "1,nan",
            "--png",
            "/tmp/x.png",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--at \"1,nan\""));
}

/// `costmap --csv` rows: (north, east, cost, mu, d*).
fn costmap_csv(args: &[&str], name: &str) -> Vec<[f64; 5]> {
    let dir =
        std::env::temp_dir().join(format!("morphoplan-costmap-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (png, csv) = (dir.join("c.png"), dir.join("c.csv"));
    let out = bin()
        .arg("costmap")
        .args(args)
        .arg("--png")
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            v.try_into().expect("five columns")
        })
        .collect()
}

#[test]
fn costmap_csv_equals_an_independent_obstacle_cost_at_every_cell() {
    // narrow_window from 0.67 m before the wall, the README's figure pose, on a 0.1 m grid
    // whose cell centres (0.6 − 1.2 + 0.05 + 0.1 k) print exactly with 4 decimals. The
    // segments are the crate's perception of the same ray-cast scan; J_o, μ and d* are
    // recomputed from the formulas.
    let world = World::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/scenarios/narrow_window.toml"
    )))
    .unwrap();
    let cfg = Config::default();
    let segs = segments(&world, &cfg, [0.6, 0.0, 0.0]);
    assert!(segs.len() >= 4, "{segs:?}");
    let (w_o, d0) = (cfg.cost.obstacle_weight, cfg.cost.d0_m);
    for crf in [true, false] {
        let mut args = vec![
            "config/scenarios/narrow_window.toml",
            "--at",
            "0.6,0,0",
            "--extent",
            "1.2",
            "--resolution",
            "0.1",
        ];
        if !crf {
            args.push("--no-crf");
        }
        let rows = costmap_csv(&args, if crf { "crf" } else { "no-crf" });
        assert_eq!(rows.len(), 24 * 24);
        let (mut passage, mut one_sided) = (0, 0);
        for (i, r) in rows.iter().enumerate() {
            // Row-major from the south-west corner: north by row, east by column.
            let (row, col) = (i / 24, i % 24);
            let cell = [-0.55 + 0.1 * row as f64, -1.15 + 0.1 * col as f64];
            assert!(
                (r[0] - cell[0]).abs() < 1e-9 && (r[1] - cell[1]).abs() < 1e-9,
                "cell {i}: {r:?}"
            );
            let (j, mu, d) = obstacle_cost::obstacle_cost([r[0], r[1]], &segs, w_o, d0, crf);
            let ctx = format!(
                "crf {crf} at ({}, {}): csv {r:?}, independent ({j}, {mu}, {d})",
                r[0], r[1]
            );
            assert!((r[2] - j).abs() < 1e-6, "J_o: {ctx}");
            assert!((r[3] - mu).abs() < 1e-6, "mu: {ctx}");
            assert!((r[4] - d).abs() < 1e-4, "d*: {ctx}");
            passage += usize::from(mu < 0.5 && j > 1e-3);
            one_sided += usize::from(mu == 1.0 && j > 0.1);
        }
        // The grid spans the slot (μ ≈ 0 on its centre line) and plain wall (μ = 1).
        // (Measured: 37 and 17 such cells with the factor, 0 and 336 without.)
        if crf {
            assert!(passage >= 10, "{passage} cells inside a passage");
        } else {
            assert_eq!(passage, 0);
        }
        assert!(
            one_sided >= 10,
            "crf {crf}: {one_sided} cells before a plain wall"
        );
    }
}
