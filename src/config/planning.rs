//! The planner's sections: `[vehicle]`, `[mpc]`, `[cost]`, `[perception]`, `[reference]`.
//! One line per key: doc, type, default, range (`keys.rs` reads the forms).

use std::f64::consts::FRAC_PI_2;

section! {
    /// `[vehicle]`: MorphoCopter parameters (the paper authors' implementation), the model of
    /// Eq. 1–7 (docs/ARCHITECTURE.md §4).
    pub struct VehicleConfig in "vehicle" {
        /// Total mass, kg.
        mass_kg: f64 = 1.8, (x > 0);
        /// Gravitational acceleration, m/s².
        gravity_mps2: f64 = 9.80665, (x > 0);
        /// Distance from the centre of mass to each rotor centre, m.
        arm_length_m: f64 = 0.228, (x > 0);
        /// Propeller radius (half the diameter p_l), m.
        prop_radius_m: f64 = 0.08, (x > 0);
        /// Fixed rotor tilt δ, degrees.
        rotor_tilt_deg: f64 = 25.0, (0 <= x <= 60);
        /// Yaw moment per newton of thrust k_m, N·m/N (= m).
        yaw_moment_ratio_m: f64 = 0.055, (x > 0);
        /// Inertia constant A of I_roll = A s² + B c², kg·m².
        inertia_a_kgm2: f64 = 0.0181129, (x > 0);
        /// Inertia constant B of I_roll = A s² + B c², kg·m².
        inertia_b_kgm2: f64 = 0.0028706, (x > 0);
        /// Yaw inertia C, kg·m².
        inertia_c_kgm2: f64 = 0.0171014, (x > 0);
        /// Joint inertia I_joint (α̈ = u_α / I_joint), kg·m².
        joint_inertia_kgm2: f64 = 0.0071648, (x > 0);
        /// Per-rotor thrust lower bound, N (m g / 8 at the default mass); below thrust_max_n.
        thrust_min_n: f64 = 2.2065, (x >= 0);
        /// Per-rotor thrust upper bound, N (m g / 2 at the default mass); above the hover
        /// thrust m g / (4 cos δ).
        thrust_max_n: f64 = 8.826, (x > 0);
        /// Joint torque bound |u_α|, N·m.
        joint_torque_max_nm: f64 = 1.8642, (x > 0);
        /// Joint angle upper bound α_max, rad.
        joint_max_rad: f64 = FRAC_PI_2, (0 < x <= pi/2);
        /// Servo rate limit |α̇|, rad/s (90°/s on the hardware).
        servo_rate_max_radps: f64 = FRAC_PI_2, (x > 0);
        /// Autopilot yaw = ψ + factor·α (configuration frame → autopilot frame,
        /// docs/ARCHITECTURE.md §3).
        yaw_offset_factor: f64 = 0.5, (0 <= x <= 1);
    }
    rules(s, c) {
        c.rule(
            s.thrust_min_n < s.thrust_max_n,
            "thrust_min_n",
            s.thrust_min_n,
            "must be < vehicle.thrust_max_n",
        );
        let hover = s.mass_kg * s.gravity_mps2 / (4.0 * s.rotor_tilt_deg.to_radians().cos());
        c.rule(
            hover < s.thrust_max_n,
            "thrust_max_n",
            s.thrust_max_n,
            &format!("must exceed the hover thrust m g / (4 cos δ) = {hover:.3} N"),
        );
    }
}

