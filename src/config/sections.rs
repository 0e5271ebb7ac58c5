//! The config sections. Each field's doc gives meaning, unit, default and valid range;
//! `config/default.toml` repeats them for users and must equal `Config::default()`.

use super::check::{Checker, Violation};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// `[vehicle]`: MorphoCopter parameters (docs/ARCHITECTURE.md §4; paper authors' implementation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Total mass, kg. Default 1.8; > 0.
    pub mass_kg: f64,
    /// Gravitational acceleration, m/s². Default 9.80665; > 0.
    pub gravity_mps2: f64,
    /// Distance from the centre of mass to each rotor centre, m. Default 0.228; > 0.
    pub arm_length_m: f64,
    /// Propeller radius (half the diameter p_l), m. Default 0.08; > 0.
    pub prop_radius_m: f64,
    /// Fixed rotor tilt δ, degrees. Default 25; [0, 60].
    pub rotor_tilt_deg: f64,
    /// Yaw moment per newton of thrust k_m, N·m/N (= m). Default 0.055; > 0.
    pub yaw_moment_ratio_m: f64,
    /// Inertia constant A of I_roll = A s² + B c², kg·m². Default 0.0181129; > 0.
    pub inertia_a_kgm2: f64,
    /// Inertia constant B of I_roll = A s² + B c², kg·m². Default 0.0028706; > 0.
    pub inertia_b_kgm2: f64,
    /// Yaw inertia C, kg·m². Default 0.0171014; > 0.
    pub inertia_c_kgm2: f64,
    /// Joint inertia I_joint (α̈ = u_α / I_joint), kg·m². Default 0.0071648; > 0.
    pub joint_inertia_kgm2: f64,
    /// Per-rotor thrust lower bound, N. Default m g / 8 = 2.2065; ≥ 0 and < thrust_max_n.
    pub thrust_min_n: f64,
    /// Per-rotor thrust upper bound, N. Default m g / 2 = 8.826; > thrust_min_n.
    pub thrust_max_n: f64,
    /// Joint torque bound |u_α|, N·m. Default 1.8642; > 0.
    pub joint_torque_max_nm: f64,
    /// Joint angle upper bound α_max, rad. Default π/2; (0, π/2].
    pub joint_max_rad: f64,
    /// Servo rate limit |α̇|, rad/s (90°/s on the hardware). Default π/2; > 0.
    pub servo_rate_max_radps: f64,
    /// Autopilot yaw = ψ + factor·α (configuration frame → autopilot frame). Default 0.5; [0, 1].
    pub yaw_offset_factor: f64,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            mass_kg: 1.8,
            gravity_mps2: 9.80665,
            arm_length_m: 0.228,
            prop_radius_m: 0.08,
            rotor_tilt_deg: 25.0,
            yaw_moment_ratio_m: 0.055,
            inertia_a_kgm2: 0.0181129,
            inertia_b_kgm2: 0.0028706,
            inertia_c_kgm2: 0.0171014,
            joint_inertia_kgm2: 0.0071648,
            thrust_min_n: 2.2065,
            thrust_max_n: 8.826,
            joint_torque_max_nm: 1.8642,
            joint_max_rad: FRAC_PI_2,
            servo_rate_max_radps: FRAC_PI_2,
            yaw_offset_factor: 0.5,
        }
    }
}

impl VehicleConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("vehicle", out);
        c.positive("mass_kg", self.mass_kg);
        c.positive("gravity_mps2", self.gravity_mps2);
        c.positive("arm_length_m", self.arm_length_m);
        c.positive("prop_radius_m", self.prop_radius_m);
        c.within("rotor_tilt_deg", self.rotor_tilt_deg, 0.0, 60.0);
        c.positive("yaw_moment_ratio_m", self.yaw_moment_ratio_m);
        c.positive("inertia_a_kgm2", self.inertia_a_kgm2);
        c.positive("inertia_b_kgm2", self.inertia_b_kgm2);
        c.positive("inertia_c_kgm2", self.inertia_c_kgm2);
        c.positive("joint_inertia_kgm2", self.joint_inertia_kgm2);
        c.non_negative("thrust_min_n", self.thrust_min_n);
        c.positive("thrust_max_n", self.thrust_max_n);
        c.rule(
            self.thrust_min_n < self.thrust_max_n,
            "thrust_min_n",
            self.thrust_min_n,
            "must be < vehicle.thrust_max_n",
        );
        let hover =
            self.mass_kg * self.gravity_mps2 / (4.0 * self.rotor_tilt_deg.to_radians().cos());
        c.rule(
            hover < self.thrust_max_n,
            "thrust_max_n",
            self.thrust_max_n,
            &format!("must exceed the hover thrust m g / (4 cos δ) = {hover:.3} N"),
        );
        c.positive("joint_torque_max_nm", self.joint_torque_max_nm);
        c.rule(
            self.joint_max_rad > 0.0 && self.joint_max_rad <= FRAC_PI_2,
            "joint_max_rad",
            self.joint_max_rad,
            "must be in (0, pi/2]",
        );
        c.positive("servo_rate_max_radps", self.servo_rate_max_radps);
        c.within("yaw_offset_factor", self.yaw_offset_factor, 0.0, 1.0);
    }
}

