//! Continuous dynamics ẋ = f(x, u) of the MorphoCopter (paper Section III-A, Eq. 1–7).
//!
//! State x = [p (NED, m), v (NED, m/s), φ θ ψ (ZYX Euler, rad), p q r (body FRD, rad/s),
//! α (rad), α̇ (rad/s)]; input u = [u1..u4 rotor thrusts (N), u_α joint torque (N·m)].

use super::dual::Real;
use super::params::VehicleParams;

/// Number of states.
pub const NX: usize = 14;
/// Number of inputs.
pub const NU: usize = 5;

/// State indices.
pub mod ix {
    /// North position, m.
    pub const PN: usize = 0;
    /// East position, m.
    pub const PE: usize = 1;
    /// Down position, m (altitude is −PD).
    pub const PD: usize = 2;
    /// North velocity, m/s.
    pub const VN: usize = 3;
    /// East velocity, m/s.
    pub const VE: usize = 4;
    /// Down velocity, m/s.
    pub const VD: usize = 5;
    /// Roll φ, rad.
    pub const ROLL: usize = 6;
    /// Pitch θ, rad.
    pub const PITCH: usize = 7;
    /// Yaw ψ of the configuration frame, rad.
    pub const YAW: usize = 8;
    /// Body roll rate p, rad/s.
    pub const P: usize = 9;
    /// Body pitch rate q, rad/s.
    pub const Q: usize = 10;
    /// Body yaw rate r, rad/s.
    pub const R: usize = 11;
    /// Joint angle α, rad (0 unfolded).
    pub const ALPHA: usize = 12;
    /// Joint rate α̇, rad/s.
    pub const ALPHA_DOT: usize = 13;
}

/// A state vector.
pub type State = [f64; NX];
/// An input vector.
pub type Input = [f64; NU];

/// ẋ = f(x, u).
///
/// - ṗ = v; v̇ = [0, 0, g] + R(φ, θ, ψ)·[0, 0, −T]/m with T = cos δ · Σ u_i (Eq. 2–3).
/// - [φ̇, θ̇, ψ̇] = W⁻¹ [p, q, r] with the ZYX matrix W (Eq. 4–5 as docs/ARCHITECTURE.md §4
///   writes them: the paper prints +sin θ and swaps θ̇/ψ̇, typos), i.e.
///   φ̇ = p + tan θ (sin φ q + cos φ r), θ̇ = cos φ q − sin φ r, ψ̇ = (sin φ q + cos φ r) / cos θ.
/// - ω̇ = I(α)⁻¹ (τ − ω × I(α) ω) with the α-dependent inertia and torque map (Eq. 6).
/// - α̈ = u_α / I_joint.
pub fn f<T: Real>(prm: &VehicleParams, x: &[T; NX], u: &[T; NU]) -> [T; NX] {
    use ix::*;
    let (sphi, cphi) = (x[ROLL].sin(), x[ROLL].cos());
    let (sth, cth) = (x[PITCH].sin(), x[PITCH].cos());
    let (spsi, cpsi) = (x[YAW].sin(), x[YAW].cos());
    let thrust = (u[0] + u[1] + u[2] + u[3]) * prm.rotor_tilt_rad.cos();
    let a_over = thrust / prm.mass_kg;
    // Third column of R = Rz(ψ) Ry(θ) Rx(φ): the body z axis in NED.
    let zn = cpsi * sth * cphi + spsi * sphi;
    let ze = spsi * sth * cphi - cpsi * sphi;
    let zd = cth * cphi;

    let (p, q, r) = (x[P], x[Q], x[R]);
    let tmp = sphi * q + cphi * r;

    // α-dependent inertia and lever arms: s = sin(π/4 − α/2), c = cos(π/4 − α/2).
    let half = -(x[ALPHA] * 0.5) + std::f64::consts::FRAC_PI_4;
    let (s, c) = (half.sin(), half.cos());
    let (ia, ib) = (prm.inertia_a_kgm2, prm.inertia_b_kgm2);
    let i_roll = s * s * ia + c * c * ib;
    let i_pitch = c * c * ia + s * s * ib;
    let i_yaw = prm.inertia_c_kgm2;
    let (l, km, d) = (prm.arm_length_m, prm.yaw_moment_ratio_m, prm.rotor_tilt_rad);
    let arm_x = s * (l * d.cos()) + c * (km * d.sin());
    let arm_y = c * (l * d.cos()) + s * (km * d.sin());
    let tau_x = (-u[0] + u[1] + u[2] - u[3]) * arm_x;
    let tau_y = (u[0] - u[1] + u[2] - u[3]) * arm_y;
    let tau_z = (-u[0] - u[1] + u[2] + u[3]) * (km * d.cos());
    // ω × Iω for diagonal I.
    let gx = q * r * (-i_pitch + i_yaw);
    let gy = p * r * (i_roll - i_yaw);
    let gz = p * q * (i_pitch - i_roll);

    [
        x[VN],
        x[VE],
        x[VD],
        -(a_over * zn),
        -(a_over * ze),
        -(a_over * zd) + prm.gravity_mps2,
        p + sth / cth * tmp,
        cphi * q - sphi * r,
        tmp / cth,
        (tau_x - gx) / i_roll,
        (tau_y - gy) / i_pitch,
        (tau_z - gz) / i_yaw,
        x[ALPHA_DOT],
        u[4] / prm.joint_inertia_kgm2,
    ]
}

