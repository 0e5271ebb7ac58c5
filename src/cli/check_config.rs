//! `morphoplan check-config FILE`: what a valid config amounts to, in one screen.

use morphoplan::config::Config;

/// A short human summary for `check-config`.
pub fn config_summary(cfg: &Config) -> String {
    let v = &cfg.vehicle;
    let prm = morphoplan::model::VehicleParams::from(v);
    let m = &cfg.mpc;
    let c = &cfg.cost;
    format!(
        "vehicle: {:.3} kg, arm {:.3} m, width {:.3} m unfolded / {:.3} m folded\n\
         mpc: N = {} x {:.3} s ({:.1} s horizon), {} RK4 substep(s)\n\
         cost: W_o = {:.4}, d0 = {:.2} m, reduction factor {}, w_long {} / w_lat {}\n\
         perception: eps {:.2} m, min points {}, max {} segments\n\
         lidar: {} beams at {} Hz, {}..{} m",
        v.mass_kg,
        v.arm_length_m,
        morphoplan::model::footprint::total_width_m(&prm, 0.0),
        morphoplan::model::footprint::total_width_m(&prm, v.joint_max_rad),
        m.horizon_steps,
        m.dt_s,
        m.horizon_steps as f64 * m.dt_s,
        m.rk4_substeps,
        c.obstacle_weight,
        c.d0_m,
        if c.crf { "on" } else { "off" },
        c.weight_longitudinal,
        c.weight_lateral,
        cfg.perception.dbscan_eps_m,
        cfg.perception.dbscan_min_points,
        cfg.perception.max_segments,
        cfg.lidar.beams_per_turn,
        cfg.lidar.rate_hz,
        cfg.lidar.range_min_m,
        cfg.lidar.range_max_m,
    )
}
