//! The scenario file as serde reads it, and its validation into [`World`] values.
//! Kept apart from `world.rs` so the public types stay readable.

use super::geometry::{polygon_is_simple, polygon_signed_area};
use super::world::{Expect, Goal, Obstacle, Reference, Shape, Start, World};
use serde::Deserialize;

/// Invalid value: (dotted key path, what is wrong).
type Invalid = (String, String);

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorld {
    name: String,
    #[serde(default)]
    description: String,
    duration_s: f64,
    start: Start,
    goal: Goal,
    reference: Reference,
    #[serde(default)]
    expect: Expect,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
}

/// Every key any shape may carry; which ones a shape needs is checked after parsing.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    shape: String,
    center_m: Option<[f64; 2]>,
    size_m: Option<[f64; 2]>,
    yaw_rad: Option<f64>,
    radius_m: Option<f64>,
    vertices_m: Option<Vec<[f64; 2]>>,
    height_m: [f64; 2],
    known: Option<bool>,
}

fn bad(key: impl Into<String>, message: impl Into<String>) -> Invalid {
    (key.into(), message.into())
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check(ok: bool, key: &str, message: &str) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err(bad(key, message))
    }
}

impl RawWorld {
    /// Range checks, then the typed world.
    pub(super) fn validate(self) -> Result<World, Invalid> {
        check(!self.name.trim().is_empty(), "name", "must not be empty")?;
        check(
            self.duration_s.is_finite() && self.duration_s > 0.0,
            "duration_s",
            "must be finite and > 0",
        )?;
        let s = &self.start;
        check(
            finite(&s.position_m) && s.altitude_m.is_finite() && s.yaw_rad.is_finite(),
            "start",
            "position_m, altitude_m and yaw_rad must be finite",
        )?;
        let g = &self.goal;
        check(
            finite(&g.position_m) && g.altitude_m.is_finite(),
            "goal",
            "position_m and altitude_m must be finite",
        )?;
        check(
            g.tolerance_m.is_finite() && g.tolerance_m > 0.0,
            "goal.tolerance_m",
            "must be finite and > 0",
        )?;
        validate_reference(&self.reference)?;
        validate_expect(&self.expect)?;
        let obstacles = self
            .obstacles
            .into_iter()
            .enumerate()
            .map(|(i, o)| Obstacle::from_raw(o, i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(World {
            name: self.name,
            description: self.description,
            duration_s: self.duration_s,
            start: self.start,
            goal: self.goal,
            reference: self.reference,
            expect: self.expect,
            obstacles,
        })
    }
}

fn validate_reference(r: &Reference) -> Result<(), Invalid> {
    check(
        !r.waypoints_m.is_empty(),
        "reference.waypoints_m",
        "needs at least one waypoint",
    )?;
    match r.waypoints_m.iter().position(|w| !finite(w)) {
        Some(i) => Err(bad(format!("reference.waypoints_m[{i}]"), "must be finite")),
        None => Ok(()),
    }
}

fn validate_expect(e: &Expect) -> Result<(), Invalid> {
    let non_neg = |v: Option<f64>| v.is_none_or(|v| v.is_finite() && v >= 0.0);
    check(
        non_neg(e.max_mean_deviation_m),
        "expect.max_mean_deviation_m",
        "must be finite and >= 0",
    )?;
    check(
        non_neg(e.max_joint_angle_rad),
        "expect.max_joint_angle_rad",
        "must be finite and >= 0",
    )
}

/// One `[[obstacles]]` entry (index `i`, 0-based) into an [`Obstacle`].
pub(super) fn obstacle_from_raw(o: RawObstacle, i: usize) -> Result<Obstacle, Invalid> {
    let key = |k: &str| format!("obstacles[{i}].{k}");
    let h = o.height_m;
    if !(finite(&h) && h[0] < h[1]) {
        return Err(bad(
            key("height_m"),
            "must be finite [bottom, top] with bottom < top",
        ));
    }
    let allowed: &[&str] = match o.shape.as_str() {
        "box" => &["center_m", "size_m", "yaw_rad"],
        "cylinder" => &["center_m", "radius_m"],
        "polygon" => &["vertices_m"],
        other => {
            return Err(bad(
                key("shape"),
                format!("unknown shape {other:?}: expected \"box\", \"cylinder\" or \"polygon\""),
            ))
        }
    };
    for (name, present) in [
        ("center_m", o.center_m.is_some()),
        ("size_m", o.size_m.is_some()),
        ("yaw_rad", o.yaw_rad.is_some()),
        ("radius_m", o.radius_m.is_some()),
        ("vertices_m", o.vertices_m.is_some()),
    ] {
        if present && !allowed.contains(&name) {
            return Err(bad(key(name), format!("does not apply to a {}", o.shape)));
        }
    }
    let shape = match o.shape.as_str() {
        "box" => box_shape(&o, &key)?,
        "cylinder" => cylinder_shape(&o, &key)?,
        _ => polygon_shape(o.vertices_m.unwrap_or_default(), &key)?,
    };
    Ok(Obstacle {
        shape,
        height_m: h,
        known: o.known.unwrap_or(true),
    })
}

fn center(o: &RawObstacle, key: &dyn Fn(&str) -> String) -> Result<[f64; 2], Invalid> {
    let c = o
        .center_m
        .ok_or_else(|| bad(key("center_m"), "is required"))?;
    check(finite(&c), &key("center_m"), "must be finite")?;
    Ok(c)
}

fn box_shape(o: &RawObstacle, key: &dyn Fn(&str) -> String) -> Result<Shape, Invalid> {
    let center_m = center(o, key)?;
    let size_m = o.size_m.ok_or_else(|| bad(key("size_m"), "is required"))?;
    check(
        finite(&size_m) && size_m[0] > 0.0 && size_m[1] > 0.0,
        &key("size_m"),
        "both extents must be finite and > 0",
    )?;
    let yaw_rad = o.yaw_rad.unwrap_or(0.0);
    check(yaw_rad.is_finite(), &key("yaw_rad"), "must be finite")?;
    Ok(Shape::Box {
        center_m,
        size_m,
        yaw_rad,
    })
}

fn cylinder_shape(o: &RawObstacle, key: &dyn Fn(&str) -> String) -> Result<Shape, Invalid> {
    let center_m = center(o, key)?;
    let radius_m = o
        .radius_m
        .ok_or_else(|| bad(key("radius_m"), "is required"))?;
    check(
        radius_m.is_finite() && radius_m > 0.0,
        &key("radius_m"),
        "must be finite and > 0",
    )?;
    Ok(Shape::Cylinder { center_m, radius_m })
}

fn polygon_shape(v: Vec<[f64; 2]>, key: &dyn Fn(&str) -> String) -> Result<Shape, Invalid> {
    let k = key("vertices_m");
    check(v.len() >= 3, &k, "needs at least 3 vertices")?;
    if let Some(j) = v.iter().position(|p| !finite(p)) {
        return Err(bad(format!("{k}[{j}]"), "must be finite"));
    }
    check(
        v.first() != v.last(),
        &k,
        "the last vertex repeats the first: list each vertex once (not closed)",
    )?;
    check(
        polygon_is_simple(&v),
        &k,
        "is not simple: edges cross or overlap, or a vertex repeats",
    )?;
    check(polygon_signed_area(&v).abs() > 1e-9, &k, "has zero area")?;
    Ok(Shape::Polygon { vertices_m: v })
}

/// The dotted key path at a byte offset: the innermost table header above it (an
/// `[[obstacles]]` header becomes `obstacles[i]`, counting from 0) joined with the bare key
/// that starts the offending line.
pub(super) fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[line_start..line_end].trim();
    let key = line
        .split('=')
        .next()
        .map(str::trim)
        .filter(|k| !k.is_empty() && !k.starts_with('[') && !k.starts_with('#'));
    let table = table_at(&text[..line_start]);
    match (table, key) {
        (Some(t), Some(k)) => Some(format!("{t}.{k}")),
        (None, Some(k)) => Some(k.to_string()),
        (Some(t), None) => Some(t),
        (None, None) => None,
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The last table header in `before`, with `[[name]]` numbered by occurrence.
fn table_at(before: &str) -> Option<String> {
    let mut table = None;
    let mut counts: Vec<(String, usize)> = Vec::new();
    for l in before.lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let n = match counts.iter_mut().find(|(k, _)| *k == name) {
                Some((_, n)) => {
                    *n += 1;
                    *n
                }
                None => {
                    counts.push((name.clone(), 0));
                    0
                }
            };
            table = Some(format!("{name}[{n}]"));
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = Some(name.trim().to_string());
        }
    }
    table
}
