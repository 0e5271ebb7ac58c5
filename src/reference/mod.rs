//! Stage references for the MPC: position from the waypoint path, yaw from the previous
//! plan's travel axis, joint angle from the body-y clearance (Section III-D).

pub mod joint;
pub mod path;
pub mod yaw;

pub use path::{CsvFormat, Path, PathSample, Speeds};

use crate::config::ReferenceConfig;
use crate::model::{ix, State, VehicleParams};
use crate::perception::Segment;

/// Why a reference could not be built.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ReferenceError {
    /// The path has no waypoint.
    #[error("the reference path has no waypoint")]
    EmptyPath,
    /// A waypoint has a NaN or infinite coordinate.
    #[error("waypoint {index} has a non-finite coordinate")]
    NonFinite {
        /// Which waypoint, 0-based.
        index: usize,
    },
    /// A waypoint CSV file does not parse.
    #[error("{file}:{line}: {msg}")]
    Csv {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong there.
        msg: String,
    },
}

/// The reference of one stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageRef {
    /// Position reference, NED, m.
    pub p_ned_m: [f64; 3],
    /// Yaw reference ψ_ref (configuration frame), rad (Eq. 12).
    pub yaw_rad: f64,
    /// Joint reference α_ref, rad (Eq. 13–14).
    pub alpha_rad: f64,
    /// Direction of the reference path at this node (rotates the lateral/longitudinal weights).
    pub path_dir_rad: f64,
    /// The node sits on the final waypoint.
    pub at_goal: bool,
}

/// What one cycle's references are built from.
pub struct Cycle<'a> {
    /// The reference path, timed at the nominal speeds.
    pub path: &'a Path,
    /// The measured state.
    pub x0: &'a State,
    /// The warm start (the previous plan shifted, states 0..nodes), or None on a cold start.
    pub guess: Option<&'a [State]>,
    /// Obstacle segments, world frame.
    pub segments: &'a [Segment],
    /// Time of the state, s.
    pub time_s: f64,
}

/// Builds the N + 1 stage references each cycle; buffers are reused.
#[derive(Debug, Clone)]
pub struct ReferenceBuilder {
    cfg: ReferenceConfig,
    prm: VehicleParams,
    dt_s: f64,
    plan_ne: Vec<[f64; 2]>,
    scratch: Vec<f64>,
    /// Last cycle's yaw references and the time of node 0, for the per-cycle rate limit.
    prev_yaw: Vec<f64>,
    prev_time_s: Option<f64>,
}

impl ReferenceBuilder {
    /// A builder for `dt_s` stages with `cfg`'s speeds and `prm`'s footprint for the clearance rays.
    pub fn new(cfg: &ReferenceConfig, prm: &VehicleParams, dt_s: f64) -> Self {
        Self {
            cfg: cfg.clone(),
            prm: prm.clone(),
            dt_s,
            plan_ne: Vec::new(),
            scratch: Vec::new(),
            prev_yaw: Vec::new(),
            prev_time_s: None,
        }
    }

    /// Forgets the previous cycle (the next build is a cold start for the yaw rate limit).
    pub fn reset(&mut self) {
        self.prev_time_s = None;
    }

    /// The nominal speeds the path is timed at.
    pub fn speeds(&self) -> Speeds {
        Speeds {
            horizontal_mps: self.cfg.speed_horizontal_mps,
            vertical_mps: self.cfg.speed_vertical_mps,
        }
    }

