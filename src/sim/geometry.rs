//! Planar geometry of the obstacles' horizontal cross-sections, world (north, east) m:
//! outlines, signed distances and segment distances for the footprint collision check.

use super::world::{Obstacle, Shape};
use crate::geom::{cross, dot, norm, sub};
pub use crate::geom::{point_segment_distance, segment_segment_distance, segments_intersect};

/// Sides of the polygon that stands for a cylinder in [`Obstacle::outline_at`]. Distances
/// use the exact circle; only the outline is approximated (max error r (1 − cos(π/128)),
/// 0.15 mm at r = 0.5 m).
pub const CYLINDER_OUTLINE_SIDES: usize = 128;

/// Shoelace area, m²: positive counter-clockwise in (north, east) axes.
pub fn polygon_signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    0.5 * (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum::<f64>()
}

/// No two non-adjacent edges share a point and no two adjacent edges overlap.
pub fn polygon_is_simple(v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let edge = |i: usize| (v[i], v[(i + 1) % n]);
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let ((a, b), (c, d)) = (edge(i), edge(j));
            if adjacent {
                // Adjacent edges share one vertex; they must not fold back onto each other.
                let (shared, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (u, w) = (sub(p, shared), sub(q, shared));
                if cross(u, w) == 0.0 && dot(u, w) > 0.0 {
                    return false;
                }
            } else if segments_intersect(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

/// Even–odd point-in-polygon test (boundary points may fall either way).
pub fn point_in_polygon(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// The four corners of a yawed box, counter-clockwise in (north, east) axes.
pub fn box_corners(center_m: [f64; 2], size_m: [f64; 2], yaw_rad: f64) -> [[f64; 2]; 4] {
    let (s, c) = yaw_rad.sin_cos();
    let (hx, hy) = (0.5 * size_m[0], 0.5 * size_m[1]);
    // Body (x, y) → world: north = c x − s y, east = s x + c y (NED yaw).
    let w = |x: f64, y: f64| [center_m[0] + c * x - s * y, center_m[1] + s * x + c * y];
    [w(hx, -hy), w(hx, hy), w(-hx, hy), w(-hx, -hy)]
}

fn polygon_signed_distance(p: [f64; 2], v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let d = (0..n)
        .map(|i| point_segment_distance(p, v[i], v[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min);
    if point_in_polygon(p, v) {
        -d
    } else {
        d
    }
}

fn polygon_segment_distance(a: [f64; 2], b: [f64; 2], v: &[[f64; 2]]) -> f64 {
    let inner = polygon_signed_distance(a, v).min(polygon_signed_distance(b, v));
    if inner <= 0.0 {
        return inner;
    }
    let n = v.len();
    (0..n)
        .map(|i| segment_segment_distance(a, b, v[i], v[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

impl Obstacle {
    /// The horizontal outline at `altitude_m`, or `None` when the prism does not span it.
    /// Vertices in (north, east) m, each once; a cylinder becomes a regular polygon of
    /// [`CYLINDER_OUTLINE_SIDES`] sides inscribed in its circle.
    pub fn outline_at(&self, altitude_m: f64) -> Option<Vec<[f64; 2]>> {
        self.spans_altitude(altitude_m).then(|| self.outline())
    }

    /// The cross-section's outline regardless of altitude (see [`Obstacle::outline_at`]).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        match &self.shape {
            Shape::Box {
                center_m,
                size_m,
                yaw_rad,
            } => box_corners(*center_m, *size_m, *yaw_rad).to_vec(),
            Shape::Cylinder { center_m, radius_m } => (0..CYLINDER_OUTLINE_SIDES)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / CYLINDER_OUTLINE_SIDES as f64;
                    [
                        center_m[0] + radius_m * a.cos(),
                        center_m[1] + radius_m * a.sin(),
                    ]
                })
                .collect(),
            Shape::Polygon { vertices_m } => vertices_m.clone(),
        }
    }

    /// Signed distance from `p_ne_m` to the cross-section's boundary, m: > 0 outside,
    /// ≤ 0 inside. Ignores the height range. Exact for all three shapes.
    pub fn signed_distance_m(&self, p_ne_m: [f64; 2]) -> f64 {
        match &self.shape {
            Shape::Box {
                center_m,
                size_m,
                yaw_rad,
            } => {
                // Into the box's own axes, then the standard box distance.
                let (s, c) = yaw_rad.sin_cos();
                let d = sub(p_ne_m, *center_m);
                let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
                let q = [
                    local[0].abs() - 0.5 * size_m[0],
                    local[1].abs() - 0.5 * size_m[1],
                ];
                let outside = norm([q[0].max(0.0), q[1].max(0.0)]);
                outside + q[0].max(q[1]).min(0.0)
            }
            Shape::Cylinder { center_m, radius_m } => norm(sub(p_ne_m, *center_m)) - radius_m,
            Shape::Polygon { vertices_m } => polygon_signed_distance(p_ne_m, vertices_m),
        }
    }

    /// Distance from the horizontal segment a–b to the cross-section, m: > 0 clear; 0 when
    /// the segment crosses the boundary; < 0 (the deeper endpoint's signed distance) when
    /// an endpoint lies inside. Ignores the height range.
    pub fn segment_distance_m(&self, a_ne_m: [f64; 2], b_ne_m: [f64; 2]) -> f64 {
        match &self.shape {
            Shape::Box {
                center_m,
                size_m,
                yaw_rad,
            } => {
                polygon_segment_distance(a_ne_m, b_ne_m, &box_corners(*center_m, *size_m, *yaw_rad))
            }
            Shape::Cylinder { center_m, radius_m } => {
                let inner = self
                    .signed_distance_m(a_ne_m)
                    .min(self.signed_distance_m(b_ne_m));
                if inner <= 0.0 {
                    inner
                } else {
                    (point_segment_distance(*center_m, a_ne_m, b_ne_m) - radius_m).max(0.0)
                }
            }
            Shape::Polygon { vertices_m } => polygon_segment_distance(a_ne_m, b_ne_m, vertices_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacle(shape: Shape) -> Obstacle {
        Obstacle {
            shape,
            height_m: [0.0, 2.0],
            known: true,
        }
    }

    #[test]
    fn yawed_box_distance_outside_and_inside() {
        // A 2 × 1 box yawed 90°: its long side runs east, so it spans east ±1, north ±0.5.
        let b = obstacle(Shape::Box {
            center_m: [0.0, 0.0],
            size_m: [2.0, 1.0],
            yaw_rad: std::f64::consts::FRAC_PI_2,
        });
        assert!((b.signed_distance_m([0.0, 3.0]) - 2.0).abs() < 1e-12);
        assert!((b.signed_distance_m([2.0, 0.0]) - 1.5).abs() < 1e-12);
        assert!((b.signed_distance_m([0.0, 0.0]) + 0.5).abs() < 1e-12);
        // Corner (0.5, 1) to (1.5, 2): √2.
        assert!((b.signed_distance_m([1.5, 2.0]) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn concave_polygon_distance_sees_the_notch() {
        // A "U" open to the north: the notch point (1.5, 1.5) is outside, 0.5 m from walls.
        let p = obstacle(Shape::Polygon {
            vertices_m: vec![
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 2.0],
                [2.0, 2.0],
                [2.0, 3.0],
                [0.0, 3.0],
            ],
        });
        assert!((p.signed_distance_m([1.5, 1.5]) - 0.5).abs() < 1e-12);
        assert!((p.signed_distance_m([0.5, 1.5]) + 0.5).abs() < 1e-12);
        assert_eq!(p.outline().len(), 8);
    }

    #[test]
    fn segment_distances_for_the_footprint_check() {
        let c = obstacle(Shape::Cylinder {
            center_m: [0.0, 0.0],
            radius_m: 1.0,
        });
        // Passing 2 m from the centre: 1 m clear; crossing: 0; an endpoint inside: negative.
        assert!((c.segment_distance_m([-5.0, 2.0], [5.0, 2.0]) - 1.0).abs() < 1e-12);
        assert_eq!(c.segment_distance_m([-5.0, 0.0], [5.0, 0.0]), 0.0);
        assert!((c.segment_distance_m([0.5, 0.0], [5.0, 0.0]) + 0.5).abs() < 1e-12);
        let b = obstacle(Shape::Box {
            center_m: [0.0, 0.0],
            size_m: [1.0, 1.0],
            yaw_rad: 0.0,
        });
        assert!((b.segment_distance_m([1.0, -3.0], [1.0, 3.0]) - 0.5).abs() < 1e-12);
        assert_eq!(b.segment_distance_m([-3.0, 0.0], [3.0, 0.0]), 0.0);
    }

    #[test]
    fn cylinder_outline_is_inscribed_and_fine() {
        let c = obstacle(Shape::Cylinder {
            center_m: [1.0, 2.0],
            radius_m: 0.5,
        });
        let o = c.outline_at(1.0).unwrap();
        assert_eq!(o.len(), CYLINDER_OUTLINE_SIDES);
        assert!(o.iter().all(|p| c.signed_distance_m(*p).abs() < 1e-12));
        assert!(c.outline_at(2.5).is_none());
    }
}