/// `[mpc]`: the optimal control problem and its SQP solver (docs/ARCHITECTURE.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcConfig {
    /// Horizon N, stages. Default 25 (Table II); [2, 200].
    pub horizon_steps: usize,
    /// Stage length, s. Default 0.1; (0, 1].
    pub dt_s: f64,
    /// RK4 substeps M per stage. Default 1; [1, 20].
    pub rk4_substeps: usize,
    /// SQP iteration cap per cycle. Default 20; [1, 500].
    pub max_sqp_iterations: usize,
    /// Wall-clock budget per cycle, after which the best acceptable iterate is returned, ms.
    /// Default 60; (0, 10000].
    pub time_budget_ms: f64,
    /// SQP iteration cap of a warm cycle (from the previous plan shifted); the cold cap is
    /// `max_sqp_iterations`. 1 is a real-time iteration scheme. Default 4; [1, 500]. With 2,
    /// 2 of 13 random forests ended in a pillar through cascades of unfinished cycles.
    pub warm_sqp_iterations: usize,
    /// A cycle also ends when a step moves no position, yaw or joint angle of the nodes flown
    /// before the next plan by more than this (m, rad) and the plan may be flown; 0: off.
    /// Default 1e-3; [0, 0.1].
    pub settle_tol: f64,
    /// KKT stationarity tolerance ‖∇f + Jᵀλ‖∞ (cost units). Default 1e-3; > 0.
    pub stationarity_tol: f64,
    /// KKT feasibility tolerance: largest dynamics defect (SI units). Default 1e-4; > 0.
    pub feasibility_tol: f64,
    /// A stopped (budget or cap) iterate is flown only if its largest dynamics defect is below
    /// this. Default 1e-2; ≥ feasibility_tol.
    pub acceptable_feasibility_tol: f64,
    /// … and only if no node lies deeper inside the clearance margin than the measured state
    /// plus this, m. Default 0.01; [0, 0.5].
    pub acceptable_clearance_violation_m: f64,
    /// Levenberg–Marquardt term added to the QP Hessian's diagonal. Default 1e-4; [0, 1].
    pub levenberg_marquardt: f64,
    /// Roll and pitch bound on x_1 … x_N, degrees (the follower clamps tilt at 30). Default
    /// 30; (0, 89].
    pub tilt_max_deg: f64,
    /// Clarabel's iteration cap per QP. Default 50; [5, 1000].
    pub qp_max_iterations: u32,
    /// Clarabel's gap and feasibility tolerance for the SQP's subproblems. Default 1e-6;
    /// [1e-10, 1e-3].
    pub qp_tolerance: f64,
    /// Footprint clearance constraints: every prop disc keeps prop radius +
    /// `safety.clearance_margin_m` from the seen segments. Default true; false gives the
    /// paper's soft-cost planner (the obstacle cost alone).
    pub clearance_constraints: bool,
    /// Clearance rows per prop disc and stage: its nearest segments. Default 2; [1, 8].
    pub clearance_segments_per_disc: usize,
    /// Segments farther than this from a disc centre get no row, m. Default 1.0; > 0.
    pub clearance_look_radius_m: f64,
    /// ℓ1 penalty per metre of clearance slack (cost units). Default 1000; > 0.
    pub clearance_penalty: f64,
    /// Depth of the solid the clearance rows assume behind each seen face, m. Default 0.2;
    /// (0, 5].
    pub clearance_face_depth_m: f64,
    /// When the vehicle rests with its plan far behind the reference, also solve from the
    /// plan shifted sideways (one offset per cycle) and fly the better. Default true.
    pub stall_escape: bool,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            horizon_steps: 25,
            dt_s: 0.1,
            rk4_substeps: 1,
            max_sqp_iterations: 20,
            time_budget_ms: 60.0,
            warm_sqp_iterations: 4,
            settle_tol: 1e-3,
            stationarity_tol: 1e-3,
            feasibility_tol: 1e-4,
            acceptable_feasibility_tol: 1e-2,
            acceptable_clearance_violation_m: 0.01,
            levenberg_marquardt: 1e-4,
            tilt_max_deg: 30.0,
            qp_max_iterations: 50,
            qp_tolerance: 1e-6,
            clearance_constraints: true,
            clearance_segments_per_disc: 2,
            clearance_look_radius_m: 1.0,
            clearance_penalty: 1000.0,
            clearance_face_depth_m: 0.2,
            stall_escape: true,
        }
    }
}

