//! Footprint geometry of the morphing vehicle in the horizontal plane.

use super::params::VehicleParams;

/// Rotor centres in the body frame (x forward, y right), m, in the order u1..u4 of the input (docs/ARCHITECTURE.md §3):
/// u1 (+l c, +l s), u2 (−l c, −l s), u3 (+l c, −l s), u4 (−l c, +l s).
pub fn rotor_positions_body_m(prm: &VehicleParams, alpha_rad: f64) -> [[f64; 2]; 4] {
    let (s, c) = VehicleParams::arm_sc(alpha_rad);
    let l = prm.arm_length_m;
    [
        [l * c, l * s],
        [-l * c, -l * s],
        [l * c, -l * s],
        [-l * c, l * s],
    ]
}

/// Half-width along body y including the props: l s + r_prop, m.
pub fn half_width_m(prm: &VehicleParams, alpha_rad: f64) -> f64 {
    let (s, _) = VehicleParams::arm_sc(alpha_rad);
    prm.arm_length_m * s + prm.prop_radius_m
}

/// Total width across body y: 2 (l s + r_prop), m.
pub fn total_width_m(prm: &VehicleParams, alpha_rad: f64) -> f64 {
    2.0 * half_width_m(prm, alpha_rad)
}

/// Half-length along body x including the props: l c + r_prop, m.
pub fn half_length_m(prm: &VehicleParams, alpha_rad: f64) -> f64 {
    let (_, c) = VehicleParams::arm_sc(alpha_rad);
    prm.arm_length_m * c + prm.prop_radius_m
}

/// The vehicle's footprint in the world's horizontal plane (north, east), m: four prop discs
/// and the two arms (u1–u2 and u3–u4, each a straight bar through the centre).
#[derive(Debug, Clone, PartialEq)]
pub struct Footprint {
    /// Rotor centres u1 … u4, m.
    pub rotors_m: [[f64; 2]; 4],
    /// Radius of each prop disc, m.
    pub prop_radius_m: f64,
    /// The two arms, each its two ends, m.
    pub arms_m: [[[f64; 2]; 2]; 2],
}

impl Footprint {
    /// The footprint at position (north, east) and yaw ψ (0 = north, clockwise from above).
    pub fn at(prm: &VehicleParams, p_ne_m: [f64; 2], yaw_rad: f64, alpha_rad: f64) -> Self {
        let (sy, cy) = yaw_rad.sin_cos();
        let to_world = |b: [f64; 2]| {
            [
                p_ne_m[0] + cy * b[0] - sy * b[1],
                p_ne_m[1] + sy * b[0] + cy * b[1],
            ]
        };
        let r = rotor_positions_body_m(prm, alpha_rad).map(to_world);
        Self {
            rotors_m: r,
            prop_radius_m: prm.prop_radius_m,
            arms_m: [[r[0], r[1]], [r[2], r[3]]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn widths_at_the_table_angles() {
        let prm = VehicleParams::default();
        // α = 0: s = √2/2 → 2 (0.228 · 0.7071 + 0.08) = 0.4825 m
        assert!((total_width_m(&prm, 0.0) - 2.0 * (0.228 * 0.5f64.sqrt() + 0.08)).abs() < 1e-12);
        // α = π/2: s = 0 → the prop diameter 0.16 m
        assert!((total_width_m(&prm, FRAC_PI_2) - 0.16).abs() < 1e-12);
    }

    #[test]
    fn folded_rotors_lie_on_body_x() {
        let prm = VehicleParams::default();
        for r in rotor_positions_body_m(&prm, FRAC_PI_2) {
            assert!(r[1].abs() < 1e-12 && (r[0].abs() - 0.228).abs() < 1e-12);
        }
    }

    #[test]
    fn footprint_rotates_with_yaw() {
        let prm = VehicleParams::default();
        // Yaw +π/2 (nose east): folded rotors lie along east.
        let fp = Footprint::at(&prm, [1.0, 2.0], FRAC_PI_2, FRAC_PI_2);
        assert!(
            (fp.rotors_m[0][0] - 1.0).abs() < 1e-12 && (fp.rotors_m[0][1] - 2.228).abs() < 1e-12
        );
    }
}
