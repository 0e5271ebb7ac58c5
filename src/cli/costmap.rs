//! `morphoplan costmap SCENARIO.toml --at north,east,yaw …`: one ray-cast scan of a scenario,
//! its segments, and J_o over a square grid, drawn like the paper's cost-map figures.

use anyhow::{bail, Context, Result};
use morphoplan::config::Config;
use morphoplan::cost::{ObstacleCost, ObstacleParams};
use morphoplan::model::footprint::Footprint;
use morphoplan::model::VehicleParams;
use morphoplan::perception::{ScanPose, Segment, SegmentExtractor};
use morphoplan::plot::costmap::segment_ends;
use morphoplan::plot::{self, CostmapPicture};
use morphoplan::sim::{LidarSim, World};
use std::fmt::Write as _;
use std::path::Path;

/// The request of one `costmap` call.
pub struct CostmapArgs<'a> {
    pub scenario: &'a Path,
    /// "north,east,yaw" (m, m, rad).
    pub at: &'a str,
    pub no_crf: bool,
    pub extent_m: f64,
    pub resolution_m: f64,
    pub png: &'a Path,
    pub csv: Option<&'a Path>,
}

/// The evaluated grid: row 0 southmost, column 0 westmost.
pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    pub origin_ne_m: [f64; 2],
    pub cost: Vec<f64>,
    pub mu: Vec<f64>,
    pub d_star_m: Vec<f64>,
}

fn parse_pose(s: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--at {s:?}: expected north,east,yaw numbers"))?;
    match v.as_slice() {
        [n, e, y] if v.iter().all(|x| x.is_finite()) => Ok([*n, *e, *y]),
        _ => bail!("--at {s:?}: expected three finite numbers north,east,yaw"),
    }
}

/// The scan's segments from `pose` (north, east, yaw) at the scenario's start altitude.
pub fn scan_segments(world: &World, cfg: &Config, pose: [f64; 3]) -> Vec<Segment> {
    let p = ScanPose {
        p_ned_m: [pose[0], pose[1], -world.start.altitude_m],
        euler_rad: [0.0, 0.0, pose[2]],
    };
    let mut lidar = LidarSim::new(&cfg.lidar, &cfg.sim);
    let scan = lidar.scan(world, p.p_ned_m, p.euler_rad, 0.0);
    SegmentExtractor::new(&cfg.perception, &cfg.lidar)
        .extract(&scan, &p)
        .to_vec()
}

/// J_o, μ and d* over a (2·extent)² grid centred on `center`.
pub fn evaluate(
    segs: &[Segment],
    params: ObstacleParams,
    center: [f64; 2],
    extent_m: f64,
    res_m: f64,
) -> Grid {
    let n = ((2.0 * extent_m / res_m).round() as usize).max(1);
    let origin = [
        center[0] - extent_m + 0.5 * res_m,
        center[1] - extent_m + 0.5 * res_m,
    ];
    let mut cost = ObstacleCost::new(params);
    cost.set_segments(segs);
    let mut g = Grid {
        nx: n,
        ny: n,
        origin_ne_m: origin,
        cost: Vec::with_capacity(n * n),
        mu: Vec::with_capacity(n * n),
        d_star_m: Vec::with_capacity(n * n),
    };
    for r in 0..n {
        for c in 0..n {
            let (j, mu, d) =
                cost.value([origin[0] + r as f64 * res_m, origin[1] + c as f64 * res_m]);
            g.cost.push(j);
            g.mu.push(mu);
            g.d_star_m.push(d);
        }
    }
    g
}

/// The grid as CSV `north_m,east_m,cost,mu,d_star_m`.
pub fn to_csv(g: &Grid, res_m: f64) -> String {
    let mut s = String::from("north_m,east_m,cost,mu,d_star_m\n");
    for r in 0..g.ny {
        for c in 0..g.nx {
            let i = r * g.nx + c;
            let _ = writeln!(
                s,
                "{:.4},{:.4},{:.6},{:.6},{:.4}",
                g.origin_ne_m[0] + r as f64 * res_m,
                g.origin_ne_m[1] + c as f64 * res_m,
                g.cost[i],
                g.mu[i],
                g.d_star_m[i]
            );
        }
    }
    s
}

pub fn run(args: &CostmapArgs, cfg: &Config) -> Result<String> {
    if !(args.extent_m > 0.0 && args.extent_m <= 20.0) {
        bail!("--extent {}: must be in (0, 20] m", args.extent_m);
    }
    if !(args.resolution_m >= 0.002 && args.resolution_m <= args.extent_m) {
        bail!(
            "--resolution {}: must be in [0.002, extent] m",
            args.resolution_m
        );
    }
    let world = World::load(args.scenario)?;
    let pose = parse_pose(args.at)?;
    let mut cfg = cfg.clone();
    if args.no_crf {
        cfg.cost.crf = false;
    }
    let segs = scan_segments(&world, &cfg, pose);
    let params = ObstacleParams::from(&cfg.cost);
    let grid = evaluate(
        &segs,
        params,
        [pose[0], pose[1]],
        args.extent_m,
        args.resolution_m,
    );
    let prm = VehicleParams::from(&cfg.vehicle);
    let pic = CostmapPicture {
        title: format!(
            "{}: obstacle cost, reduction factor {}",
            world.name,
            if cfg.cost.crf { "on" } else { "off" }
        ),
        center_ne_m: [pose[0], pose[1]],
        extent_m: args.extent_m,
        resolution_m: args.resolution_m,
        values: grid.cost.clone(),
        nx: grid.nx,
        ny: grid.ny,
        // One fixed scale, W_o·e (the largest J_o), so pictures with and without compare.
        value_range: (0.0, params.weight * std::f64::consts::E),
        value_label: "obstacle cost J_o".into(),
        segments: segment_ends(&segs),
        vehicle: Some(Footprint::at(&prm, [pose[0], pose[1]], pose[2], 0.0)),
        ..CostmapPicture::default()
    };
    plot::save(&pic, args.png)?;
    if let Some(csv) = args.csv {
        std::fs::write(csv, to_csv(&grid, args.resolution_m))
            .with_context(|| format!("{}: cannot write", csv.display()))?;
    }
    Ok(format!(
        "{} segments; {}x{} cells; wrote {}",
        segs.len(),
        grid.nx,
        grid.ny,
        args.png.display()
    ))
}