impl MpcConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("mpc", out);
        c.within_int("horizon_steps", self.horizon_steps as u64, 2, 200);
        c.rule(
            self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 1.0,
            "dt_s",
            self.dt_s,
            "must be in (0, 1]",
        );
        c.within_int("rk4_substeps", self.rk4_substeps as u64, 1, 20);
        c.within_int("max_sqp_iterations", self.max_sqp_iterations as u64, 1, 500);
        c.within_int(
            "warm_sqp_iterations",
            self.warm_sqp_iterations as u64,
            1,
            500,
        );
        c.within("settle_tol", self.settle_tol, 0.0, 0.1);
        c.rule(
            self.time_budget_ms > 0.0 && self.time_budget_ms <= 10000.0,
            "time_budget_ms",
            self.time_budget_ms,
            "must be in (0, 10000]",
        );
        c.positive("stationarity_tol", self.stationarity_tol);
        c.positive("feasibility_tol", self.feasibility_tol);
        c.rule(
            self.acceptable_feasibility_tol >= self.feasibility_tol,
            "acceptable_feasibility_tol",
            self.acceptable_feasibility_tol,
            "must be >= mpc.feasibility_tol",
        );
        c.within(
            "acceptable_clearance_violation_m",
            self.acceptable_clearance_violation_m,
            0.0,
            0.5,
        );
        c.within("levenberg_marquardt", self.levenberg_marquardt, 0.0, 1.0);
        c.rule(
            self.tilt_max_deg > 0.0 && self.tilt_max_deg <= 89.0,
            "tilt_max_deg",
            self.tilt_max_deg,
            "must be in (0, 89]",
        );
        c.within_int("qp_max_iterations", self.qp_max_iterations as u64, 5, 1000);
        c.within("qp_tolerance", self.qp_tolerance, 1e-10, 1e-3);
        c.within_int(
            "clearance_segments_per_disc",
            self.clearance_segments_per_disc as u64,
            1,
            8,
        );
        c.positive("clearance_look_radius_m", self.clearance_look_radius_m);
        c.positive("clearance_penalty", self.clearance_penalty);
        c.rule(
            self.clearance_face_depth_m > 0.0 && self.clearance_face_depth_m <= 5.0,
            "clearance_face_depth_m",
            self.clearance_face_depth_m,
            "must be in (0, 5]",
        );
    }
}

/// `[cost]`: stage cost weights (Table II) and the obstacle cost (Eq. obstacle cost, §6).
/// Weights multiply squared errors in SI units (m, rad, N, N·m), so they carry the inverse
/// squared unit; the names say which error they weigh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostConfig {
    /// w_v: weight on position error along the reference path's direction. Default 0.53; ≥ 0.
    pub weight_longitudinal: f64,
    /// w_h: weight on position error across the reference path. Default 0.026; ≥ 0.
    pub weight_lateral: f64,
    /// Weight on altitude error. Default 4.0; ≥ 0.
    pub weight_altitude: f64,
    /// Weight on yaw error. Default 2.0; ≥ 0.
    pub weight_yaw: f64,
    /// Weight on joint-angle error. Default 20.0; ≥ 0.
    pub weight_joint: f64,
    /// Weight on each rotor's thrust deviation from hover. Default 0.9; > 0.
    pub weight_thrust: f64,
    /// Weight on joint torque. Default 9.5e-5; > 0.
    pub weight_joint_torque: f64,
    /// W_o of Eq. (obstacle cost). Default 1/e = 0.36787944117144233: Table II prints 1.0, but
    /// the authors' code computed W·factor·exp(−d*²/d0²), i.e. W_o = W/e, and that produced the
    /// published runs (docs/ARCHITECTURE.md §4). ≥ 0.
    pub obstacle_weight: f64,
    /// d0: distance at which the cost equals W_o, m. Default 0.6; > 0.
    pub d0_m: f64,
    /// Cost reduction factor μ (Algorithm 2) on; false = the standard repulsive cost (μ ≡ 1)
    /// for the ablation. Default true.
    pub crf: bool,
    /// At nodes whose reference sits on the final waypoint, weigh lateral error like
    /// longitudinal error, so the nearest obstacle's cost cannot hold the vehicle beside the
    /// goal (docs/ARCHITECTURE.md §4). Default true.
    pub goal_full_position_weight: bool,
    /// With `goal_full_position_weight`, the weight of both horizontal position errors at
    /// those nodes (m⁻²). The obstacle cost still pulls with ~0.2 /m at 1.1 m from a pillar,
    /// which against w_v = 0.53 held the vehicle 0.36 m from the goal, outside its tolerance
    /// (measured on random forests). Default 2.0; ≥ weight_longitudinal.
    pub weight_goal_position: f64,
}

impl Default for CostConfig {
    fn default() -> Self {
        Self {
            weight_longitudinal: 0.53,
            weight_lateral: 0.026,
            weight_altitude: 4.0,
            weight_yaw: 2.0,
            weight_joint: 20.0,
            weight_thrust: 0.9,
            weight_joint_torque: 9.5e-5,
            obstacle_weight: 0.36787944117144233,
            d0_m: 0.6,
            crf: true,
            goal_full_position_weight: true,
            weight_goal_position: 2.0,
        }
    }
}

