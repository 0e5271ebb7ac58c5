//! The vehicle state estimate from the autopilot's telemetry (pure): LOCAL_POSITION_NED gives
//! position and velocity (NED), ATTITUDE the attitude and body rates in the autopilot's frame,
//! turned into the configuration frame with δ = factor·α (the autopilot's attitude frame is
//! the configuration frame turned by δ about body z).
//!
//! PX4 does not report the joint, so α is the last commanded joint angle passed through the
//! servo's rate limit (`vehicle.servo_rate_max_radps`, stopped at `vehicle.joint_max_rad`),
//! the same model the simulator's plant uses; α̇ is that limited rate.

use super::frames::from_autopilot;
use crate::model::{ix, State, NX};
use mavlink::dialects::common::{ATTITUDE_DATA, LOCAL_POSITION_NED_DATA};

/// The servo model and frame factor the estimate needs.
#[derive(Debug, Clone, Copy)]
pub struct JointModel {
    /// Servo rate limit |α̇|, rad/s (`vehicle.servo_rate_max_radps`).
    pub servo_rate_radps: f64,
    /// Joint stop α_max, rad (`vehicle.joint_max_rad`).
    pub joint_max_rad: f64,
    /// δ = factor·α between the autopilot's attitude frame and the configuration frame.
    pub yaw_offset_factor: f64,
}

/// Latest telemetry and the joint estimate.
#[derive(Debug, Clone)]
pub struct Telemetry {
    joint: JointModel,
    /// Receive time, position and velocity (NED).
    position: Option<(f64, [f64; 3], [f64; 3])>,
    /// Receive time, Euler angles and body rates (autopilot frame).
    attitude: Option<(f64, [f64; 3], [f64; 3])>,
    alpha_cmd_rad: f64,
    alpha_rad: f64,
    alpha_dot_radps: f64,
    joint_t_s: Option<f64>,
}

fn finite<const N: usize>(v: [f32; N]) -> Option<[f64; N]> {
    v.iter().all(|x| x.is_finite()).then(|| v.map(f64::from))
}

impl Telemetry {
    /// No telemetry yet; the joint estimate starts unfolded.
    pub fn new(joint: JointModel) -> Self {
        Self {
            joint,
            position: None,
            attitude: None,
            alpha_cmd_rad: 0.0,
            alpha_rad: 0.0,
            alpha_dot_radps: 0.0,
            joint_t_s: None,
        }
    }

    /// Takes a LOCAL_POSITION_NED received at `t_s`; non-finite values are ignored.
    pub fn on_local_position(&mut self, t_s: f64, m: &LOCAL_POSITION_NED_DATA) {
        if let (Some(p), Some(v)) = (finite([m.x, m.y, m.z]), finite([m.vx, m.vy, m.vz])) {
            self.position = Some((t_s, p, v));
        }
    }

    /// Takes an ATTITUDE received at `t_s`; non-finite values are ignored.
    pub fn on_attitude(&mut self, t_s: f64, m: &ATTITUDE_DATA) {
        let e = finite([m.roll, m.pitch, m.yaw]);
        let w = finite([m.rollspeed, m.pitchspeed, m.yawspeed]);
        if let (Some(e), Some(w)) = (e, w) {
            self.attitude = Some((t_s, e, w));
        }
    }

    /// Advances the servo model to `t_s`, then records a new joint command (rad).
    pub fn command_joint(&mut self, t_s: f64, alpha_rad: f64) {
        self.advance_joint(t_s);
        if alpha_rad.is_finite() {
            self.alpha_cmd_rad = alpha_rad.clamp(0.0, self.joint.joint_max_rad);
        }
    }

    fn advance_joint(&mut self, t_s: f64) {
        let dt = self.joint_t_s.map_or(0.0, |t0| (t_s - t0).max(0.0));
        self.joint_t_s = Some(t_s.max(self.joint_t_s.unwrap_or(t_s)));
        if dt <= 0.0 {
            return;
        }
        let step = self.joint.servo_rate_radps * dt;
        let d = (self.alpha_cmd_rad - self.alpha_rad).clamp(-step, step);
        self.alpha_rad += d;
        self.alpha_dot_radps = d / dt;
    }

