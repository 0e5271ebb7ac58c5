//! Closed-loop metrics (scenarios README): the footprint collision check at every plant step,
//! deviation from the reference, and the planner's timing statistics.

use super::world::{Expect, World};
use crate::model::footprint::Footprint;
use crate::model::{ix, State, VehicleParams};
use serde::Serialize;

/// The part of the footprint nearest an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Prop disc i (0-based, rotor order u1..u4).
    Prop(usize),
    /// Arm bar i (0: u1–u2, 1: u3–u4).
    Arm(usize),
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Prop(i) => write!(f, "prop {}", i + 1),
            Self::Arm(i) => write!(f, "arm {}", i + 1),
        }
    }
}

/// The footprint's clearance against a world, with what sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Smallest distance, m; ≤ 0 means contact; infinite with no obstacle at that altitude.
    pub min_m: f64,
    /// Index of the nearest obstacle in the scenario's list, and the footprint part nearest it.
    pub nearest: Option<(usize, Part)>,
}

/// The footprint's clearance (four prop discs and the two arm bars at the current α and
/// yaw) against every obstacle at the vehicle's altitude.
pub fn footprint_clearance(world: &World, prm: &VehicleParams, x: &State) -> Clearance {
    let alt = -x[ix::PD];
    let fp = Footprint::at(prm, [x[ix::PN], x[ix::PE]], x[ix::YAW], x[ix::ALPHA]);
    let mut best = Clearance {
        min_m: f64::INFINITY,
        nearest: None,
    };
    let mut consider = |d: f64, i: usize, part: Part| {
        if d < best.min_m {
            best = Clearance {
                min_m: d,
                nearest: Some((i, part)),
            };
        }
    };
    for (i, o) in world.obstacles.iter().enumerate() {
        if !o.spans_altitude(alt) {
            continue;
        }
        for (j, r) in fp.rotors_m.iter().enumerate() {
            consider(o.signed_distance_m(*r) - fp.prop_radius_m, i, Part::Prop(j));
        }
        for (j, a) in fp.arms_m.iter().enumerate() {
            consider(o.segment_distance_m(a[0], a[1]), i, Part::Arm(j));
        }
    }
    best
}

/// Smallest distance between the footprint and any obstacle at the vehicle's altitude, m;
/// ≤ 0 means contact (see [`footprint_clearance`]).
pub fn footprint_clearance_m(world: &World, prm: &VehicleParams, x: &State) -> f64 {
    footprint_clearance(world, prm, x).min_m
}

/// The first time the flown footprint touched an obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contact {
    /// Simulated time of the first plant step in contact, s.
    pub t_s: f64,
    /// The vehicle's (north, east) position then, m.
    pub p_ne_m: [f64; 2],
    /// Its yaw ψ (configuration frame) then, rad.
    pub yaw_rad: f64,
    /// Its joint angle α then, rad.
    pub joint_rad: f64,
    /// Index of the obstacle in the scenario's `[[obstacles]]` list (0-based).
    pub obstacle: usize,
    /// The footprint part that touched ("prop 1" … "prop 4", "arm 1", "arm 2").
    pub part: String,
    /// The deepest penetration of this first contact, until the footprint was clear again, m
    /// (≥ 0).
    pub depth_m: f64,
}

/// Horizontal distance from `p` to the polyline through `wps` ([north, east, …]), m.
pub fn distance_to_polyline_m(p: [f64; 2], wps: &[[f64; 3]]) -> f64 {
    if wps.len() == 1 {
        return (p[0] - wps[0][0]).hypot(p[1] - wps[0][1]);
    }
    wps.windows(2)
        .map(|w| crate::geom::point_segment_distance(p, [w[0][0], w[0][1]], [w[1][0], w[1][1]]))
        .fold(f64::INFINITY, f64::min)
}

/// Planner statistics over a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PlannerStats {
    /// Planner cycles.
    pub cycles: usize,
    /// Median solve time, ms.
    pub solve_ms_p50: f64,
    /// 99th-percentile solve time, ms.
    pub solve_ms_p99: f64,
    /// Longest solve, ms.
    pub solve_ms_max: f64,
    /// Mean SQP iterations per cycle.
    pub sqp_iterations_mean: f64,
    /// Mean interior-point iterations per cycle, over all of its QPs: the deterministic
    /// measure of a cycle's work (each costs one KKT factorization).
    pub qp_iterations_mean: f64,
    /// The most interior-point iterations of any cycle.
    pub qp_iterations_max: u32,
    /// Cycles without a usable new plan.
    pub failures: usize,
    /// Cycles over the 100 ms period.
    pub deadline_misses: usize,
}