impl CostConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("cost", out);
        c.non_negative("weight_longitudinal", self.weight_longitudinal);
        c.non_negative("weight_lateral", self.weight_lateral);
        c.non_negative("weight_altitude", self.weight_altitude);
        c.non_negative("weight_yaw", self.weight_yaw);
        c.non_negative("weight_joint", self.weight_joint);
        c.rule(
            self.weight_goal_position >= self.weight_longitudinal,
            "weight_goal_position",
            self.weight_goal_position,
            "must be >= cost.weight_longitudinal",
        );
        c.positive("weight_thrust", self.weight_thrust);
        c.positive("weight_joint_torque", self.weight_joint_torque);
        c.non_negative("obstacle_weight", self.obstacle_weight);
        c.positive("d0_m", self.d0_m);
    }
}

/// `[perception]`: scan → obstacle line segments (Algorithm 1, docs/ARCHITECTURE.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionConfig {
    /// Returns farther than this are dropped before clustering, m (the authors crop at 3.75).
    /// Default 3.75; > 0.
    pub range_crop_m: f64,
    /// DBSCAN neighbourhood ε, m: gaps narrower than this merge into one obstacle. Default 0.2; > 0.
    pub dbscan_eps_m: f64,
    /// DBSCAN core-point count (the point itself included). Default 5; [1, 100].
    pub dbscan_min_points: usize,
    /// Break a cluster where the local direction turns by more than this, degrees. Default 20;
    /// (0, 180).
    pub break_angle_deg: f64,
    /// In a run of at least 4 × this + 1 points, a break lies at least this many points from
    /// either end, so each side's fitted direction averages range noise (1 cm noise does not
    /// shred a flat wall); shorter runs (small or far obstacles) may break anywhere. Also the
    /// number of end points each segment may trim as off its line. Default 3; [1, 20].
    pub break_window_points: usize,
    /// Also break a run whose bend deviates from a straight line by more than this, m: the
    /// deviation is estimated as (chord / 4) · sin(turn) from the two sides' fitted
    /// directions (exact for a circular arc to first order), so it averages range noise out
    /// and keeps curves within about this distance of their segments. Default 0.015; > 0.
    pub break_deviation_m: f64,
    /// Both sides of a direction break must also span at least this distance, m, so the
    /// point window grows with the beam density: at 0.3 m the beams are 3.7 mm apart, less
    /// than the range noise, and a few points would measure the noise, not the face. Also
    /// the length below which a piece is absorbed into a neighbour or dropped. Default 0.06;
    /// [0, 0.5].
    pub break_baseline_m: f64,
    /// Break a cluster where consecutive points are farther apart than this factor × ε.
    /// Default 2.0; > 0.
    pub break_range_jump_factor: f64,
    /// Merge adjacent segments of one cluster whose directions differ by less than this, rad.
    /// Default 0.1; [0, π/2].
    pub merge_angle_rad: f64,
    /// … and whose facing endpoints lie closer than this, m. Default 0.2; ≥ 0.
    pub merge_distance_m: f64,
    /// Keep at most this many segments, nearest first. Default 64; [1, 1024].
    pub max_segments: usize,
    /// Close-range smoothing: each range becomes the median of the returns within an arc of
    /// this length on the surface, m (0: off). Default 0.03; [0, 0.5].
    pub smooth_arc_m: f64,
    /// … counting only returns whose range is within this of its own (same surface), m.
    /// Default 0.1; > 0.
    pub smooth_jump_m: f64,
    /// Segments a scan does not show are still planned with this long after they were last
    /// seen, unless the scan saw through them, s (0: each scan alone). Default 0.3; [0, 2].
    pub memory_s: f64,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            range_crop_m: 3.75,
            dbscan_eps_m: 0.2,
            dbscan_min_points: 5,
            break_angle_deg: 20.0,
            break_window_points: 3,
            break_deviation_m: 0.015,
            break_baseline_m: 0.06,
            break_range_jump_factor: 2.0,
            merge_angle_rad: 0.1,
            merge_distance_m: 0.2,
            max_segments: 64,
            smooth_arc_m: 0.03,
            smooth_jump_m: 0.1,
            memory_s: 0.3,
        }
    }
}

impl PerceptionConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("perception", out);
        c.positive("range_crop_m", self.range_crop_m);
        c.positive("dbscan_eps_m", self.dbscan_eps_m);
        c.within_int("dbscan_min_points", self.dbscan_min_points as u64, 1, 100);
        c.rule(
            self.break_angle_deg > 0.0 && self.break_angle_deg < 180.0,
            "break_angle_deg",
            self.break_angle_deg,
            "must be in (0, 180)",
        );
        c.within_int(
            "break_window_points",
            self.break_window_points as u64,
            1,
            20,
        );
        c.positive("break_deviation_m", self.break_deviation_m);
        c.within("break_baseline_m", self.break_baseline_m, 0.0, 0.5);
        c.positive("break_range_jump_factor", self.break_range_jump_factor);
        c.within("merge_angle_rad", self.merge_angle_rad, 0.0, FRAC_PI_2);
        c.non_negative("merge_distance_m", self.merge_distance_m);
        c.within("smooth_arc_m", self.smooth_arc_m, 0.0, 0.5);
        c.positive("smooth_jump_m", self.smooth_jump_m);
        c.within("memory_s", self.memory_s, 0.0, 2.0);
        c.within_int("max_segments", self.max_segments as u64, 1, 1024);
    }
}

