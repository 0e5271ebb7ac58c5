//! A simulated 2D LiDAR: one ray per beam from the sensor origin, in the sensor's scan
//! plane, which follows the vehicle's full attitude (a tilted vehicle's beam meets an
//! obstacle at another height, or passes over it, or meets the ground).

use super::raycast::Ray;
use super::rng::Rng;
use super::world::World;
use crate::config::{LidarConfig, SimConfig};
use crate::perception::{sensor_to_body_bearing_rad, BodyToWorld, Scan, ScanPose};

/// The ray caster with its sensor settings and its own seeded noise source.
#[derive(Debug, Clone)]
pub struct LidarSim {
    lidar: LidarConfig,
    noise_std_m: f64,
    dropout_prob: f64,
    rng: Rng,
    /// Body bearings of the beams, rad, in firing order (computed once).
    bearings_rad: Vec<f64>,
}

impl LidarSim {
    /// Beam k fires at sensor bearing k · 2π / beams_per_turn (clockwise from the sensor's
    /// zero), turned into a body bearing by the mount yaw and flip of `[lidar]`.
    pub fn new(lidar: &LidarConfig, sim: &SimConfig) -> Self {
        let n = lidar.beams_per_turn.max(1);
        let bearings_rad = (0..n)
            .map(|k| {
                let sensor = std::f64::consts::TAU * k as f64 / n as f64;
                sensor_to_body_bearing_rad(sensor, lidar)
            })
            .collect();
        Self {
            lidar: lidar.clone(),
            noise_std_m: sim.lidar_noise_std_m,
            dropout_prob: sim.lidar_dropout_prob,
            rng: Rng::new(sim.seed),
            bearings_rad,
        }
    }

    /// Time between revolutions, s (1 / rate_hz).
    pub fn period_s(&self) -> f64 {
        1.0 / self.lidar.rate_hz
    }

    /// One revolution taken at once from the vehicle pose (body origin `p_ned_m`, m; ZYX
    /// Euler angles [roll, pitch, yaw], rad) at time `stamp_s`. Invalid returns follow the
    /// RPLIDAR's habit: 0 for a dropout or a return closer than `range_min_m`, +∞ when
    /// nothing lies within `range_max_m`. Noise is added to the true range before the
    /// limits are applied. The scan ignores the motion during the revolution.
    pub fn scan(
        &mut self,
        world: &World,
        p_ned_m: [f64; 3],
        euler_rad: [f64; 3],
        stamp_s: f64,
    ) -> Scan {
        let mut scan = Scan {
            stamp_s,
            angles_rad: self.bearings_rad.clone(),
            ranges_m: Vec::with_capacity(self.bearings_rad.len()),
            quality: None,
        };
        let tf = BodyToWorld::new(&ScanPose { p_ned_m, euler_rad }, self.lidar.mount_offset_m);
        for k in 0..self.bearings_rad.len() {
            let ray = Ray {
                origin_ned_m: tf.origin_ned_m(),
                dir_ned: tf.beam_dir_ned(self.bearings_rad[k]),
            };
            let truth = world.ray_cast(&ray, self.lidar.range_max_m + 6.0 * self.noise_std_m);
            let r = self.measure(truth);
            scan.ranges_m.push(r);
        }
        scan
    }