/// Everything `morphoplan sim --json` reports.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Metrics {
    /// The scenario's name.
    pub scenario: String,
    /// Whether the cost reduction factor was on (`cost.crf`).
    pub crf: bool,
    /// The simulator's seed (`sim.seed`).
    pub seed: u64,
    /// The vehicle came within the goal's tolerance.
    pub reached_goal: bool,
    /// The flown footprint touched an obstacle.
    pub collided: bool,
    /// Reached the goal without a contact.
    pub success: bool,
    /// Simulated time the goal was reached, s.
    pub time_to_goal_s: Option<f64>,
    /// Smallest footprint clearance to the true obstacles over the flight, m; ≤ 0: contact,
    /// infinite with no obstacle in reach.
    pub min_clearance_m: f64,
    /// The first contact of the flown footprint; None when it never touched.
    pub first_contact: Option<Contact>,
    /// The smallest footprint clearance, against the true world, of any plan the planner
    /// handed out (nodes 1 … N); None with no plan or no obstacle in reach.
    pub min_planned_clearance_m: Option<f64>,
    /// The smallest prop-disc clearance of any plan the planner made (nodes 1 … N; not the
    /// previous plan a failed cycle flies again) against the segments it was made with (fresh
    /// and remembered), m: at least `safety.clearance_margin_m` wherever the clearance rows
    /// held. Where `min_planned_clearance_m` is below zero and this is not, a plan ran into an
    /// obstacle the LiDAR had not seen (occluded, or beyond its range), or a failed cycle
    /// flew on a previous plan whose unflown tail the new scan cuts. None with no plan or
    /// segment.
    pub min_planned_seen_clearance_m: Option<f64>,
    /// Mean horizontal distance from the vehicle to the reference path over the planner cycles, m.
    pub mean_deviation_m: f64,
    /// Largest such distance, m.
    pub max_deviation_m: f64,
    /// Largest joint angle α flown, rad.
    pub max_joint_angle_rad: f64,
    /// How long the setpoint guard changed the setpoint (`link.setpoint_guard`): the flown
    /// footprint was inside the clearance margin and the setpoint pushed further in, s.
    pub guard_active_s: f64,
    /// Solve times, iterations, failures.
    pub planner: PlannerStats,
    /// Whether the scenario's `[expect]` is met, and why not.
    pub expect_met: bool,
    /// One line per unmet `[expect]` key.
    pub expect_failures: Vec<String>,
}

/// The p-th percentile (nearest rank) of `v`; NaN when empty.
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * s.len() as f64).ceil() as usize;
    s[rank.clamp(1, s.len()) - 1]
}

/// Checks `[expect]` against the metrics; returns the unmet expectations.
pub fn check_expect(e: &Expect, m: &Metrics) -> Vec<String> {
    let mut out = Vec::new();
    if e.reach_goal == Some(true) && !m.success {
        out.push(if m.collided {
            "collided".into()
        } else {
            "did not reach the goal in time".into()
        });
    }
    if e.must_fold == Some(true) && m.max_joint_angle_rad <= 1.0 {
        out.push(format!(
            "never folded (max joint angle {:.3} rad <= 1.0)",
            m.max_joint_angle_rad
        ));
    }
    if let Some(lim) = e.max_mean_deviation_m {
        if m.mean_deviation_m.is_nan() || m.mean_deviation_m > lim {
            out.push(format!(
                "mean deviation {:.3} m > {lim} m",
                m.mean_deviation_m
            ));
        }
    }
    if let Some(lim) = e.max_joint_angle_rad {
        if m.max_joint_angle_rad.is_nan() || m.max_joint_angle_rad > lim {
            out.push(format!(
                "joint angle {:.3} rad > {lim} rad",
                m.max_joint_angle_rad
            ));
        }
    }
    out
}

/// A world with one wall whose face runs north 0.3 m east of a path along east 0, from
/// north −2 to 2 and 2 m high, for the tests.
#[cfg(test)]
pub(crate) fn east_wall_world() -> World {
    let text = "name='w'\ndescription=''\nduration_s=1.0\n[start]\nposition_m=[0.0,0.0]\naltitude_m=1.0\nyaw_rad=0.0\n\
                [goal]\nposition_m=[1.0,0.0]\naltitude_m=1.0\ntolerance_m=0.3\n[reference]\nwaypoints_m=[[0.0,0.0,1.0],[1.0,0.0,1.0]]\n\
                [[obstacles]]\nshape='box'\ncenter_m=[0.0,0.8]\nsize_m=[4.0,1.0]\nyaw_rad=0.0\nheight_m=[0.0,2.0]\n";
    World::from_toml_str(text, std::path::Path::new("w.toml")).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 99.0), 99.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
        assert_eq!(percentile(&[7.0], 99.0), 7.0);
        assert!(percentile(&[], 50.0).is_nan());
    }

    #[test]
    fn polyline_distance() {
        let wps = [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 2.0, 1.0]];
        assert!((distance_to_polyline_m([1.0, 0.5], &wps) - 0.5).abs() < 1e-12);
        assert!((distance_to_polyline_m([3.0, 1.0], &wps) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn clearance_sees_the_props_not_only_the_centre() {
        // GIVEN a wall 0.3 m east of an unfolded vehicle: its right props (0.161 m out, radius
        // 0.08) leave 0.3 − 0.241 = 0.059 m; folded (props on body x) 0.3 − 0.08 = 0.22 m
        let w = east_wall_world();
        let prm = VehicleParams::default();
        let mut x = crate::model::hover_state([0.0, 0.0, -1.0], 0.0);
        let unfolded = footprint_clearance_m(&w, &prm, &x);
        let half = crate::model::footprint::half_width_m(&prm, 0.0);
        assert!((unfolded - (0.3 - half)).abs() < 1e-6, "{unfolded}");
        x[ix::ALPHA] = std::f64::consts::FRAC_PI_2;
        assert!((footprint_clearance_m(&w, &prm, &x) - 0.22).abs() < 1e-6);
        // Above the wall's top there is nothing to hit.
        x[ix::PD] = -2.5;
        assert!(footprint_clearance_m(&w, &prm, &x) > 1.0);
    }
}