/// `[reference]`: position, yaw and joint references (Section III-D, docs/ARCHITECTURE.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceConfig {
    /// Nominal horizontal travel speed along the path, m/s. Default 0.2; > 0.
    pub speed_horizontal_mps: f64,
    /// Nominal vertical travel speed along the path, m/s. Default 0.5; > 0.
    pub speed_vertical_mps: f64,
    /// The yaw reference's travel direction at a node is measured to the first later planned
    /// node at least this far away, and held where none is (the travel axis holds it below
    /// 5 cm/s; a baseline also ignores millimetre wiggles), m. Default 0.15; > 0.
    pub yaw_baseline_m: f64,
    /// The travel axis sets the yaw reference only near obstacles: fully within half this
    /// distance of a segment, blended out to the path direction at this distance, m.
    /// Default 1.0; > 0.
    pub yaw_travel_radius_m: f64,
    /// How fast a node's yaw reference may change from one cycle to the next, rad/s.
    /// Default 0.5; > 0.
    pub yaw_ref_rate_radps: f64,
    /// d_min: safety distance kept between the vehicle and an obstacle, m. Default 0.16
    /// (Table II); ≥ 0.
    pub d_min_m: f64,
    /// Length of the ±body-y clearance rays, m. Default 0.5; > 0.
    pub joint_ray_length_m: f64,
    /// α_ref at node k is the maximum over the nodes covering this much time ahead, so the
    /// servo can fold in time, s. Default 1.0; ≥ 0.
    pub fold_lookahead_s: f64,
    /// … and over the nodes this much time behind, so the vehicle stays folded a little after
    /// the clearance rays leave an obstacle, s. Default 0.3; ≥ 0.
    pub unfold_delay_s: f64,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            speed_horizontal_mps: 0.2,
            speed_vertical_mps: 0.5,
            yaw_baseline_m: 0.15,
            yaw_travel_radius_m: 1.0,
            yaw_ref_rate_radps: 0.5,
            d_min_m: 0.16,
            joint_ray_length_m: 0.5,
            fold_lookahead_s: 1.0,
            unfold_delay_s: 0.3,
        }
    }
}

impl ReferenceConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("reference", out);
        c.positive("speed_horizontal_mps", self.speed_horizontal_mps);
        c.positive("speed_vertical_mps", self.speed_vertical_mps);
        c.positive("yaw_baseline_m", self.yaw_baseline_m);
        c.positive("yaw_travel_radius_m", self.yaw_travel_radius_m);
        c.positive("yaw_ref_rate_radps", self.yaw_ref_rate_radps);
        c.non_negative("d_min_m", self.d_min_m);
        c.positive("joint_ray_length_m", self.joint_ray_length_m);
        c.non_negative("fold_lookahead_s", self.fold_lookahead_s);
        c.non_negative("unfold_delay_s", self.unfold_delay_s);
    }
}

/// `[lidar]`: the 2D LiDAR and its mount (the authors' simulated sensor by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    /// Beams per revolution. Default 502; [8, 20000].
    pub beams_per_turn: usize,
    /// Revolutions per second, Hz. Default 10; (0, 100].
    pub rate_hz: f64,
    /// Shortest valid range, m. Default 0.02; ≥ 0.
    pub range_min_m: f64,
    /// Longest valid range, m. Default 12; > range_min_m.
    pub range_max_m: f64,
    /// Sensor origin in the body frame (FRD: forward, right, down), m. Default [0, 0, −0.13]
    /// (0.13 m above the centre of mass).
    pub mount_offset_m: [f64; 3],
    /// Sensor zero bearing relative to the body nose, clockwise seen from above, degrees.
    /// Default 0; [−360, 360].
    pub mount_yaw_deg: f64,
    /// Sensor mounted upside down (its clockwise is the body's counter-clockwise). Default false.
    pub flip: bool,
    /// RPLIDAR measurement mode: `"standard"` (SCAN, 5-byte nodes), `"express"` (legacy
    /// capsules), `"dense"` (dense capsules) or `"auto"` (the device's typical mode where it
    /// reports one, else standard). Default "auto".
    pub scan_mode: ScanMode,
    /// Serial line rate for `rplidar:` sources without an explicit `:baud`, bit/s (A1/A2:
    /// 115200, A3/S1: 256000, S2/S3: 1000000). Default 115200; [9600, 4000000].
    pub baud: u32,

    // Revolution integrity: a live device's revolutions that fail these are rejected,
    // counted and logged, never planned on.
    /// Fewest measurements (returns or not) a revolution must hold. Default 100; [1, 20000].
    pub min_points_per_turn: usize,
    /// Largest angular gap between consecutive measurements of a revolution, degrees: a hole
    /// in the scan reads as free space, and at 1.2 m, 10° is 0.21 m of wall. Also the largest
    /// step from one measurement to the next before a node is held as implausible until the
    /// next one confirms it. Default 10; (0, 360].
    pub max_gap_deg: f64,
}

