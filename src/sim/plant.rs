//! The simulated vehicle: the 14-state model integrated at the plant rate with RK4, first-order
//! motor lag, a rate-limited position servo on the joint with the hardware's stop, optional
//! model mismatch (mass, inertia, thrust scale) and a horizontal gust acceleration.

use crate::config::SimConfig;
use crate::model::{f, ix, State, VehicleParams};

/// The plant's physical state and parameters.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The true vehicle (the model scaled by the mismatch factors).
    prm: VehicleParams,
    /// The true state (configuration frame, NED).
    pub x: State,
    /// Rotor thrusts after the motor lag, N.
    pub thrust_n: [f64; 4],
    thrust_scale: f64,
    motor_tau_s: f64,
    servo_rate_radps: f64,
    servo_max_rad: f64,
}

impl Plant {
    /// The vehicle of `model` scaled by `cfg`'s mass, inertia and thrust factors, at `x0`, its
    /// rotors at the true vehicle's hover thrust.
    pub fn new(model: &VehicleParams, cfg: &SimConfig, x0: State) -> Self {
        let mut prm = model.clone();
        prm.mass_kg *= cfg.mass_scale;
        prm.inertia_a_kgm2 *= cfg.inertia_scale;
        prm.inertia_b_kgm2 *= cfg.inertia_scale;
        prm.inertia_c_kgm2 *= cfg.inertia_scale;
        let h = prm.hover_thrust_n() / cfg.thrust_scale;
        Self {
            servo_rate_radps: model.servo_rate_max_radps,
            servo_max_rad: cfg.servo_max_rad.min(model.joint_max_rad),
            prm,
            x: x0,
            thrust_n: [h; 4],
            thrust_scale: cfg.thrust_scale,
            motor_tau_s: cfg.motor_time_constant_s,
        }
    }

    /// Advances `dt_s` with rotor commands `u_cmd_n`, joint command `alpha_cmd_rad` and a
    /// horizontal disturbance acceleration (north, east), m/s².
    pub fn step(&mut self, u_cmd_n: [f64; 4], alpha_cmd_rad: f64, gust_mps2: [f64; 2], dt_s: f64) {
        let k = if self.motor_tau_s > 0.0 {
            (dt_s / self.motor_tau_s).min(1.0)
        } else {
            1.0
        };
        for (t, c) in self.thrust_n.iter_mut().zip(u_cmd_n) {
            let c = if c.is_finite() { c } else { *t };
            *t += k * (c - *t);
        }
        let s = self.thrust_scale;
        let u = [
            self.thrust_n[0] * s,
            self.thrust_n[1] * s,
            self.thrust_n[2] * s,
            self.thrust_n[3] * s,
            0.0,
        ];
        let x = self.x;
        let axpy =
            |a: &State, b: &State, h: f64| -> State { std::array::from_fn(|i| a[i] + h * b[i]) };
        let k1 = f(&self.prm, &x, &u);
        let k2 = f(&self.prm, &axpy(&x, &k1, 0.5 * dt_s), &u);
        let k3 = f(&self.prm, &axpy(&x, &k2, 0.5 * dt_s), &u);
        let k4 = f(&self.prm, &axpy(&x, &k3, dt_s), &u);
        let mut next: State =
            std::array::from_fn(|i| x[i] + dt_s / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        next[ix::VN] += gust_mps2[0] * dt_s;
        next[ix::VE] += gust_mps2[1] * dt_s;
        // The joint is a position servo: rate-limited towards the command, stopped at its limit.
        let target = alpha_cmd_rad.clamp(0.0, self.servo_max_rad);
        let target = if target.is_finite() {
            target
        } else {
            x[ix::ALPHA]
        };
        let max_step = self.servo_rate_radps * dt_s;
        let delta = (target - x[ix::ALPHA]).clamp(-max_step, max_step);
        next[ix::ALPHA] = x[ix::ALPHA] + delta;
        next[ix::ALPHA_DOT] = delta / dt_s;
        if next.iter().all(|v| v.is_finite()) {
            self.x = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;

    #[test]
    fn hover_thrust_holds_position() {
        let prm = VehicleParams::default();
        let mut p = Plant::new(
            &prm,
            &SimConfig::default(),
            hover_state([0.0, 0.0, -1.0], 0.0),
        );
        let h = prm.hover_thrust_n();
        for _ in 0..500 {
            p.step([h; 4], 0.0, [0.0; 2], 0.002);
        }
        assert!(p
            .x
            .iter()
            .zip(hover_state([0.0, 0.0, -1.0], 0.0))
            .all(|(a, b)| (a - b).abs() < 1e-9));
    }

    #[test]
    fn servo_is_rate_limited_and_stops_at_the_hardware_limit() {
        let prm = VehicleParams::default();
        let mut p = Plant::new(
            &prm,
            &SimConfig::default(),
            hover_state([0.0, 0.0, -1.0], 0.0),
        );
        let h = prm.hover_thrust_n();
        for _ in 0..250 {
            p.step([h; 4], 3.0, [0.0; 2], 0.002); // 0.5 s at 90°/s: π/4
        }
        assert!((p.x[ix::ALPHA] - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        for _ in 0..1000 {
            p.step([h; 4], 3.0, [0.0; 2], 0.002);
        }
        assert!((p.x[ix::ALPHA] - 1.54).abs() < 1e-12 && p.x[ix::ALPHA_DOT] == 0.0);
    }

    #[test]
    fn heavier_plant_sinks_on_model_hover_thrust() {
        let prm = VehicleParams::default();
        let cfg = SimConfig {
            mass_scale: 1.1,
            ..SimConfig::default()
        };
        let mut p = Plant::new(&prm, &cfg, hover_state([0.0, 0.0, -1.0], 0.0));
        for _ in 0..100 {
            p.step([prm.hover_thrust_n(); 4], 0.0, [0.0; 2], 0.002);
        }
        assert!(p.x[ix::VD] > 0.0);
    }
}