    /// Noise, dropout and range limits applied to a true range.
    fn measure(&mut self, truth_m: Option<f64>) -> f64 {
        // Draw both variates for every beam so the stream does not depend on the world.
        let noise = self.rng.normal() * self.noise_std_m;
        let dropped = self.rng.chance(self.dropout_prob);
        match truth_m {
            _ if dropped => 0.0,
            None => f64::INFINITY,
            Some(t) => {
                let r = t + noise;
                if r > self.lidar.range_max_m {
                    f64::INFINITY
                } else if r < self.lidar.range_min_m {
                    0.0
                } else {
                    r
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn wall_world() -> World {
        // A wall 2 m north of the origin, 0..1.5 m high, 20 m wide.
        let text = "name = \"w\"\nduration_s = 1.0\n[start]\nposition_m = [0.0, 0.0]\n\
                    altitude_m = 1.0\nyaw_rad = 0.0\n[goal]\nposition_m = [1.0, 0.0]\n\
                    altitude_m = 1.0\ntolerance_m = 0.3\n[reference]\n\
                    waypoints_m = [[0.0, 0.0, 1.0]]\n[[obstacles]]\nshape = \"box\"\n\
                    center_m = [2.05, 0.0]\nsize_m = [0.1, 20.0]\nheight_m = [0.0, 1.5]\n";
        World::from_toml_str(text, Path::new("w.toml")).unwrap()
    }

    fn quiet() -> SimConfig {
        SimConfig {
            lidar_noise_std_m: 0.0,
            lidar_dropout_prob: 0.0,
            ..SimConfig::default()
        }
    }

    #[test]
    fn level_forward_beam_reads_the_wall_distance() {
        let lidar = LidarConfig {
            mount_offset_m: [0.0; 3],
            ..LidarConfig::default()
        };
        let mut sim = LidarSim::new(&lidar, &quiet());
        let s = sim.scan(&wall_world(), [0.0, 0.0, -1.0], [0.0; 3], 0.5);
        assert_eq!(s.ranges_m.len(), 502);
        assert_eq!(s.stamp_s, 0.5);
        assert!((s.ranges_m[0] - 2.0).abs() < 1e-12);
        // Beam 251 points backwards: nothing there.
        assert_eq!(s.ranges_m[251], f64::INFINITY);
    }

    #[test]
    fn pitched_vehicle_sees_over_a_low_wall() {
        // GIVEN the sensor 1.33 m up WHEN the nose pitches up 0.2 rad
        // THEN the forward beam rises 2 tan(0.2) = 0.41 m by the wall: 1.74 m > 1.5 m top.
        let lidar = LidarConfig {
            mount_offset_m: [0.0; 3],
            ..LidarConfig::default()
        };
        let mut sim = LidarSim::new(&lidar, &quiet());
        let w = wall_world();
        let level = sim.scan(&w, [0.0, 0.0, -1.33], [0.0; 3], 0.0);
        let up = sim.scan(&w, [0.0, 0.0, -1.33], [0.0, 0.2, 0.0], 0.0);
        assert!((level.ranges_m[0] - 2.0).abs() < 1e-9);
        assert_eq!(up.ranges_m[0], f64::INFINITY);
        // Pitched down 0.2 rad: the beam still meets the wall, farther along the slant.
        let down = sim.scan(&w, [0.0, 0.0, -1.33], [0.0, -0.2, 0.0], 0.0);
        assert!((down.ranges_m[0] - 2.0 / 0.2f64.cos()).abs() < 1e-9);
    }

    #[test]
    fn noise_and_dropouts_follow_the_seed() {
        let sim_cfg = SimConfig {
            lidar_noise_std_m: 0.01,
            lidar_dropout_prob: 0.5,
            ..SimConfig::default()
        };
        let w = wall_world();
        let a = LidarSim::new(&LidarConfig::default(), &sim_cfg).scan(
            &w,
            [0.0, 0.0, -1.0],
            [0.0; 3],
            0.0,
        );
        let b = LidarSim::new(&LidarConfig::default(), &sim_cfg).scan(
            &w,
            [0.0, 0.0, -1.0],
            [0.0; 3],
            0.0,
        );
        assert_eq!(a, b);
        let dropped = a.ranges_m.iter().filter(|r| **r == 0.0).count();
        // Binomial(502, 0.5): mean 251, sd 11.
        assert!((200..300).contains(&dropped), "{dropped}");
    }

    #[test]
    fn mount_yaw_and_flip_give_body_bearings() {
        // GIVEN the sensor's zero 90° clockwise from the nose, mounted upside down
        // THEN beam k has body bearing π/2 − k·2π/n, and the beam at body bearing 0
        // (k = n/4) still reads the wall 2 m ahead.
        let lidar = LidarConfig {
            beams_per_turn: 400,
            mount_yaw_deg: 90.0,
            flip: true,
            mount_offset_m: [0.0; 3],
            ..LidarConfig::default()
        };
        let s =
            LidarSim::new(&lidar, &quiet()).scan(&wall_world(), [0.0, 0.0, -1.0], [0.0; 3], 0.0);
        assert!((s.angles_rad[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(
            (s.angles_rad[1] - (std::f64::consts::FRAC_PI_2 - std::f64::consts::TAU / 400.0)).abs()
                < 1e-12
        );
        assert!(s.angles_rad[100].abs() < 1e-12);
        assert!((s.ranges_m[100] - 2.0).abs() < 1e-12);
    }
}
