//! The horizontal disturbance acceleration (wind, a push), estimated from successive state
//! estimates, and handed to the follower as acceleration feed-forward (docs/ARCHITECTURE.md
//! §4, "Disturbance feed-forward").
//!
//! Why: the planner replans from the measured state every cycle, so a steady push that moves
//! the vehicle off its plan also moves the next plan's start, and the follower's position
//! error (what its feedback acts on) never builds up. Measured on narrow_window and
//! cluttered_pillars under 0.5 m/s² gusts: 3 of 16 flights touched; with the true gust fed
//! forward, none did. This estimate is what makes that feed-forward available off the
//! simulator.
//!
//! Model (the dynamics of paper Eq. 2–3 plus a horizontal disturbance d): v̇ = g ẑ − (T/m) z + d,
//! with z the body z axis in NED. Assuming no vertical disturbance, the down row gives the
//! specific thrust T/m = (g − v̇_d) / z_d, so d_h = v̇_h + (T/m) z_h, where the vehicle's mass
//! and thrust scale drop out (a heavier vehicle is not a push). Over one cycle, v̇ is the
//! velocity difference and z the mean of its two ends; the raw value is low-passed.

use crate::model::dynamics::body_z_ned;
use crate::model::{ix, State};

/// Estimates the horizontal disturbance acceleration from state estimates at cycle times.
#[derive(Debug, Clone)]
pub struct DisturbanceEstimator {
    time_constant_s: f64,
    max_mps2: f64,
    gravity_mps2: f64,
    last: Option<(f64, State)>,
    estimate: [f64; 2],
}

/// Longest gap between two state estimates the estimator differences, s; a longer one
/// restarts it (the velocity difference no longer describes one push).
const MAX_GAP_S: f64 = 0.5;

impl DisturbanceEstimator {
    /// An estimator low-passing with `time_constant_s` and clamping each axis to
    /// ±`max_mps2` (0 keeps the estimate at zero).
    pub fn new(time_constant_s: f64, max_mps2: f64, gravity_mps2: f64) -> Self {
        Self {
            time_constant_s: time_constant_s.max(1e-6),
            max_mps2: max_mps2.max(0.0),
            gravity_mps2,
            last: None,
            estimate: [0.0; 2],
        }
    }

    /// The current estimate (north, east), m/s².
    pub fn estimate(&self) -> [f64; 2] {
        self.estimate
    }

    /// Forgets everything: the estimate is zero until two states have been seen again.
    pub fn reset(&mut self) {
        self.last = None;
        self.estimate = [0.0; 2];
    }

