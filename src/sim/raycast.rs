//! Ray casting against the world's vertical prisms and the ground, in 3D NED (m).
//!
//! A ray o + t d (t ≥ 0, |d| = 1, so t is the range) first meets a prism either on a side
//! wall, at a height inside the prism's range, or on its bottom or top face, at a point
//! inside its cross-section. Taking the smallest such t over walls and faces is exact for
//! convex and non-convex cross-sections alike.

use super::geometry::box_corners;
use super::world::{Obstacle, Shape, World};
use crate::geom::{cross, dot, sub};

/// Hits closer than this are ignored, m (a ray starting on a surface does not hit it).
const T_MIN_M: f64 = 1e-9;

/// A ray in the NED world frame: origin (m) and unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts (north, east, down), m.
    pub origin_ned_m: [f64; 3],
    /// Its unit direction (north, east, down).
    pub dir_ned: [f64; 3],
}

impl Ray {
    fn at(&self, t: f64) -> [f64; 3] {
        let (o, d) = (self.origin_ned_m, self.dir_ned);
        [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]]
    }

    fn horizontal(&self) -> ([f64; 2], [f64; 2]) {
        let (o, d) = (self.origin_ned_m, self.dir_ned);
        ([o[0], o[1]], [d[0], d[1]])
    }
}

impl World {
    /// Range to the first surface the ray meets within `max_range_m` (obstacles and the
    /// ground plane at altitude 0), or `None`.
    pub fn ray_cast(&self, ray: &Ray, max_range_m: f64) -> Option<f64> {
        let ground = ground_hit(ray);
        self.obstacles
            .iter()
            .filter_map(|o| o.ray_hit(ray))
            .chain(ground)
            .filter(|&t| t <= max_range_m)
            .min_by(f64::total_cmp)
    }
}

/// The ground is NED z = 0; only a downward ray from above it meets it.
fn ground_hit(ray: &Ray) -> Option<f64> {
    let (oz, dz) = (ray.origin_ned_m[2], ray.dir_ned[2]);
    (oz < 0.0 && dz > 0.0).then(|| -oz / dz)
}

fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

impl Obstacle {
    /// NED z range of the prism, [top, bottom] as z = −altitude.
    fn z_range(&self) -> [f64; 2] {
        [-self.height_m[1], -self.height_m[0]]
    }

    fn z_inside(&self, z: f64) -> bool {
        let [lo, hi] = self.z_range();
        z >= lo && z <= hi
    }

    /// Range at which the ray first meets this prism, if it does.
    pub fn ray_hit(&self, ray: &Ray) -> Option<f64> {
        let wall = match &self.shape {
            Shape::Box {
                center_m,
                size_m,
                yaw_rad,
            } => self.polygon_wall_hit(ray, &box_corners(*center_m, *size_m, *yaw_rad)),
            Shape::Cylinder { center_m, radius_m } => {
                self.cylinder_wall_hit(ray, *center_m, *radius_m)
            }
            Shape::Polygon { vertices_m } => self.polygon_wall_hit(ray, vertices_m),
        };
        min_opt(wall, self.face_hit(ray))
    }

    fn polygon_wall_hit(&self, ray: &Ray, v: &[[f64; 2]]) -> Option<f64> {
        let (o, d) = ray.horizontal();
        let n = v.len();
        let mut best: Option<f64> = None;
        for i in 0..n {
            let (a, e) = (v[i], sub(v[(i + 1) % n], v[i]));
            let denom = cross(d, e);
            if denom.abs() < 1e-15 {
                continue; // parallel to the wall: grazing, no crossing
            }
            let ao = sub(a, o);
            let t = cross(ao, e) / denom;
            let s = cross(ao, d) / denom;
            if t > T_MIN_M && (0.0..=1.0).contains(&s) && self.z_inside(ray.at(t)[2]) {
                best = min_opt(best, Some(t));
            }
        }
        best
    }

    fn cylinder_wall_hit(&self, ray: &Ray, c: [f64; 2], r: f64) -> Option<f64> {
        let (o, d) = ray.horizontal();
        let oc = sub(o, c);
        let a = dot(d, d);
        if a < 1e-24 {
            return None; // vertical ray: only the faces can be hit
        }
        let b = dot(oc, d);
        let disc = b * b - a * (dot(oc, oc) - r * r);
        if disc < 0.0 {
            return None;
        }
        let q = disc.sqrt();
        [(-b - q) / a, (-b + q) / a]
            .into_iter()
            .find(|&t| t > T_MIN_M && self.z_inside(ray.at(t)[2]))
    }