    /// Yaw references into `self.scratch`: the travel axis of the warm start near obstacles, the
    /// path axis in open space (cold start: the path axis everywhere), rate-limited per cycle.
    fn yaw_refs(
        &mut self,
        x0: &State,
        guess: Option<&[State]>,
        segments: &[Segment],
        time_s: f64,
        nodes: usize,
        out: &[StageRef],
    ) {
        self.scratch.resize(nodes, 0.0);
        self.plan_ne.clear();
        let dirs: Vec<f64> = out.iter().map(|r| r.path_dir_rad).collect();
        match guess.filter(|g| g.len() >= nodes) {
            Some(g) => {
                self.plan_ne
                    .extend(g[..nodes].iter().map(|x| [x[ix::PN], x[ix::PE]]));
                yaw::travel_axis(
                    &self.plan_ne,
                    self.cfg.yaw_baseline_m,
                    x0[ix::YAW],
                    &mut self.scratch,
                );
                let dist: Vec<f64> = self
                    .plan_ne
                    .iter()
                    .map(|p| nearest_segment_m(*p, segments))
                    .collect();
                yaw::blend_near_obstacles(
                    &mut self.scratch,
                    &dirs,
                    &dist,
                    self.cfg.yaw_travel_radius_m,
                );
            }
            None => {
                self.plan_ne
                    .extend(out.iter().map(|r| [r.p_ned_m[0], r.p_ned_m[1]]));
                yaw::along_path(&dirs, x0[ix::YAW], &mut self.scratch);
                self.prev_time_s = None;
            }
        }
        if let Some(t_prev) = self.prev_time_s {
            let shift = ((time_s - t_prev) / self.dt_s).round().max(0.0) as usize;
            if shift < self.prev_yaw.len() {
                let last = *self.prev_yaw.last().unwrap_or(&x0[ix::YAW]);
                let prev: Vec<f64> = (0..nodes)
                    .map(|k| self.prev_yaw.get(k + shift).copied().unwrap_or(last))
                    .collect();
                yaw::rate_limit(
                    &mut self.scratch,
                    &prev,
                    self.cfg.yaw_ref_rate_radps * self.dt_s,
                );
            }
        }
        self.prev_yaw.clear();
        self.prev_yaw.extend_from_slice(&self.scratch);
        self.prev_time_s = Some(time_s);
    }

    /// Fills `out` with `nodes` references for the cycle `c`.
    pub fn build(&mut self, c: &Cycle, nodes: usize, out: &mut Vec<StageRef>) {
        let (path, x0, guess, segments, time_s) = (c.path, c.x0, c.guess, c.segments, c.time_s);
        out.clear();
        let t0 = path.nearest_time_s([x0[ix::PN], x0[ix::PE], x0[ix::PD]]);
        for k in 0..nodes {
            let s = path.sample(t0 + k as f64 * self.dt_s);
            out.push(StageRef {
                p_ned_m: s.p_ned_m,
                yaw_rad: 0.0,
                alpha_rad: 0.0,
                path_dir_rad: s.dir_rad,
                at_goal: s.at_goal,
            });
        }
        self.yaw_refs(x0, guess, segments, time_s, nodes, out);
        // Rays are cast from the guess's nodes at their yaws (the reference's on a cold start).
        let ray_yaws: Vec<f64> = match guess.filter(|g| g.len() >= nodes) {
            Some(g) => g[..nodes].iter().map(|x| x[ix::YAW]).collect(),
            None => self.scratch.clone(),
        };
        for (k, r) in out.iter_mut().enumerate() {
            r.yaw_rad = self.scratch[k];
            let d = joint::body_y_clearance(
                &self.prm,
                self.plan_ne[k],
                ray_yaws[k],
                self.cfg.joint_ray_length_m,
                segments,
            );
            r.alpha_rad = joint::alpha_for_clearance(&self.prm, d, self.cfg.d_min_m);
        }
        let lookahead = (self.cfg.fold_lookahead_s / self.dt_s).ceil() as usize;
        self.scratch.clear();
        self.scratch.extend(out.iter().map(|r| r.alpha_rad));
        let lookbehind = (self.cfg.unfold_delay_s / self.dt_s).round() as usize;
        joint::max_over_window(&mut self.scratch, lookbehind, lookahead);
        for (r, a) in out.iter_mut().zip(&self.scratch) {
            r.alpha_rad = *a;
        }
    }
}