section! {
    /// `[mpc]`: the optimal control problem and its SQP solver (docs/ARCHITECTURE.md §4).
    pub struct MpcConfig in "mpc" {
        /// Horizon N, stages (Table II).
        horizon_steps: usize = 25, (2 <= x <= 200);
        /// Stage length, s.
        dt_s: f64 = 0.1, (0 < x <= 1);
        /// RK4 substeps M per stage.
        rk4_substeps: usize = 1, (1 <= x <= 20);
        /// SQP iteration cap of a cold cycle.
        max_sqp_iterations: usize = 20, (1 <= x <= 500);
        /// Wall-clock budget per cycle, after which the best acceptable iterate is returned, ms.
        time_budget_ms: f64 = 60.0, (0 < x <= 10000);
        /// SQP iteration cap of a warm cycle (from the previous plan shifted); the cold cap is
        /// `max_sqp_iterations`. 1 is a real-time iteration scheme. With 2, 2 of 13 random
        /// forests ended in a pillar through cascades of unfinished cycles.
        warm_sqp_iterations: usize = 4, (1 <= x <= 500);
        /// A cycle also ends when a step moves no position, yaw or joint angle of the nodes flown
        /// before the next plan by more than this (m, rad) and the plan may be flown; 0: off.
        settle_tol: f64 = 1e-3, (0 <= x <= 0.1);
        /// KKT stationarity tolerance ‖∇f + Jᵀλ‖∞ (cost units).
        stationarity_tol: f64 = 1e-3, (x > 0);
        /// KKT feasibility tolerance: largest dynamics defect (SI units).
        feasibility_tol: f64 = 1e-4, (x > 0);
        /// A stopped (budget or cap) iterate is flown only if its largest dynamics defect is
        /// below this; at least feasibility_tol.
        acceptable_feasibility_tol: f64 = 1e-2, (any);
        /// … and only if no node lies deeper inside the clearance margin than the measured state
        /// plus this, m.
        acceptable_clearance_violation_m: f64 = 0.01, (0 <= x <= 0.5);
        /// Levenberg–Marquardt term added to the QP Hessian's diagonal.
        levenberg_marquardt: f64 = 1e-4, (0 <= x <= 1);
        /// Roll and pitch bound on x_1 … x_N, degrees (the follower clamps tilt at 30).
        tilt_max_deg: f64 = 30.0, (0 < x <= 89);
        /// Body yaw-rate bound |r| on x_1 … x_N, rad/s (0 = none, the default): folded, the
        /// vehicle is long, and a plan that turns faster than the autopilot's yaw loop follows
        /// swings a prop off its plan. Measured at 1 rad/s on 72 random-forest flights with
        /// the yaw-rate feed-forward: no fewer contacts (5 against 3), so it is off.
        yaw_rate_max_radps: f64 = 0.0, (0 <= x <= 20);
        /// Horizontal speed bound on x_1 … x_N, per axis |v_N|, |v_E|, m/s (0 = none). Where
        /// the measured state is faster on an axis, node k may keep what braking at
        /// `safety.brake_decel_mps2` leaves by then, so the bound never makes a QP infeasible.
        /// Off by default: at 0.4 m/s the planner failed a sixth as often on 216 random-forest
        /// flights, but 4 touched (1 without it) and 4 stalled.
        speed_max_mps: f64 = 0.0, (0 <= x <= 20);
        /// Clarabel's iteration cap per QP.
        qp_max_iterations: u32 = 50, (5 <= x <= 1000);
        /// Interior-point iterations a cycle may spend over all its QPs, a time cap that does not
        /// depend on the machine's load (each is one KKT factorization); no QP starts that would
        /// not fit at the last one's count, and one cut short is not taken; 0 = no cap (the
        /// default: at 50, 6 of 216 random-forest flights touched against 1 without it).
        cycle_qp_iterations: u32 = 0, (0 <= x <= 100000);
        /// Clarabel's gap and feasibility tolerance for the SQP's subproblems.
        qp_tolerance: f64 = 1e-6, (1e-10 <= x <= 1e-3);
        /// Footprint clearance constraints: every prop disc keeps prop radius +
        /// `safety.clearance_margin_m` from the seen segments; false gives the paper's
        /// soft-cost planner (the obstacle cost alone).
        clearance_constraints: bool = true, (any);
        /// Clearance rows per prop disc and stage: its nearest segments.
        clearance_segments_per_disc: usize = 2, (1 <= x <= 8);
        /// Segments farther than this from a disc centre get no row, m.
        clearance_look_radius_m: f64 = 1.0, (x > 0);
        /// ℓ1 penalty per metre of clearance slack (cost units).
        clearance_penalty: f64 = 1000.0, (x > 0);
        /// Depth of the solid the clearance rows assume behind each seen face, m.
        clearance_face_depth_m: f64 = 0.2, (0 < x <= 5);
        /// Rows also for discs at the arms' half-lengths and the centre, so a folded plan
        /// cannot put a thin pillar between its props (measured: worse under gusts in
        /// narrow_window, so off).
        clearance_body_discs: bool = false, (any);
        /// Rows also for the two arms as bars: no slab corner within the margin of an arm and
        /// no arm through a slab, so a folded plan cannot put a thin pillar between its props.
        clearance_arms: bool = true, (any);
        /// When the vehicle rests with its plan far behind the reference, also solve from the
        /// plan shifted sideways (one offset per cycle) and fly the better.
        stall_escape: bool = true, (any);
        /// Estimate the horizontal disturbance acceleration (wind) from successive states and
        /// send its opposite to the follower as acceleration feed-forward; false: none.
        disturbance_feedforward: bool = true, (any);
        /// Low-pass time constant of the disturbance estimate, s.
        disturbance_time_constant_s: f64 = 0.3, (0 < x <= 10);
        /// Largest disturbance estimate per horizontal axis, m/s².
        disturbance_max_mps2: f64 = 1.5, (0 <= x <= 5);
    }
    rules(s, c) {
        c.rule(
            s.acceptable_feasibility_tol >= s.feasibility_tol,
            "acceptable_feasibility_tol",
            s.acceptable_feasibility_tol,
            "must be >= mpc.feasibility_tol",
        );
    }
}