    /// Bottom and top faces: where the ray crosses their height inside the cross-section.
    fn face_hit(&self, ray: &Ray) -> Option<f64> {
        let dz = ray.dir_ned[2];
        if dz.abs() < 1e-15 {
            return None;
        }
        self.z_range()
            .into_iter()
            .map(|z| (z - ray.origin_ned_m[2]) / dz)
            .filter(|&t| t > T_MIN_M)
            .filter(|&t| {
                let p = ray.at(t);
                self.signed_distance_m([p[0], p[1]]) <= 0.0
            })
            .min_by(f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn world(obstacles: &str) -> World {
        let text = format!(
            "name = \"t\"\nduration_s = 1.0\n[start]\nposition_m = [0.0, 0.0]\naltitude_m = 1.0\n\
             yaw_rad = 0.0\n[goal]\nposition_m = [1.0, 0.0]\naltitude_m = 1.0\ntolerance_m = 0.3\n\
             [reference]\nwaypoints_m = [[0.0, 0.0, 1.0]]\n{obstacles}"
        );
        World::from_toml_str(&text, Path::new("t.toml")).unwrap()
    }

    fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        Ray {
            origin_ned_m: o,
            dir_ned: [d[0] / n, d[1] / n, d[2] / n],
        }
    }

    const BOX: &str =
        "[[obstacles]]\nshape = \"box\"\ncenter_m = [2.0, 0.0]\nsize_m = [1.0, 1.0]\n\
                       height_m = [0.0, 2.0]\n";

    #[test]
    fn level_ray_hits_the_near_wall() {
        // Box spans north 1.5..2.5: from the origin at 1 m altitude the wall is 1.5 m ahead.
        let w = world(BOX);
        let t = w.ray_cast(&ray([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]), 12.0);
        assert!((t.unwrap() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn ray_over_the_top_misses_and_tilted_down_hits_the_top_face() {
        let w = world(BOX);
        assert_eq!(
            w.ray_cast(&ray([0.0, 0.0, -3.0], [1.0, 0.0, 0.0]), 12.0),
            None
        );
        // From 3 m altitude, 45° down: meets z = −2 (the top) after 1 m of drop, at north 1.0
        // (outside), then the wall plane north 1.5 at altitude 1.5: the wall, range 1.5·√2.
        let t = w
            .ray_cast(&ray([0.0, 0.0, -3.0], [1.0, 0.0, 1.0]), 12.0)
            .unwrap();
        assert!((t - 1.5 * 2f64.sqrt()).abs() < 1e-12, "{t}");
        // From 2.5 m altitude at north 1.6 looking straight down: the top face, 0.5 m.
        let t = w
            .ray_cast(&ray([1.6, 0.0, -2.5], [0.0, 0.0, 1.0]), 12.0)
            .unwrap();
        assert!((t - 0.5).abs() < 1e-12, "{t}");
    }

    #[test]
    fn downward_ray_in_the_open_hits_the_ground() {
        let w = world("");
        let t = w
            .ray_cast(&ray([0.0, 0.0, -1.0], [1.0, 0.0, 1.0]), 12.0)
            .unwrap();
        assert!((t - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(
            w.ray_cast(&ray([0.0, 0.0, -1.0], [1.0, 0.0, -0.1]), 12.0),
            None
        );
    }

    #[test]
    fn cylinder_and_concave_polygon() {
        let w = world(
            "[[obstacles]]\nshape = \"cylinder\"\ncenter_m = [3.0, 0.0]\nradius_m = 0.5\n\
             height_m = [0.0, 2.0]\n[[obstacles]]\nshape = \"polygon\"\n\
             vertices_m = [[0.0, 2.0], [2.0, 2.0], [2.0, 4.0], [1.0, 3.0], [0.0, 4.0]]\n\
             height_m = [0.0, 2.0]\n",
        );
        let t = w
            .ray_cast(&ray([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]), 12.0)
            .unwrap();
        assert!((t - 2.5).abs() < 1e-12);
        // Into the notch of the "M": east along north 1.0 meets the notch vertex edge at 3.0.
        let t = w
            .ray_cast(&ray([1.0, 5.0, -1.0], [0.0, -1.0, 0.0]), 12.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-12, "{t}");
    }
}
