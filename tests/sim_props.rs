//! Property tests of the world geometry and the ray caster.

mod common;

use common::*;
use morphoplan::sim::{Obstacle, Ray, Shape};
use proptest::prelude::*;

fn prism(shape: Shape) -> Obstacle {
    Obstacle {
        shape,
        height_m: [0.0, 2.5],
        known: true,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn box_distance_equals_the_distance_to_its_outline_polygon(
        c in prop::array::uniform2(-3.0..3.0f64), size in prop::array::uniform2(0.05..3.0f64),
        yaw in -4.0..4.0f64, p in prop::array::uniform2(-5.0..5.0f64),
    ) {
        let b = prism(Shape::Box { center_m: c, size_m: size, yaw_rad: yaw });
        let poly = prism(Shape::Polygon { vertices_m: b.outline() });
        let (d1, d2) = (b.signed_distance_m(p), poly.signed_distance_m(p));
        prop_assert!((d1 - d2).abs() < 1e-9, "{d1} vs {d2}");
    }

    #[test]
    fn segment_distance_is_at_most_the_endpoint_distances(
        a in prop::array::uniform2(-4.0..4.0f64), b in prop::array::uniform2(-4.0..4.0f64),
        r in 0.1..1.0f64, yaw in -4.0..4.0f64,
    ) {
        for o in [
            prism(Shape::Cylinder { center_m: [0.3, -0.2], radius_m: r }),
            prism(Shape::Box { center_m: [0.3, -0.2], size_m: [r, 2.0 * r], yaw_rad: yaw }),
        ] {
            let d = o.segment_distance_m(a, b);
            prop_assert!(d <= o.signed_distance_m(a).max(0.0) + 1e-12);
            prop_assert!(d <= o.signed_distance_m(b).max(0.0) + 1e-12);
            // The midpoint is never closer than the segment.
            let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            prop_assert!(d <= o.signed_distance_m(m).max(0.0) + 1e-12);
        }
    }

    #[test]
    fn level_rays_end_on_an_obstacle_boundary(
        n in -1.0..1.0f64, e in -1.0..1.0f64, heading in -4.0..4.0f64,
    ) {
        let w = world(&[
            boxed([2.0, 0.5], [0.5, 1.5], 0.4),
            cylinder([-1.5, -1.0], 0.4),
            "[[obstacles]]\nshape = \"polygon\"\nvertices_m = [[0.0, 2.0], [2.0, 2.0], [2.0, 4.0], [1.0, 3.0], [0.0, 4.0]]\nheight_m = [0.0, 3.0]\n".to_string(),
        ].concat());
        prop_assume!(w.distance_to_obstacles([n, e], 1.2) > 0.0);
        let ray = Ray { origin_ned_m: [n, e, -1.2], dir_ned: [heading.cos(), heading.sin(), 0.0] };
        if let Some(t) = w.ray_cast(&ray, 20.0) {
            let p = [n + t * heading.cos(), e + t * heading.sin()];
            prop_assert!(w.distance_to_obstacles(p, 1.2).abs() < 1e-9);
            // Nothing lies between the origin and the hit.
            for k in 1..20 {
                let s = t * k as f64 / 20.0;
                prop_assert!(w.distance_to_obstacles([n + s * heading.cos(), e + s * heading.sin()], 1.2) > -1e-9);
            }
        }
    }
}