/// RPLIDAR measurement mode of `lidar.scan_mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScanMode {
    /// SCAN (0x20), 5-byte nodes (answer type 0x81).
    Standard,
    /// EXPRESS_SCAN legacy capsules (answer type 0x82).
    Express,
    /// EXPRESS_SCAN dense capsules (answer type 0x85).
    Dense,
    /// The device's typical scan mode (GET_LIDAR_CONF), standard when it cannot say.
    #[default]
    Auto,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            beams_per_turn: 502,
            rate_hz: 10.0,
            range_min_m: 0.02,
            range_max_m: 12.0,
            mount_offset_m: [0.0, 0.0, -0.13],
            mount_yaw_deg: 0.0,
            flip: false,
            scan_mode: ScanMode::Auto,
            baud: 115_200,
            min_points_per_turn: 100,
            max_gap_deg: 10.0,
        }
    }
}

impl LidarConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("lidar", out);
        c.within_int("beams_per_turn", self.beams_per_turn as u64, 8, 20000);
        c.rule(
            self.rate_hz > 0.0 && self.rate_hz <= 100.0,
            "rate_hz",
            self.rate_hz,
            "must be in (0, 100]",
        );
        c.non_negative("range_min_m", self.range_min_m);
        c.rule(
            self.range_max_m.is_finite() && self.range_max_m > self.range_min_m,
            "range_max_m",
            self.range_max_m,
            "must be finite and > lidar.range_min_m",
        );
        c.rule(
            self.mount_offset_m
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 2.0),
            "mount_offset_m",
            format!("{:?}", self.mount_offset_m),
            "each component must be finite and within 2 m",
        );
        c.within("mount_yaw_deg", self.mount_yaw_deg, -360.0, 360.0);
        c.within_int("baud", u64::from(self.baud), 9_600, 4_000_000);
        c.within_int(
            "min_points_per_turn",
            self.min_points_per_turn as u64,
            1,
            20_000,
        );
        c.rule(
            self.max_gap_deg > 0.0 && self.max_gap_deg <= 360.0,
            "max_gap_deg",
            self.max_gap_deg,
            "must be in (0, 360]",
        );
    }
}

/// `[sim]`: the closed-loop simulator (docs/ARCHITECTURE.md §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Seed of every random draw in the simulator (noise, dropouts, gusts). Default 1.
    pub seed: u64,
    /// Standard deviation of the Gaussian LiDAR range noise, m. Default 0.005; [0, 0.5].
    pub lidar_noise_std_m: f64,
    /// Probability that a LiDAR return is dropped (reported as invalid). Default 0.01; [0, 1].
    pub lidar_dropout_prob: f64,
    /// Plant integration rate, Hz. Default 500; [500, 10000] (must be a multiple of the
    /// planner rate 10 Hz).
    pub plant_rate_hz: f64,
    /// Low-level follower rate, Hz (the paper's PID runs at 120). Default 120; [10, 1000].
    pub follower_rate_hz: f64,
    /// Follower position gains K_p (north, east, down), 1/s². Default [3, 3, 5].
    pub follower_kp: [f64; 3],
    /// Follower derivative times T_d (north, east, down), s. Default [0.9, 0.9, 0.7].
    pub follower_td_s: [f64; 3],
    /// Follower integral times T_i (north, east, down), s. Default [10, 10, 2].
    pub follower_ti_s: [f64; 3],
    /// Follower tilt limit, degrees. Default 30; (0, 60].
    pub follower_tilt_max_deg: f64,
    /// Attitude loop natural frequency, rad/s. Default 12; > 0.
    pub attitude_bandwidth_radps: f64,
    /// Time constant of the follower's hover-thrust estimator, s (PX4 runs one by default,
    /// `MPC_USE_HTE`): it learns the thrust that holds the vehicle up, so a heavier vehicle or
    /// weaker rotors do not leave a standing altitude error and a lag in every tilt. 0 turns
    /// it off. Default 0.5; [0, 10].
    pub follower_hover_thrust_tau_s: f64,
    /// Rotor thrust first-order lag, s. Default 0.02; ≥ 0.
    pub motor_time_constant_s: f64,
    /// The hardware's joint stop, rad (the MPC allows π/2). Default 1.54; (0, π/2].
    pub servo_max_rad: f64,
    /// Plant mass / model mass. Default 1.0; [0.5, 2].
    pub mass_scale: f64,
    /// Plant inertia / model inertia. Default 1.0; [0.5, 2].
    pub inertia_scale: f64,
    /// Plant thrust / commanded thrust. Default 1.0; [0.5, 2].
    pub thrust_scale: f64,
    /// Standard deviation of the horizontal wind-gust acceleration, m/s². Default 0; [0, 5].
    pub gust_std_mps2: f64,
    /// Correlation time of the gusts, s. Default 1.0; > 0.
    pub gust_time_constant_s: f64,
    /// Apply `mpc.time_budget_ms` on the wall clock inside the simulator. Default false: the
    /// iteration cap alone stops the SQP, so a run is reproducible whatever the machine's load
    /// (solve times are still measured and reported).
    pub wall_clock_budget: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            lidar_noise_std_m: 0.005,
            lidar_dropout_prob: 0.01,
            plant_rate_hz: 500.0,
            follower_rate_hz: 120.0,
            follower_kp: [3.0, 3.0, 5.0],
            follower_td_s: [0.9, 0.9, 0.7],
            follower_ti_s: [10.0, 10.0, 2.0],
            follower_tilt_max_deg: 30.0,
            attitude_bandwidth_radps: 12.0,
            follower_hover_thrust_tau_s: 0.5,
            motor_time_constant_s: 0.02,
            servo_max_rad: 1.54,
            mass_scale: 1.0,
            inertia_scale: 1.0,
            thrust_scale: 1.0,
            gust_std_mps2: 0.0,
            gust_time_constant_s: 1.0,
            wall_clock_budget: false,
        }
    }
}