    /// Takes the state estimate at `t_s` and returns the updated estimate (north, east), m/s².
    /// The same time again changes nothing; a non-finite state, time going backwards, a gap
    /// over 0.5 s or a vehicle tilted past 60° restart the estimate from zero rather than
    /// extrapolate.
    pub fn update(&mut self, x: &State, t_s: f64) -> [f64; 2] {
        if !t_s.is_finite() || x.iter().any(|v| !v.is_finite()) {
            self.reset();
            return self.estimate;
        }
        if self.last.is_some_and(|(t0, _)| t0 == t_s) {
            // The same state estimate again (no newer one arrived): nothing new to learn.
            return self.estimate;
        }
        let Some((t0, x0)) = self.last.replace((t_s, *x)) else {
            return self.estimate;
        };
        let dt = t_s - t0;
        if !(0.0..=MAX_GAP_S).contains(&dt) {
            // Time went back (a new flight), or the stream stalled.
            self.estimate = [0.0; 2];
            return self.estimate;
        }
        let (z0, z1) = (body_z_ned(&x0), body_z_ned(x));
        let z: [f64; 3] = std::array::from_fn(|i| 0.5 * (z0[i] + z1[i]));
        if z[2] < 0.5 {
            self.estimate = [0.0; 2];
            return self.estimate;
        }
        let a: [f64; 3] = std::array::from_fn(|i| (x[ix::VN + i] - x0[ix::VN + i]) / dt);
        let specific_thrust = (self.gravity_mps2 - a[2]) / z[2];
        let raw = [a[0] + specific_thrust * z[0], a[1] + specific_thrust * z[1]];
        let gain = 1.0 - (-dt / self.time_constant_s).exp();
        let m = self.max_mps2;
        for (e, r) in self.estimate.iter_mut().zip(raw) {
            *e = (*e + gain * (r - *e)).clamp(-m, m);
        }
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{f, hover_input, hover_state, Discretizer, VehicleParams};

    /// Flies the model for `seconds` at a fixed input with a constant push `d`, feeding the
    /// estimator every 0.1 s; returns its estimate.
    fn fly(prm: &VehicleParams, x: State, u: [f64; 5], d: [f64; 2], seconds: f64) -> [f64; 2] {
        let mut est = DisturbanceEstimator::new(0.3, 3.0, prm.gravity_mps2);
        let disc = Discretizer::new(prm.clone(), 0.01, 1);
        let mut x = x;
        let mut out = [0.0; 2];
        for k in 0..=(seconds * 100.0) as usize {
            if k % 10 == 0 {
                out = est.update(&x, k as f64 * 0.01);
            }
            x = disc.step(&x, &u);
            x[ix::VN] += d[0] * 0.01;
            x[ix::VE] += d[1] * 0.01;
        }
        out
    }

    #[test]
    fn a_steady_push_on_a_tilted_vehicle_is_found_and_its_tilt_is_not() {
        // GIVEN a vehicle rolled 0.1 rad and pitched −0.05 at a yaw of 0.7, thrust holding
        // altitude, so the thrust itself accelerates it sideways, AND a push of (0.4, −0.3)
        let prm = VehicleParams::default();
        let mut x = hover_state([0.0, 0.0, -1.0], 0.7);
        x[ix::ROLL] = 0.1;
        x[ix::PITCH] = -0.05;
        let t = prm.hover_thrust_n() / (0.1f64.cos() * 0.05f64.cos());
        let u = [t, t, t, t, 0.0];
        // (the input keeps the attitude: no torque)
        let xd = f(&prm, &x, &u);
        assert!(xd[ix::P].abs() < 1e-9 && xd[ix::VD].abs() < 1e-9, "{xd:?}");
        // WHEN the estimator watches it for 3 s (ten time constants)
        let d = fly(&prm, x, u, [0.4, -0.3], 3.0);
        // THEN it reports the push, not the thrust's own sideways part (about 1 m/s²)
        assert!(
            (d[0] - 0.4).abs() < 0.01 && (d[1] + 0.3).abs() < 0.01,
            "{d:?}"
        );
    }

    #[test]
    fn a_heavier_vehicle_is_not_a_push() {
        // GIVEN a vehicle rolled 0.15 rad with 20 % less thrust than holding altitude takes
        // (it sinks and drifts less sideways than g tan φ), no push
        let prm = VehicleParams::default();
        let mut x = hover_state([0.0, 0.0, -1.0], 0.3);
        x[ix::ROLL] = 0.15;
        let mut u = hover_input(&prm);
        for v in &mut u[..4] {
            *v /= 1.2 * 0.15f64.cos();
        }
        let d = fly(&prm, x, u, [0.0, 0.0], 2.0);
        assert!(d[0].abs() < 1e-6 && d[1].abs() < 1e-6, "{d:?}");
    }

    #[test]
    fn the_estimate_is_clamped_and_restarts_after_a_gap_or_time_going_back() {
        let prm = VehicleParams::default();
        let mut est = DisturbanceEstimator::new(0.1, 0.5, prm.gravity_mps2);
        let mut x = hover_state([0.0; 3], 0.0);
        est.update(&x, 0.0);
        x[ix::VN] = 1.0; // 10 m/s² over 0.1 s, level: a push far past the clamp
        let d = est.update(&x, 0.1);
        assert_eq!(d[0], 0.5);
        // The same time again: unchanged.
        assert_eq!(est.update(&x, 0.1), d);
        // A 1 s gap: the difference is not taken, the estimate restarts.
        assert_eq!(est.update(&x, 1.1), [0.0; 2]);
        x[ix::VN] = 1.05;
        assert!(est.update(&x, 1.2)[0] > 0.0);
        assert_eq!(est.update(&x, 0.5), [0.0; 2]);
        // A non-finite state resets it.
        x[ix::VE] = f64::NAN;
        assert_eq!(est.update(&x, 0.6), [0.0; 2]);
        assert_eq!(est.estimate(), [0.0; 2]);
    }
}
