//! The low-level trajectory follower, like the paper's 120 Hz PID: cascaded
//! position/velocity PID → thrust vector → roll/pitch (tilt-limited) and total thrust; attitude
//! PD → angular accelerations → torques through I(α); an α-aware allocation to the four rotors.
//! Like PX4's (`MPC_USE_HTE`), it estimates the hover thrust online, so a vehicle heavier than
//! its model (or weaker rotors) gets the acceleration it is asked for.

use crate::config::SimConfig;
use crate::link::Setpoint;
use crate::model::{ix, State, VehicleParams};

/// Follower state and gains.
#[derive(Debug, Clone)]
pub struct Follower {
    prm: VehicleParams,
    kp: [f64; 3],
    td_s: [f64; 3],
    ti_s: [f64; 3],
    tilt_max_rad: f64,
    att_wn: f64,
    integral: [f64; 3],
    /// Hover-thrust estimator time constant, s (0: off).
    hte_tau_s: f64,
    /// Estimated thrust effectiveness: achieved specific force / commanded thrust per model
    /// mass (1 when the model is right).
    effectiveness: f64,
    /// The last command (net thrust N, roll, pitch) and the velocity it was issued at.
    last: Option<(f64, f64, f64, f64)>,
}

/// Wraps an angle to [−π, π).
pub fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

impl Follower {
    /// `prm` is the follower's idea of the vehicle (the model, not the mismatched plant).
    pub fn new(prm: &VehicleParams, cfg: &SimConfig) -> Self {
        Self {
            prm: prm.clone(),
            kp: cfg.follower_kp,
            td_s: cfg.follower_td_s,
            ti_s: cfg.follower_ti_s,
            tilt_max_rad: cfg.follower_tilt_max_deg.to_radians(),
            att_wn: cfg.attitude_bandwidth_radps,
            integral: [0.0; 3],
            hte_tau_s: cfg.follower_hover_thrust_tau_s,
            effectiveness: 1.0,
            last: None,
        }
    }

    /// The estimated thrust effectiveness (plant specific force per commanded thrust, relative
    /// to the model's); 1 when the model is right.
    pub fn thrust_effectiveness(&self) -> f64 {
        self.effectiveness
    }

    /// One step of the hover-thrust estimator from the vertical acceleration seen since the
    /// last command: a_down = g − k·(T/m)·cos φ cos θ, solved for k and low-passed.
    fn estimate_effectiveness(&mut self, x: &State, dt_s: f64) {
        let Some((thrust, roll, pitch, vd)) = self.last else {
            return;
        };
        if self.hte_tau_s <= 0.0 || dt_s <= 0.0 {
            return;
        }
        let g = self.prm.gravity_mps2;
        let a_down = (x[ix::VD] - vd) / dt_s;
        let lift = thrust / self.prm.mass_kg * roll.cos() * pitch.cos();
        if !(lift > 0.3 * g && a_down.is_finite()) {
            return;
        }
        let k_obs = ((g - a_down) / lift).clamp(0.5, 2.0);
        let gain = (dt_s / self.hte_tau_s).min(1.0);
        self.effectiveness =
            (self.effectiveness + gain * (k_obs - self.effectiveness)).clamp(0.5, 2.0);
    }