section! {
    /// `[cost]`: stage cost weights (Eq. 9–10, 15; Table II) and the obstacle cost (Eq. 11).
    /// Weights multiply squared errors in SI units (m, rad, N, N·m), so they carry the inverse
    /// squared unit; the names say which error they weigh.
    pub struct CostConfig in "cost" {
        /// w_v: weight on position error along the reference path's direction.
        weight_longitudinal: f64 = 0.53, (x >= 0);
        /// w_h: weight on position error across the reference path.
        weight_lateral: f64 = 0.026, (x >= 0);
        /// Weight on altitude error.
        weight_altitude: f64 = 4.0, (x >= 0);
        /// Weight on yaw error.
        weight_yaw: f64 = 2.0, (x >= 0);
        /// Weight on joint-angle error.
        weight_joint: f64 = 20.0, (x >= 0);
        /// Weight on each rotor's thrust deviation from hover.
        weight_thrust: f64 = 0.9, (x > 0);
        /// Weight on joint torque.
        weight_joint_torque: f64 = 9.5e-5, (x > 0);
        /// W_o of Eq. 11, 1/e by default: Table II prints 1.0, but the authors' code computed
        /// W·factor·exp(−d*²/d0²), i.e. W_o = W/e, and that produced the published runs
        /// (docs/ARCHITECTURE.md §4).
        obstacle_weight: f64 = 0.36787944117144233, (x >= 0);
        /// d0: distance at which the cost equals W_o, m.
        d0_m: f64 = 0.6, (x > 0);
        /// Cost reduction factor μ (Algorithm 2) on; false = the standard repulsive cost (μ ≡ 1)
        /// for the ablation.
        crf: bool = true, (any);
        /// At nodes whose reference sits on the final waypoint, weigh lateral error like
        /// longitudinal error, so the nearest obstacle's cost cannot hold the vehicle beside the
        /// goal (docs/ARCHITECTURE.md §4).
        goal_full_position_weight: bool = true, (any);
        /// With `goal_full_position_weight`, the weight of both horizontal position errors at
        /// those nodes (m⁻²); at least weight_longitudinal. The obstacle cost still pulls with
        /// ~0.2 /m at 1.1 m from a pillar, which against w_v = 0.53 held the vehicle 0.36 m from
        /// the goal, outside its tolerance (measured on random forests).
        weight_goal_position: f64 = 2.0, (any);
    }
    rules(s, c) {
        c.rule(
            s.weight_goal_position >= s.weight_longitudinal,
            "weight_goal_position",
            s.weight_goal_position,
            "must be >= cost.weight_longitudinal",
        );
    }
}

