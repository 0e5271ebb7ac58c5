//! The configuration frame (the MPC's body frame, bisecting the two arms) and the autopilot's
//! body frame, rotated from it by δ = factor·α about body z (the authors' implementation).
//! World frames agree: both are local NED, so positions and velocities pass unchanged.

use crate::perception::frames::rotation_ned_from_body;

/// Where commands go: the autopilot's system and component ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    /// The autopilot's MAVLink system id.
    pub system_id: u8,
    /// Its component id.
    pub component_id: u8,
}

/// Yaw sent to the autopilot: ψ + factor·α, rad.
pub fn autopilot_yaw_rad(psi_rad: f64, alpha_rad: f64, factor: f64) -> f64 {
    psi_rad + factor * alpha_rad
}

/// ZYX Euler angles of a row-major rotation (body → NED).
fn euler_of(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let pitch = (-r[2][0]).clamp(-1.0, 1.0).asin();
    [r[2][1].atan2(r[2][2]), pitch, r[1][0].atan2(r[0][0])]
}

/// R · Rz(δ) for a row-major R.
fn times_rz(r: &[[f64; 3]; 3], delta_rad: f64) -> [[f64; 3]; 3] {
    let (s, c) = delta_rad.sin_cos();
    std::array::from_fn(|i| {
        [
            r[i][0] * c + r[i][1] * s,
            -r[i][0] * s + r[i][1] * c,
            r[i][2],
        ]
    })
}

/// Body rates (p, q, r) expressed in a frame rotated by δ about z: ω' = Rz(δ)ᵀ ω.
fn rates_in_rotated(w: [f64; 3], delta_rad: f64) -> [f64; 3] {
    let (s, c) = delta_rad.sin_cos();
    [c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]]
}

/// Configuration-frame attitude (ZYX Euler, rad) and body rates (rad/s) → the autopilot's,
/// with δ = factor·α: R_ap = R_cfg · Rz(δ).
pub fn to_autopilot(
    euler_rad: [f64; 3],
    rates_radps: [f64; 3],
    delta_rad: f64,
) -> ([f64; 3], [f64; 3]) {
    let r = times_rz(&rotation_ned_from_body(euler_rad), delta_rad);
    (euler_of(&r), rates_in_rotated(rates_radps, delta_rad))
}

/// The inverse of [`to_autopilot`]: R_cfg = R_ap · Rz(−δ).
pub fn from_autopilot(
    euler_rad: [f64; 3],
    rates_radps: [f64; 3],
    delta_rad: f64,
) -> ([f64; 3], [f64; 3]) {
    to_autopilot(euler_rad, rates_radps, -delta_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_attitude_only_shifts_the_yaw_by_delta() {
        // GIVEN a level vehicle at ψ 0.3 and δ 0.4 WHEN converted THEN yaw 0.7, roll/pitch 0.
        let (e, _) = to_autopilot([0.0, 0.0, 0.3], [0.0; 3], 0.4);
        assert!(e[0].abs() < 1e-12 && e[1].abs() < 1e-12 && (e[2] - 0.7).abs() < 1e-12);
    }

    #[test]
    fn round_trip_restores_a_tilted_attitude_and_rates() {
        let (e, w) = to_autopilot([0.1, -0.2, 1.0], [0.3, -0.1, 0.2], 0.6);
        let (e2, w2) = from_autopilot(e, w, 0.6);
        for (a, b) in [0.1, -0.2, 1.0].iter().zip(e2) {
            assert!((a - b).abs() < 1e-12);
        }
        for (a, b) in [0.3, -0.1, 0.2].iter().zip(w2) {
            assert!((a - b).abs() < 1e-12);
        }
        // A roll in the configuration frame is part roll, part pitch in the rotated frame.
        assert!(e[1].abs() > 0.1);
    }
}