/// Distance from `p` to the nearest segment, m (∞ with none).
fn nearest_segment_m(p: [f64; 2], segments: &[Segment]) -> f64 {
    segments
        .iter()
        .map(|s| crate::geom::point_segment_distance(p, s.start_m, s.end_m))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;
    use std::f64::consts::FRAC_PI_2;

    /// narrow_window's slot: two 0.254 m boxes at north 1.4, east ±0.2858, walls beyond,
    /// as the segments a LiDAR facing north sees (the faces at north 1.273).
    fn window() -> Vec<Segment> {
        let face = 1.4 - 0.127;
        vec![
            Segment {
                start_m: [face, 0.15875],
                end_m: [face, 0.4128],
                cluster: 0,
            },
            Segment {
                start_m: [face, -0.4128],
                end_m: [face, -0.15875],
                cluster: 1,
            },
            Segment {
                start_m: [face, 0.15875],
                end_m: [1.527, 0.15875],
                cluster: 0,
            },
            Segment {
                start_m: [face, -0.15875],
                end_m: [1.527, -0.15875],
                cluster: 1,
            },
        ]
    }

    #[test]
    fn folds_for_the_nodes_reaching_the_slot_and_the_lookahead_before_them() {
        // GIVEN the vehicle 0.5 m before the slot, travelling north at 0.2 m/s, cold start
        let cfg = ReferenceConfig::default();
        let prm = VehicleParams::default();
        let mut b = ReferenceBuilder::new(&cfg, &prm, 0.1);
        let path = Path::new(&[[-1.5, 0.0, 1.2], [3.0, 0.0, 1.2]], b.speeds()).unwrap();
        let x0 = hover_state([face_minus(0.5), 0.0, -1.2], 0.0);
        let mut out = Vec::new();
        b.build(
            &Cycle {
                path: &path,
                x0: &x0,
                guess: None,
                segments: &window(),
                time_s: 0.0,
            },
            26,
            &mut out,
        );
        // THEN nodes whose vehicle (±0.308 m along x) overlaps the slot ask for a full fold…
        let slot_nodes: Vec<usize> = (0..26)
            .filter(|&k| out[k].p_ned_m[0] + 0.308 >= 1.273)
            .collect();
        assert!(!slot_nodes.is_empty());
        for &k in &slot_nodes {
            assert!(
                (out[k].alpha_rad - FRAC_PI_2).abs() < 1e-9,
                "node {k}: {}",
                out[k].alpha_rad
            );
        }
        // …and so do the 10 nodes (1 s of servo time) before them.
        let first = slot_nodes[0];
        assert!(first >= 5, "the slot is ~0.19 m ahead of the nose: {first}");
        for k in first.saturating_sub(10)..first {
            assert!(out[k].alpha_rad > 1.5, "node {k}");
        }
        assert!(out.iter().all(|r| r.yaw_rad.abs() < 1e-12));
        // GIVEN the vehicle 0.75 m before the slot THEN the nodes > 1 s before it stay unfolded
        let x0 = hover_state([face_minus(0.75), 0.0, -1.2], 0.0);
        b.build(
            &Cycle {
                path: &path,
                x0: &x0,
                guess: None,
                segments: &window(),
                time_s: 0.0,
            },
            26,
            &mut out,
        );
        assert_eq!(out[0].alpha_rad, 0.0);
        assert!(out[25].alpha_rad > 1.5);
    }

    fn face_minus(d: f64) -> f64 {
        1.273 - d
    }

    #[test]
    fn open_space_never_folds() {
        let cfg = ReferenceConfig::default();
        let prm = VehicleParams::default();
        let mut b = ReferenceBuilder::new(&cfg, &prm, 0.1);
        let path = Path::new(&[[0.0, 0.0, 1.2], [4.0, 3.0, 1.2]], b.speeds()).unwrap();
        let mut out = Vec::new();
        let x0 = hover_state([0.0, 0.0, -1.2], 0.0);
        b.build(
            &Cycle {
                path: &path,
                x0: &x0,
                guess: None,
                segments: &[],
                time_s: 0.0,
            },
            26,
            &mut out,
        );
        assert!(out.iter().all(|r| r.alpha_rad == 0.0));
        let dir = 3f64.atan2(4.0);
        assert!((out[0].yaw_rad - dir).abs() < 1e-12 && (out[0].path_dir_rad - dir).abs() < 1e-12);
    }
}
