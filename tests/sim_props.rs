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
        let marched = sphere_trace(&w, [n, e], heading, 20.0);
        match w.ray_cast(&ray, 20.0) {
            Some(t) => {
                let p = [n + t * heading.cos(), e + t * heading.sin()];
                prop_assert!(w.distance_to_obstacles(p, 1.2).abs() < 1e-9);
                // Nothing lies between the origin and the hit.
                for k in 1..20 {
                    let s = t * k as f64 / 20.0;
                    prop_assert!(w.distance_to_obstacles([n + s * heading.cos(), e + s * heading.sin()], 1.2) > -1e-9);
                }
                let agree = marched.is_some_and(|m| (m - t).abs() < 1e-6);
                prop_assert!(agree, "cast {t}, marched {marched:?}");
            }
            // A miss must be one: marching along the ray finds nothing either.
            None => prop_assert!(marched.is_none(), "no hit cast, marched to {marched:?}"),
        }
    }
}

/// The first hit of a level ray at 1.2 m by sphere tracing (step by the distance to the
/// nearest obstacle, which never oversteps a boundary), independent of the ray caster.
fn sphere_trace(w: &morphoplan::sim::World, o: [f64; 2], heading: f64, max_m: f64) -> Option<f64> {
    let mut t = 0.0;
    for _ in 0..100_000 {
        let d = w.distance_to_obstacles([o[0] + t * heading.cos(), o[1] + t * heading.sin()], 1.2);
        if d < 1e-10 {
            return Some(t);
        }
        t += d;
        if t > max_m {
            return None;
        }
    }
    panic!("sphere tracing did not settle at {o:?} heading {heading}");
}

#[test]
fn rays_towards_each_obstacle_hit_it_and_rays_away_miss() {
    // From the origin, a cylinder of radius 0.4 centred at (−1.5, −1.0) is hit along its
    // bearing at hypot(1.5, 1.0) − 0.4; in this one-cylinder world the opposite ray misses.
    let w = world(&cylinder([-1.5, -1.0], 0.4));
    let towards = (-1.0f64).atan2(-1.5);
    let ray = |h: f64| Ray {
        origin_ned_m: [0.0, 0.0, -1.2],
        dir_ned: [h.cos(), h.sin(), 0.0],
    };
    let t = w
        .ray_cast(&ray(towards), 20.0)
        .expect("the ray towards the cylinder hits it");
    assert!((t - (1.5f64.hypot(1.0) - 0.4)).abs() < 1e-9, "{t}");
    assert_eq!(w.ray_cast(&ray(towards + std::f64::consts::PI), 20.0), None);
}
