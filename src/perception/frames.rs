//! Frames for the scan: sensor bearing → body bearing (mount yaw, flip) and body → world
//! (vehicle pose, mount offset). World NED, body FRD (docs/ARCHITECTURE.md §3).

use crate::config::LidarConfig;

/// Vehicle pose at scan time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScanPose {
    /// Body origin in the NED world frame, m.
    pub p_ned_m: [f64; 3],
    /// ZYX Euler angles [roll φ, pitch θ, yaw ψ], rad (R = Rz(ψ) Ry(θ) Rx(φ)).
    pub euler_rad: [f64; 3],
}

impl ScanPose {
    /// A level pose on the ground plane (NED z = 0) at (north, east) m with yaw ψ, rad.
    pub fn planar(north_m: f64, east_m: f64, yaw_rad: f64) -> Self {
        Self {
            p_ned_m: [north_m, east_m, 0.0],
            euler_rad: [0.0, 0.0, yaw_rad],
        }
    }
}

/// The body → NED rotation R = Rz(ψ) Ry(θ) Rx(φ), row-major.
pub fn rotation_ned_from_body(euler_rad: [f64; 3]) -> [[f64; 3]; 3] {
    let (sf, cf) = euler_rad[0].sin_cos();
    let (st, ct) = euler_rad[1].sin_cos();
    let (sp, cp) = euler_rad[2].sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// R v for a row-major 3×3 R.
pub fn rotate(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// Unit beam direction in the body frame for a body bearing β (clockwise from the nose seen
/// from above, i.e. from +x towards +y in FRD): (cos β, sin β, 0).
pub fn beam_dir_body(bearing_rad: f64) -> [f64; 3] {
    let (s, c) = bearing_rad.sin_cos();
    [c, s, 0.0]
}

/// Body bearing of a sensor bearing, rad: the sensor's zero lies `mount_yaw_deg` clockwise
/// from the nose; a flipped (upside-down) sensor turns the other way.
pub fn sensor_to_body_bearing_rad(sensor_rad: f64, lidar: &LidarConfig) -> f64 {
    let sign = if lidar.flip { -1.0 } else { 1.0 };
    lidar.mount_yaw_deg.to_radians() + sign * sensor_rad
}

/// The body → world transform of one scan, precomputed once per scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyToWorld {
    r: [[f64; 3]; 3],
    /// Sensor origin in the world frame, m.
    origin_ned_m: [f64; 3],
}

impl BodyToWorld {
    /// For a vehicle at `pose` with the sensor at `mount_offset_m` (body FRD, m).
    pub fn new(pose: &ScanPose, mount_offset_m: [f64; 3]) -> Self {
        let r = rotation_ned_from_body(pose.euler_rad);
        let off = rotate(&r, mount_offset_m);
        let p = pose.p_ned_m;
        Self {
            r,
            origin_ned_m: [p[0] + off[0], p[1] + off[1], p[2] + off[2]],
        }
    }

    /// The sensor origin in NED, m.
    pub fn origin_ned_m(&self) -> [f64; 3] {
        self.origin_ned_m
    }

    /// The world direction of the beam at body bearing `bearing_rad` (unit, NED).
    pub fn beam_dir_ned(&self, bearing_rad: f64) -> [f64; 3] {
        rotate(&self.r, beam_dir_body(bearing_rad))
    }

    /// The horizontal (north, east) position, m, of a return at `range_m` along the beam at
    /// body bearing `bearing_rad`. Obstacles are vertical prisms, so projecting a tilted
    /// beam's 3D hit point onto the ground plane keeps it on the obstacle's outline.
    pub fn point_ne_m(&self, bearing_rad: f64, range_m: f64) -> [f64; 2] {
        let d = self.beam_dir_ned(bearing_rad);
        [
            self.origin_ned_m[0] + range_m * d[0],
            self.origin_ned_m[1] + range_m * d[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn nose_east_bearing_right_points_south() {
        // GIVEN yaw +π/2 (nose east) WHEN the beam points 90° clockwise (body right)
        // THEN it points south in the world.
        let t = BodyToWorld::new(&ScanPose::planar(1.0, 2.0, FRAC_PI_2), [0.0; 3]);
        let p = t.point_ne_m(FRAC_PI_2, 1.0);
        assert!(
            (p[0] - 0.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12,
            "{p:?}"
        );
    }

    #[test]
    fn mount_offset_rotates_with_the_body() {
        // 0.1 m forward on a vehicle facing east puts the sensor 0.1 m east.
        let t = BodyToWorld::new(&ScanPose::planar(0.0, 0.0, FRAC_PI_2), [0.1, 0.0, -0.13]);
        let o = t.origin_ned_m();
        assert!(o[0].abs() < 1e-12 && (o[1] - 0.1).abs() < 1e-12 && (o[2] + 0.13).abs() < 1e-12);
    }

    #[test]
    fn pitch_up_tilts_the_forward_beam_up() {
        // Pitch +0.1 rad (nose up): the forward beam gains −z (up) of sin 0.1.
        let t = BodyToWorld::new(
            &ScanPose {
                p_ned_m: [0.0; 3],
                euler_rad: [0.0, 0.1, 0.0],
            },
            [0.0; 3],
        );
        let d = t.beam_dir_ned(0.0);
        assert!((d[2] + 0.1f64.sin()).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn flip_mirrors_and_mount_yaw_shifts_bearings() {
        let mut l = LidarConfig {
            mount_yaw_deg: 90.0,
            ..LidarConfig::default()
        };
        assert!((sensor_to_body_bearing_rad(0.5, &l) - (FRAC_PI_2 + 0.5)).abs() < 1e-12);
        l.flip = true;
        assert!((sensor_to_body_bearing_rad(0.5, &l) - (FRAC_PI_2 - 0.5)).abs() < 1e-12);
    }
}