section! {
    /// `[perception]`: scan → obstacle line segments (Algorithm 1, docs/ARCHITECTURE.md §4).
    pub struct PerceptionConfig in "perception" {
        /// Returns farther than this are dropped before clustering, m (the authors crop at 3.75).
        range_crop_m: f64 = 3.75, (x > 0);
        /// DBSCAN neighbourhood ε, m: gaps narrower than this merge into one obstacle.
        dbscan_eps_m: f64 = 0.2, (x > 0);
        /// DBSCAN core-point count (the point itself included).
        dbscan_min_points: usize = 5, (1 <= x <= 100);
        /// Break a cluster where the local direction turns by more than this, degrees.
        break_angle_deg: f64 = 20.0, (0 < x < 180);
        /// In a run of at least 4 × this + 1 points, a break lies at least this many points from
        /// either end, so each side's fitted direction averages range noise (1 cm noise does not
        /// shred a flat wall); shorter runs (small or far obstacles) may break anywhere. Also the
        /// number of end points each segment may trim as off its line.
        break_window_points: usize = 3, (1 <= x <= 20);
        /// Also break a run whose bend deviates from a straight line by more than this, m: the
        /// deviation is estimated as (chord / 4) · sin(turn) from the two sides' fitted
        /// directions (exact for a circular arc to first order), so it averages range noise out
        /// and keeps curves within about this distance of their segments.
        break_deviation_m: f64 = 0.015, (x > 0);
        /// Both sides of a direction break must also span at least this distance, m, so the
        /// point window grows with the beam density: at 0.3 m the beams are 3.7 mm apart, less
        /// than the range noise, and a few points would measure the noise, not the face. Also
        /// the length below which a piece is absorbed into a neighbour or dropped.
        break_baseline_m: f64 = 0.06, (0 <= x <= 0.5);
        /// Break a cluster where consecutive points are farther apart than this factor × ε.
        break_range_jump_factor: f64 = 2.0, (x > 0);
        /// Merge adjacent segments of one cluster whose directions differ by less than this, rad.
        merge_angle_rad: f64 = 0.1, (0 <= x <= pi/2);
        /// … and whose facing endpoints lie closer than this, m.
        merge_distance_m: f64 = 0.2, (x >= 0);
        /// Keep at most this many segments, nearest first.
        max_segments: usize = 64, (1 <= x <= 1024);
        /// Close-range smoothing: each range becomes the median of the returns within an arc of
        /// this length on the surface, m (0: off).
        smooth_arc_m: f64 = 0.03, (0 <= x <= 0.5);
        /// … counting only returns whose range is within this of its own (same surface), m.
        smooth_jump_m: f64 = 0.1, (x > 0);
        /// Segments a scan does not show are still planned with this long after they were
        /// last seen, unless the scan saw through them, s (0: each scan alone).
        memory_s: f64 = 0.3, (0 <= x <= 2);
    }
}

section! {
    /// `[reference]`: position, yaw and joint references (Eq. 12–14, the paper's Section III-D;
    /// docs/ARCHITECTURE.md §4).
    pub struct ReferenceConfig in "reference" {
        /// Nominal horizontal travel speed along the path, m/s.
        speed_horizontal_mps: f64 = 0.2, (x > 0);
        /// Nominal vertical travel speed along the path, m/s.
        speed_vertical_mps: f64 = 0.5, (x > 0);
        /// The yaw reference's travel direction at a node is measured to the first later planned
        /// node at least this far away, and held where none is (the travel axis holds it below
        /// 5 cm/s; a baseline also ignores millimetre wiggles), m.
        yaw_baseline_m: f64 = 0.15, (x > 0);
        /// The travel axis sets the yaw reference only near obstacles: fully within half this
        /// distance of a segment, blended out to the path direction at this distance, m.
        yaw_travel_radius_m: f64 = 1.0, (x > 0);
        /// How fast a node's yaw reference may change from one cycle to the next, rad/s.
        yaw_ref_rate_radps: f64 = 0.5, (x > 0);
        /// d_min: safety distance kept between the vehicle and an obstacle, m (Table II).
        d_min_m: f64 = 0.16, (x >= 0);
        /// Length of the ±body-y clearance rays, m.
        joint_ray_length_m: f64 = 0.5, (x > 0);
        /// α_ref at node k is the maximum over the nodes covering this much time ahead, so the
        /// servo can fold in time, s.
        fold_lookahead_s: f64 = 1.0, (x >= 0);
        /// … and over the nodes this much time behind, so the vehicle stays folded a little after
        /// the clearance rays leave an obstacle, s.
        unfold_delay_s: f64 = 0.3, (x >= 0);
    }
}