impl SimConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("sim", out);
        c.within("lidar_noise_std_m", self.lidar_noise_std_m, 0.0, 0.5);
        c.within("lidar_dropout_prob", self.lidar_dropout_prob, 0.0, 1.0);
        let ratio = self.plant_rate_hz / 10.0;
        c.rule(
            self.plant_rate_hz >= 500.0
                && self.plant_rate_hz <= 10000.0
                && (ratio - ratio.round()).abs() < 1e-9,
            "plant_rate_hz",
            self.plant_rate_hz,
            "must be in [500, 10000] and a multiple of 10",
        );
        c.within("follower_rate_hz", self.follower_rate_hz, 10.0, 1000.0);
        for (k, v) in ["follower_kp", "follower_td_s", "follower_ti_s"]
            .iter()
            .zip([self.follower_kp, self.follower_td_s, self.follower_ti_s])
        {
            c.rule(
                v.iter().all(|g| g.is_finite() && *g > 0.0),
                k,
                format!("{v:?}"),
                "each gain must be > 0",
            );
        }
        c.rule(
            self.follower_tilt_max_deg > 0.0 && self.follower_tilt_max_deg <= 60.0,
            "follower_tilt_max_deg",
            self.follower_tilt_max_deg,
            "must be in (0, 60]",
        );
        c.positive("attitude_bandwidth_radps", self.attitude_bandwidth_radps);
        c.within(
            "follower_hover_thrust_tau_s",
            self.follower_hover_thrust_tau_s,
            0.0,
            10.0,
        );
        c.non_negative("motor_time_constant_s", self.motor_time_constant_s);
        c.rule(
            self.servo_max_rad > 0.0 && self.servo_max_rad <= FRAC_PI_2,
            "servo_max_rad",
            self.servo_max_rad,
            "must be in (0, pi/2]",
        );
        c.within("mass_scale", self.mass_scale, 0.5, 2.0);
        c.within("inertia_scale", self.inertia_scale, 0.5, 2.0);
        c.within("thrust_scale", self.thrust_scale, 0.5, 2.0);
        c.within("gust_std_mps2", self.gust_std_mps2, 0.0, 5.0);
        c.positive("gust_time_constant_s", self.gust_time_constant_s);
    }
}

