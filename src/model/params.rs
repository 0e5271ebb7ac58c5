//! Vehicle parameters in SI units, derived once from `[vehicle]`.

use crate::config::VehicleConfig;

/// MorphoCopter parameters (docs/ARCHITECTURE.md §4). Angles in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    /// Total mass m, kg.
    pub mass_kg: f64,
    /// Gravitational acceleration g, m/s².
    pub gravity_mps2: f64,
    /// Centre of mass to each rotor centre, l, m.
    pub arm_length_m: f64,
    /// Propeller radius p_l/2, m.
    pub prop_radius_m: f64,
    /// Rotor tilt δ, rad.
    pub rotor_tilt_rad: f64,
    /// Yaw moment per newton of thrust k_m, m.
    pub yaw_moment_ratio_m: f64,
    /// A of I_roll = A s² + B c², kg·m².
    pub inertia_a_kgm2: f64,
    /// B of I_roll = A s² + B c², kg·m².
    pub inertia_b_kgm2: f64,
    /// Yaw inertia C, kg·m².
    pub inertia_c_kgm2: f64,
    /// Joint inertia I_joint, kg·m².
    pub joint_inertia_kgm2: f64,
    /// Per-rotor thrust lower bound, N.
    pub thrust_min_n: f64,
    /// Per-rotor thrust upper bound, N.
    pub thrust_max_n: f64,
    /// Joint torque bound |u_α|, N·m.
    pub joint_torque_max_nm: f64,
    /// Joint angle upper bound α_max, rad.
    pub joint_max_rad: f64,
    /// Servo rate bound |α̇|, rad/s.
    pub servo_rate_max_radps: f64,
    /// Autopilot yaw = ψ + factor·α (docs/ARCHITECTURE.md §3).
    pub yaw_offset_factor: f64,
}

impl From<&VehicleConfig> for VehicleParams {
    fn from(c: &VehicleConfig) -> Self {
        Self {
            mass_kg: c.mass_kg,
            gravity_mps2: c.gravity_mps2,
            arm_length_m: c.arm_length_m,
            prop_radius_m: c.prop_radius_m,
            rotor_tilt_rad: c.rotor_tilt_deg.to_radians(),
            yaw_moment_ratio_m: c.yaw_moment_ratio_m,
            inertia_a_kgm2: c.inertia_a_kgm2,
            inertia_b_kgm2: c.inertia_b_kgm2,
            inertia_c_kgm2: c.inertia_c_kgm2,
            joint_inertia_kgm2: c.joint_inertia_kgm2,
            thrust_min_n: c.thrust_min_n,
            thrust_max_n: c.thrust_max_n,
            joint_torque_max_nm: c.joint_torque_max_nm,
            joint_max_rad: c.joint_max_rad,
            servo_rate_max_radps: c.servo_rate_max_radps,
            yaw_offset_factor: c.yaw_offset_factor,
        }
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self::from(&VehicleConfig::default())
    }
}

impl VehicleParams {
    /// Per-rotor hover thrust u_i = m g / (4 cos δ), N.
    pub fn hover_thrust_n(&self) -> f64 {
        self.mass_kg * self.gravity_mps2 / (4.0 * self.rotor_tilt_rad.cos())
    }

    /// (s, c) = (sin(π/4 − α/2), cos(π/4 − α/2)): the arm's half-angle terms of the α-dependent inertia
    /// and torque arms (Eq. 6, docs/ARCHITECTURE.md §4).
    pub fn arm_sc(alpha_rad: f64) -> (f64, f64) {
        let a = std::f64::consts::FRAC_PI_4 - 0.5 * alpha_rad;
        (a.sin(), a.cos())
    }

    /// (I_roll, I_pitch, I_yaw) at joint angle α, kg·m².
    pub fn inertia_kgm2(&self, alpha_rad: f64) -> [f64; 3] {
        let (s, c) = Self::arm_sc(alpha_rad);
        let (a, b) = (self.inertia_a_kgm2, self.inertia_b_kgm2);
        [
            a * s * s + b * c * c,
            a * c * c + b * s * s,
            self.inertia_c_kgm2,
        ]
    }

    /// Lever arms (roll, pitch) per newton of the differential thrust, m:
    /// (l cos δ · s + k_m sin δ · c, l cos δ · c + k_m sin δ · s).
    pub fn torque_arms_m(&self, alpha_rad: f64) -> [f64; 2] {
        let (s, c) = Self::arm_sc(alpha_rad);
        let (l, km, d) = (
            self.arm_length_m,
            self.yaw_moment_ratio_m,
            self.rotor_tilt_rad,
        );
        [
            l * d.cos() * s + km * d.sin() * c,
            l * d.cos() * c + km * d.sin() * s,
        ]
    }
}