    /// Rotor thrust commands (N) for state `x` and setpoint `sp` over a control period `dt_s`.
    pub fn update(&mut self, x: &State, sp: &Setpoint, dt_s: f64) -> [f64; 4] {
        self.estimate_effectiveness(x, dt_s);
        let g = self.prm.gravity_mps2;
        let mut a = [0.0; 3];
        for i in 0..3 {
            let e = sp.p_ned_m[i] - x[ix::PN + i];
            let ev = sp.v_ned_mps[i] - x[ix::VN + i];
            self.integral[i] = (self.integral[i] + e * dt_s).clamp(-2.0, 2.0);
            a[i] = sp.a_ned_mps2[i]
                + self.kp[i] * (e + self.td_s[i] * ev + self.integral[i] / self.ti_s[i]);
        }
        // Thrust acceleration w = a − g ẑ, at least 0.3 g upward, tilt-limited.
        let mut w = [a[0], a[1], (a[2] - g).min(-0.3 * g)];
        let h = w[0].hypot(w[1]);
        let h_max = -w[2] * self.tilt_max_rad.tan();
        if h > h_max {
            w[0] *= h_max / h;
            w[1] *= h_max / h;
        }
        let norm = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let (sy, cy) = x[ix::YAW].sin_cos();
        let fwd = cy * w[0] + sy * w[1];
        let right = -sy * w[0] + cy * w[1];
        let roll_d = (right / norm).clamp(-1.0, 1.0).asin();
        let pitch_d = (-fwd).atan2(-w[2]);
        let thrust = self.prm.mass_kg * norm / self.effectiveness;
        let wn = self.att_wn;
        let (kp, kd) = (wn * wn, 1.8 * wn);
        let (kpy, kdy) = (0.25 * kp, 0.9 * wn);
        // Like PX4, the yaw-rate setpoint (0 when the companion sends none) is added to the
        // rate the yaw loop asks for.
        let acc = [
            kp * (roll_d - x[ix::ROLL]) - kd * x[ix::P],
            kp * (pitch_d - x[ix::PITCH]) - kd * x[ix::Q],
            kpy * wrap_pi(sp.yaw_rad - x[ix::YAW]) + kdy * (sp.yaw_rate_radps - x[ix::R]),
        ];
        let u = self.allocate(x, thrust, acc);
        // A rotor at its bound did not give the thrust asked for: the estimator skips that
        // period rather than learn the saturation as a heavier vehicle (and wind up).
        let saturated = u
            .iter()
            .any(|&v| v <= self.prm.thrust_min_n || v >= self.prm.thrust_max_n);
        self.last = (!saturated).then_some((thrust, x[ix::ROLL], x[ix::PITCH], x[ix::VD]));
        u
    }