/// The body z axis (the thrust direction, down through the vehicle) in NED: the third
/// column of R = Rz(ψ) Ry(θ) Rx(φ), as [`f`] uses it.
pub fn body_z_ned(x: &State) -> [f64; 3] {
    let (sphi, cphi) = x[ix::ROLL].sin_cos();
    let (sth, cth) = x[ix::PITCH].sin_cos();
    let (spsi, cpsi) = x[ix::YAW].sin_cos();
    [
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    ]
}

/// The hover state at a position and yaw (level, at rest, unfolded).
pub fn hover_state(p_ned_m: [f64; 3], yaw_rad: f64) -> State {
    let mut x = [0.0; NX];
    x[..3].copy_from_slice(&p_ned_m);
    x[ix::YAW] = yaw_rad;
    x
}

/// The hover input: every rotor at m g / (4 cos δ), no joint torque.
pub fn hover_input(prm: &VehicleParams) -> Input {
    let h = prm.hover_thrust_n();
    [h, h, h, h, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_is_an_equilibrium_at_every_alpha_and_yaw() {
        let prm = VehicleParams::default();
        for &(alpha, yaw) in &[(0.0, 0.0), (0.7, 2.0), (std::f64::consts::FRAC_PI_2, -3.0)] {
            let mut x = hover_state([1.0, -2.0, -1.2], yaw);
            x[ix::ALPHA] = alpha;
            let xd = f(&prm, &x, &hover_input(&prm));
            assert!(xd.iter().all(|v| v.abs() < 1e-12), "{xd:?}");
        }
    }

    #[test]
    fn equal_thrusts_give_zero_torque() {
        let prm = VehicleParams::default();
        for i in 0..=10 {
            let mut x = hover_state([0.0; 3], 0.0);
            x[ix::ALPHA] = i as f64 * 0.157;
            let xd = f(&prm, &x, &[5.0, 5.0, 5.0, 5.0, 0.0]);
            assert_eq!(&xd[ix::P..=ix::R], &[0.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn differential_thrust_rolls_with_the_table_lever_arm() {
        // GIVEN α = 0 (s = c = √2/2) and +1 N on u2 and u3 (the left rotors push up: roll right)
        let prm = VehicleParams::default();
        let x = hover_state([0.0; 3], 0.0);
        let h = prm.hover_thrust_n();
        let xd = f(&prm, &x, &[h, h + 1.0, h + 1.0, h, 0.0]);
        // THEN ṗ = 2 · (l cos δ s + k_m sin δ c) / I_roll with I_roll = (A + B)/2
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let d = 25f64.to_radians();
        let arm = 0.228 * d.cos() * s + 0.055 * d.sin() * s;
        let expect = 2.0 * arm / ((0.0181129 + 0.0028706) / 2.0);
        assert!(
            (xd[ix::P] - expect).abs() < 1e-9,
            "{} vs {expect}",
            xd[ix::P]
        );
        assert_eq!(xd[ix::Q], 0.0);
    }

    #[test]
    fn joint_is_a_double_integrator() {
        let prm = VehicleParams::default();
        let mut x = hover_state([0.0; 3], 0.0);
        x[ix::ALPHA_DOT] = 0.3;
        let mut u = hover_input(&prm);
        u[4] = 0.5;
        let xd = f(&prm, &x, &u);
        assert_eq!(xd[ix::ALPHA], 0.3);
        assert!((xd[ix::ALPHA_DOT] - 0.5 / 0.0071648).abs() < 1e-12);
    }

    #[test]
    fn table_values_at_unfolded_and_folded() {
        let prm = VehicleParams::default();
        let (a, b) = (0.0181129, 0.0028706);
        let i0 = prm.inertia_kgm2(0.0);
        assert!((i0[0] - (a + b) / 2.0).abs() < 1e-12 && (i0[1] - (a + b) / 2.0).abs() < 1e-12);
        let i90 = prm.inertia_kgm2(std::f64::consts::FRAC_PI_2);
        assert!((i90[0] - b).abs() < 1e-12 && (i90[1] - a).abs() < 1e-12);
        assert_eq!(i90[2], 0.0171014);
        // Lever arms at α = π/2: s = 0, c = 1 → roll arm k_m sin δ, pitch arm l cos δ.
        let d = 25f64.to_radians();
        let arms = prm.torque_arms_m(std::f64::consts::FRAC_PI_2);
        assert!((arms[0] - 0.055 * d.sin()).abs() < 1e-12);
        assert!((arms[1] - 0.228 * d.cos()).abs() < 1e-12);
    }
}
