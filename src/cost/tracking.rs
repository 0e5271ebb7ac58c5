//! Tracking and control weights (paper Eq. 9 and 10, the per-stage rotation of Eq. 15;
//! Table II).

use crate::config::CostConfig;

/// The least-squares weights of one stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingWeights {
    /// w_v, along the reference path.
    pub longitudinal: f64,
    /// w_h, across it.
    pub lateral: f64,
    /// On altitude error.
    pub altitude: f64,
    /// On yaw error.
    pub yaw: f64,
    /// On joint-angle error.
    pub joint: f64,
    /// Per rotor, on u_i − u_hover.
    pub thrust: f64,
    /// On joint torque u_α.
    pub joint_torque: f64,
    /// Lateral weighs like longitudinal where the reference sits on the final waypoint.
    pub goal_full_position_weight: bool,
    /// Both horizontal weights there.
    pub goal_position: f64,
}

impl From<&CostConfig> for TrackingWeights {
    fn from(c: &CostConfig) -> Self {
        Self {
            longitudinal: c.weight_longitudinal,
            lateral: c.weight_lateral,
            altitude: c.weight_altitude,
            yaw: c.weight_yaw,
            joint: c.weight_joint,
            thrust: c.weight_thrust,
            joint_torque: c.weight_joint_torque,
            goal_full_position_weight: c.goal_full_position_weight,
            goal_position: c.weight_goal_position,
        }
    }
}

impl TrackingWeights {
    /// W^{px,py} in (north, east) for a reference path heading `path_dir_rad` (0 = north,
    /// clockwise): w_v along (cos ψ, sin ψ), w_h across it,
    /// [[w_v c² + w_h s², (w_v − w_h) s c], [(w_v − w_h) s c, w_v s² + w_h c²]].
    /// At the goal (reference on the final waypoint) both weigh `goal_position` when
    /// configured.
    pub fn horizontal(&self, path_dir_rad: f64, at_goal: bool) -> [[f64; 2]; 2] {
        let (wv, wh) = if at_goal && self.goal_full_position_weight {
            (self.goal_position, self.goal_position)
        } else {
            (self.longitudinal, self.lateral)
        };
        let (s, c) = path_dir_rad.sin_cos();
        let off = (wv - wh) * s * c;
        [
            [wv * c * c + wh * s * s, off],
            [off, wv * s * s + wh * c * c],
        ]
    }

    /// Diagonal of W_u on [u1..u4, u_α].
    pub fn control(&self) -> [f64; 5] {
        let t = self.thrust;
        [t, t, t, t, self.joint_torque]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_north_weighs_north_longitudinally() {
        let w = TrackingWeights::from(&CostConfig::default());
        let h = w.horizontal(0.0, false);
        assert_eq!(h, [[0.53, 0.0], [0.0, 0.026]]);
    }

    #[test]
    fn rotated_weights_are_longitudinal_along_the_path() {
        // GIVEN a path heading north-east THEN dᵀ W d = w_v and nᵀ W n = w_h
        let w = TrackingWeights::from(&CostConfig::default());
        let psi = std::f64::consts::FRAC_PI_4;
        let h = w.horizontal(psi, false);
        let q = |v: [f64; 2]| {
            v[0] * (h[0][0] * v[0] + h[0][1] * v[1]) + v[1] * (h[1][0] * v[0] + h[1][1] * v[1])
        };
        let (s, c) = psi.sin_cos();
        assert!((q([c, s]) - 0.53).abs() < 1e-12);
        assert!((q([-s, c]) - 0.026).abs() < 1e-12);
    }

    #[test]
    fn the_control_weights_are_the_thrust_weight_per_rotor_then_the_joint_torque_weight() {
        // GIVEN weights unlike each other and unlike any default
        let w = TrackingWeights {
            thrust: 0.3,
            joint_torque: 7e-3,
            ..TrackingWeights::from(&CostConfig::default())
        };
        assert_eq!(w.control(), [0.3, 0.3, 0.3, 0.3, 7e-3]);
        // AND the defaults are read from the configuration (Table II's 0.9 and 9.5e-5)
        let d = CostConfig::default();
        let w = TrackingWeights::from(&d);
        assert_eq!(
            w.control(),
            [
                d.weight_thrust,
                d.weight_thrust,
                d.weight_thrust,
                d.weight_thrust,
                d.weight_joint_torque
            ]
        );
        assert_eq!((d.weight_thrust, d.weight_joint_torque), (0.9, 9.5e-5));
    }

    #[test]
    fn goal_nodes_weigh_both_directions_with_the_goal_weight() {
        // GIVEN the defaults (goal weight 2.0) THEN at the goal W = 2 I whatever the heading
        let w = TrackingWeights::from(&CostConfig::default());
        let h = w.horizontal(1.0, true);
        assert!(
            (h[0][0] - 2.0).abs() < 1e-12 && h[0][1].abs() < 1e-12 && (h[1][1] - 2.0).abs() < 1e-12,
            "{h:?}"
        );
        // AND switched off, the goal nodes weigh like any other
        let plain = TrackingWeights {
            goal_full_position_weight: false,
            ..w
        };
        assert_eq!(plain.horizontal(1.0, true), plain.horizontal(1.0, false));
    }
}