    /// u = M(α)⁻¹ [T, τ] with τ = I(α) ω̇ + ω × I(α) ω; each rotor clamped to its bounds.
    fn allocate(&self, x: &State, thrust_n: f64, acc: [f64; 3]) -> [f64; 4] {
        let alpha = x[ix::ALPHA];
        let inertia = self.prm.inertia_kgm2(alpha);
        let w = [x[ix::P], x[ix::Q], x[ix::R]];
        let iw = [inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]];
        let gyro = [
            w[1] * iw[2] - w[2] * iw[1],
            w[2] * iw[0] - w[0] * iw[2],
            w[0] * iw[1] - w[1] * iw[0],
        ];
        let tau: [f64; 3] = std::array::from_fn(|i| inertia[i] * acc[i] + gyro[i]);
        let [arm_x, arm_y] = self.prm.torque_arms_m(alpha);
        let cd = self.prm.rotor_tilt_rad.cos();
        let km = self.prm.yaw_moment_ratio_m * cd;
        let (t, rx, ry, rz) = (thrust_n / cd, tau[0] / arm_x, tau[1] / arm_y, tau[2] / km);
        // Rows of M: Σ = (1,1,1,1), τx ∝ (−1,1,1,−1), τy ∝ (1,−1,1,−1), τz ∝ (−1,−1,1,1):
        // orthogonal, so M⁻¹ is ¼ Mᵀ row by row.
        let u = [
            0.25 * (t - rx + ry - rz),
            0.25 * (t + rx - ry - rz),
            0.25 * (t + rx + ry + rz),
            0.25 * (t - rx - ry + rz),
        ];
        u.map(|v| v.clamp(self.prm.thrust_min_n, self.prm.thrust_max_n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{f, hover_state};

    #[test]
    fn hover_setpoint_gives_hover_thrust() {
        let prm = VehicleParams::default();
        let mut fol = Follower::new(&prm, &SimConfig::default());
        let x = hover_state([0.0, 0.0, -1.0], 0.3);
        let sp = Setpoint {
            p_ned_m: [0.0, 0.0, -1.0],
            yaw_rad: 0.3,
            ..Default::default()
        };
        let u = fol.update(&x, &sp, 1.0 / 120.0);
        for v in u {
            assert!((v - prm.hover_thrust_n()).abs() < 1e-9, "{u:?}");
        }
    }

    #[test]
    fn allocation_produces_the_requested_torques_at_any_alpha() {
        // GIVEN a small torque request at α = 1.2 THEN the model's torque equals it
        let prm = VehicleParams::default();
        let fol = Follower::new(&prm, &SimConfig::default());
        let mut x = hover_state([0.0; 3], 0.0);
        x[ix::ALPHA] = 1.2;
        let u = fol.allocate(&x, 17.0, [1.0, -2.0, 0.5]);
        let xd = f(&prm, &x, &[u[0], u[1], u[2], u[3], 0.0]);
        assert!(
            (xd[ix::P] - 1.0).abs() < 1e-9
                && (xd[ix::Q] + 2.0).abs() < 1e-9
                && (xd[ix::R] - 0.5).abs() < 1e-9
        );
    }

    #[test]
    fn north_error_pitches_nose_down_within_the_tilt_limit() {
        let prm = VehicleParams::default();
        let mut fol = Follower::new(&prm, &SimConfig::default());
        let x = hover_state([0.0, 0.0, -1.0], 0.0);
        let sp = Setpoint {
            p_ned_m: [50.0, 0.0, -1.0],
            ..Default::default()
        };
        let u = fol.update(&x, &sp, 1.0 / 120.0);
        // Nose down = front rotors (u1, u3) lower than rear (u2, u4).
        assert!(u[0] + u[2] < u[1] + u[3], "{u:?}");
    }

    /// Hovers a plant `mass_scale` heavier than the model for `secs`; returns the largest
    /// altitude sag and the follower's final effectiveness estimate.
    fn hover_heavy(mass_scale: f64, hte_tau_s: f64, secs: f64) -> (f64, f64) {
        fly_to_altitude(mass_scale, hte_tau_s, secs, 1.0)
    }

    /// From hover at 1 m, holds a setpoint at `alt_m` for `secs`; returns the largest sag below
    /// 1 m and the follower's final effectiveness estimate.
    fn fly_to_altitude(mass_scale: f64, hte_tau_s: f64, secs: f64, alt_m: f64) -> (f64, f64) {
        use crate::sim::plant::Plant;
        let prm = VehicleParams::default();
        let cfg = SimConfig {
            mass_scale,
            follower_hover_thrust_tau_s: hte_tau_s,
            ..SimConfig::default()
        };
        let x0 = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut plant = Plant::new(&prm, &cfg, x0);
        let mut fol = Follower::new(&prm, &cfg);
        let sp = Setpoint {
            p_ned_m: [0.0, 0.0, -alt_m],
            ..Default::default()
        };
        let (dt, every) = (1.0 / 600.0, 5);
        let mut u = [prm.hover_thrust_n(); 4];
        let mut sag = 0.0f64;
        for i in 0..(secs / dt) as usize {
            if i % every == 0 {
                u = fol.update(&plant.x, &sp, every as f64 * dt);
            }
            plant.step(u, 0.0, [0.0; 2], dt);
            sag = sag.max(plant.x[ix::PD] + 1.0);
        }
        (sag, fol.thrust_effectiveness())
    }

    #[test]
    fn hover_thrust_estimate_learns_a_heavier_vehicle() {
        // GIVEN a plant 15 % heavier than the model
        let (sag_on, k) = hover_heavy(1.15, 0.5, 8.0);
        let (sag_off, k_off) = hover_heavy(1.15, 0.0, 8.0);
        // THEN the estimate converges to 1/1.15 and the sag is a fraction of the PID's alone
        assert!((k - 1.0 / 1.15).abs() < 0.01, "effectiveness {k}");
        assert_eq!(k_off, 1.0);
        assert!(
            sag_on < 0.5 * sag_off,
            "sag {sag_on} m with, {sag_off} m without"
        );
        // AND a right model stays at 1
        let (_, k1) = hover_heavy(1.0, 0.5, 4.0);
        assert!((k1 - 1.0).abs() < 1e-3, "{k1}");
    }

    #[test]
    fn saturated_rotors_do_not_wind_up_the_hover_thrust_estimate() {
        // GIVEN a right model asked to climb 30 m at once: the rotors sit at their maximum
        let (_, k) = fly_to_altitude(1.0, 0.5, 1.0, 31.0);
        // THEN the estimate does not read the missing thrust as a heavier vehicle
        assert!((k - 1.0).abs() < 0.02, "effectiveness {k}");
    }

    #[test]
    fn wrap_pi_wraps() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-15);
    }
}