    /// The estimated joint angle (rad) at `t_s`.
    pub fn joint_rad(&mut self, t_s: f64) -> f64 {
        self.advance_joint(t_s);
        self.alpha_rad
    }

    /// Seconds since the last LOCAL_POSITION_NED; None before the first.
    pub fn position_age_s(&self, t_s: f64) -> Option<f64> {
        self.position.map(|(t, _, _)| t_s - t)
    }

    /// Seconds since the older of the last LOCAL_POSITION_NED and the last ATTITUDE: the
    /// state is as old as its oldest part. None before both arrived.
    pub fn state_age_s(&self, t_s: f64) -> Option<f64> {
        let (tp, _, _) = self.position?;
        let (ta, _, _) = self.attitude?;
        Some(t_s - tp.min(ta))
    }

    /// The last joint command (rad), which the servo is moving to.
    pub fn joint_command_rad(&self) -> f64 {
        self.alpha_cmd_rad
    }

    /// The last velocity (NED), if any.
    pub fn velocity_ned_mps(&self) -> Option<[f64; 3]> {
        self.position.map(|(_, _, v)| v)
    }

    /// The last position (NED), if any.
    pub fn position_ned_m(&self) -> Option<[f64; 3]> {
        self.position.map(|(_, p, _)| p)
    }

    /// The 14-state estimate (configuration frame) once both position and attitude arrived.
    pub fn state(&mut self, t_s: f64) -> Option<State> {
        let alpha = self.joint_rad(t_s);
        let (_, p, v) = self.position?;
        let (_, e_ap, w_ap) = self.attitude?;
        let (e, w) = from_autopilot(e_ap, w_ap, self.joint.yaw_offset_factor * alpha);
        let mut x = [0.0; NX];
        x[ix::PN..=ix::PD].copy_from_slice(&p);
        x[ix::VN..=ix::VD].copy_from_slice(&v);
        x[ix::ROLL..=ix::YAW].copy_from_slice(&e);
        x[ix::P..=ix::R].copy_from_slice(&w);
        x[ix::ALPHA] = alpha;
        x[ix::ALPHA_DOT] = self.alpha_dot_radps;
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tel() -> Telemetry {
        Telemetry::new(JointModel {
            servo_rate_radps: std::f64::consts::FRAC_PI_2,
            joint_max_rad: std::f64::consts::FRAC_PI_2,
            yaw_offset_factor: 0.5,
        })
    }

    #[test]
    fn joint_estimate_is_rate_limited_like_the_servo() {
        // GIVEN a command of π/2 at t 0 WHEN 0.5 s pass at 90°/s THEN α = π/4.
        let mut t = tel();
        t.command_joint(0.0, 3.0);
        assert!((t.joint_rad(0.5) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((t.joint_rad(5.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn state_needs_position_and_attitude_and_removes_the_yaw_offset() {
        let mut t = tel();
        let lp = LOCAL_POSITION_NED_DATA {
            time_boot_ms: 0,
            x: 1.0,
            y: 2.0,
            z: -1.5,
            vx: 0.1,
            vy: 0.0,
            vz: 0.0,
        };
        t.on_local_position(0.0, &lp);
        assert!(t.state(0.0).is_none());
        t.command_joint(0.0, 1.0);
        let at = ATTITUDE_DATA {
            time_boot_ms: 0,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.9,
            rollspeed: 0.0,
            pitchspeed: 0.0,
            yawspeed: 0.0,
        };
        t.on_attitude(1.0, &at);
        let x = t.state(1.0).unwrap();
        // α(1 s) = min(1, π/2·1) = 1 → ψ = 0.9 − 0.5·1 = 0.4.
        assert!((x[ix::ALPHA] - 1.0).abs() < 1e-12);
        assert!((x[ix::YAW] - 0.4).abs() < 1e-6);
        assert_eq!(x[ix::PE], 2.0);
        let bad = LOCAL_POSITION_NED_DATA { x: f32::NAN, ..lp };
        t.on_local_position(2.0, &bad);
        assert_eq!(t.position_age_s(2.0), Some(2.0));
    }
}