/// `[link]`: setpoints to the low-level follower (PX4 over MAVLink, or the simulator's), and
/// the offboard link's timing (docs/ARCHITECTURE.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// The setpoint streamed at time t is the plan at t + this lead, s. Each plan starts at the
    /// measured state, so its first tenth of a second is fixed by the current attitude; a
    /// setpoint without lead only continues the current motion and the follower never sees
    /// the change the plan intends before the next replan. Measured on open_field (mean
    /// deviation from the line): lead 0 → 2.9 m, 0.1 → 1.06, 0.2 → 0.32, 0.3 → 0.09, 0.4 →
    /// 0.03 m; 0.3 and 0.4 pass all six scenarios. Default 0.35; [0, 1].
    pub setpoint_lead_s: f64,
    /// SET_POSITION_TARGET_LOCAL_NED stream rate, Hz (fixed, from the latest plan).
    /// Default 30; [20, 50].
    pub setpoint_rate_hz: f64,
    /// Setpoints stream this long before OFFBOARD is requested (PX4 wants > 2 Hz for > 1 s),
    /// s. Default 1.5; [1, 10].
    pub offboard_warmup_s: f64,
    /// DO_SET_MODE and ARM are resent this often until the autopilot confirms, s.
    /// Default 0.5; [0.1, 5].
    pub command_retry_s: f64,
    /// No LOCAL_POSITION_NED for this long: the state is stale, new plans stop and the last
    /// position is held, s. Default 0.5; [0.05, 5].
    pub telemetry_timeout_s: f64,
    /// DO_SET_ACTUATOR (joint angle) rate, Hz. Default 10; [1, 50].
    pub actuator_rate_hz: f64,
    /// Our MAVLink system id (the vehicle's: PX4 SITL is 1); the component is 191
    /// (MAV_COMP_ID_ONBOARD_COMPUTER). Default 1; [1, 255].
    pub system_id: u64,

    // Autonomy is opt-in: by default the daemon never changes the autopilot's mode or arms.
    /// Request OFFBOARD after `offboard_warmup_s` of streaming (once per run: never again after
    /// the pilot or a failsafe left it). Without `arm`, only when the vehicle is armed and in
    /// the air. Default false: the pilot engages OFFBOARD.
    pub request_offboard: bool,
    /// Arm the vehicle once it is in OFFBOARD (also on the ground: it then takes off to the
    /// plan). Default false: the daemon never arms.
    pub arm: bool,
    /// No HEARTBEAT from the autopilot for this long: it is lost; hold and warn, s.
    /// Default 3; [1.5, 30].
    pub heartbeat_timeout_s: f64,
    /// DO_SET_MODE and ARM are each sent at most this many times, then the daemon reports that
    /// the autopilot refused and stops asking. Default 5; [1, 50].
    pub command_retries: u64,
    /// Engaged (OFFBOARD, armed) on the ground, the daemon first climbs this high where the
    /// vehicle stands, then flies plans, m. Default 1.0; [0.3, 10].
    pub takeoff_altitude_m: f64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            setpoint_lead_s: 0.35,
            setpoint_rate_hz: 30.0,
            offboard_warmup_s: 1.5,
            command_retry_s: 0.5,
            telemetry_timeout_s: 0.5,
            actuator_rate_hz: 10.0,
            system_id: 1,
            request_offboard: false,
            arm: false,
            heartbeat_timeout_s: 3.0,
            command_retries: 5,
            takeoff_altitude_m: 1.0,
        }
    }
}

impl LinkConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("link", out);
        c.within("setpoint_lead_s", self.setpoint_lead_s, 0.0, 1.0);
        c.within("setpoint_rate_hz", self.setpoint_rate_hz, 20.0, 50.0);
        c.within("offboard_warmup_s", self.offboard_warmup_s, 1.0, 10.0);
        c.within("command_retry_s", self.command_retry_s, 0.1, 5.0);
        c.within("telemetry_timeout_s", self.telemetry_timeout_s, 0.05, 5.0);
        c.within("actuator_rate_hz", self.actuator_rate_hz, 1.0, 50.0);
        c.within_int("system_id", self.system_id, 1, 255);
        c.within("heartbeat_timeout_s", self.heartbeat_timeout_s, 1.5, 30.0);
        c.within_int("command_retries", self.command_retries, 1, 50);
        c.within("takeoff_altitude_m", self.takeoff_altitude_m, 0.3, 10.0);
    }
}

/// `[safety]`: fallbacks when planning fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// After this many consecutive failed cycles the planner flies a braking/hold plan instead
    /// of the previous plan shifted. Default 3; [1, 100].
    pub fallback_after_failures: usize,
    /// Deceleration of the braking plan, m/s². Default 1.0; > 0.
    pub brake_decel_mps2: f64,
    /// Distance each prop disc of a plan keeps from the seen obstacle segments beyond the
    /// prop radius (`mpc.clearance_constraints`), m. Default 0.05; [0, 0.5]. Under 0.5 m/s²
    /// gusts the flown footprint strays 2–3 cm from its plan: with 0.03 five of ten flights
    /// through narrow_window and cluttered_pillars touched (−0.006 m), with 0.05 none did.
    pub clearance_margin_m: f64,

    /// The daemon's newest complete LiDAR revolution older than this: flying on it would be
    /// flying blind, so the old plan stops at once and the vehicle brakes to a hold, s.
    /// Default 0.3; [0.05, 5].
    pub scan_timeout_s: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            fallback_after_failures: 3,
            brake_decel_mps2: 1.0,
            clearance_margin_m: 0.05,
            scan_timeout_s: 0.3,
        }
    }
}

impl SafetyConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("safety", out);
        c.within_int(
            "fallback_after_failures",
            self.fallback_after_failures as u64,
            1,
            100,
        );
        c.positive("brake_decel_mps2", self.brake_decel_mps2);
        c.within("clearance_margin_m", self.clearance_margin_m, 0.0, 0.5);
        c.within("scan_timeout_s", self.scan_timeout_s, 0.05, 5.0);
    }
}

/// `[log]`: diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// Log filter for `tracing` (`error`, `warn`, `info`, `debug`, `trace`, or a directive
    /// list like `morphoplan=debug`). Default "info". `RUST_LOG` overrides it.
    pub level: String,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            level: "info".into(),
        }
    }
}

impl LogConfig {
    pub(super) fn validate(&self, out: &mut Vec<Violation>) {
        let mut c = Checker::new("log", out);
        c.rule(
            !self.level.trim().is_empty(),
            "level",
            format!("{:?}", self.level),
            "must not be empty (e.g. \"info\")",
        );
    }
}
