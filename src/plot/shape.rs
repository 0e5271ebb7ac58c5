//! Vector shapes in pixel coordinates (x right, y down), built up and then painted once with
//! [`Image::fill`](super::canvas::Image::fill).
//!
//! A shape is a union of pieces; each piece is one or more closed contours filled with the
//! even-odd rule (so a ring is two concentric circles). Pieces with a non-finite coordinate or
//! a non-positive or non-finite size are dropped, never drawn and never a panic.

use std::f64::consts::{PI, TAU};

type Pt = [f64; 2];

/// A union of even-odd filled pieces, px.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Shape {
    pieces: Vec<Vec<Vec<Pt>>>,
}

impl Shape {
    pub fn new() -> Self {
        Self::default()
    }

    /// The pieces, each a list of closed contours.
    pub fn pieces(&self) -> &[Vec<Vec<Pt>>] {
        &self.pieces
    }

    /// `[x_min, y_min, x_max, y_max]` over every vertex, or `None` for an empty shape.
    pub fn bounds(&self) -> Option<[f64; 4]> {
        let mut pts = self.pieces.iter().flatten().flatten().peekable();
        pts.peek()?;
        let init = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        Some(pts.fold(init, |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        }))
    }

    /// Add one piece made of `contours` (even-odd); dropped if any point is not finite.
    pub fn contours(&mut self, contours: Vec<Vec<Pt>>) -> &mut Self {
        let finite = contours
            .iter()
            .flatten()
            .all(|p| p[0].is_finite() && p[1].is_finite());
        let useful = contours.iter().any(|c| c.len() >= 3);
        if finite && useful {
            self.pieces.push(contours);
        }
        self
    }

    /// A closed polygon (any vertex order; self-intersections fill even-odd).
    pub fn polygon(&mut self, pts: &[Pt]) -> &mut Self {
        self.contours(vec![pts.to_vec()])
    }

    /// The filled axis-aligned rectangle with corners `a` and `b`.
    pub fn rect(&mut self, a: Pt, b: Pt) -> &mut Self {
        self.polygon(&[a, [b[0], a[1]], b, [a[0], b[1]]])
    }

    /// A filled disc of radius `r` px.
    pub fn disc(&mut self, c: Pt, r: f64) -> &mut Self {
        if r.is_finite() && r > 0.0 {
            self.contours(vec![circle(c, r)]);
        }
        self
    }

    /// A circle outline of centre radius `r` and line width `w`, px.
    pub fn ring(&mut self, c: Pt, r: f64, w: f64) -> &mut Self {
        let (ro, ri) = (r + 0.5 * w, r - 0.5 * w);
        if !(ro.is_finite() && w > 0.0 && ro > 0.0) {
            return self;
        }
        if ri <= 0.0 {
            return self.disc(c, ro);
        }
        self.contours(vec![circle(c, ro), circle(c, ri)])
    }

    /// A straight bar of width `w` from `a` to `b` with square (butt) ends.
    pub fn segment(&mut self, a: Pt, b: Pt, w: f64) -> &mut Self {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if !(len > 0.0 && len.is_finite() && w > 0.0) {
            return self;
        }
        let (nx, ny) = (-dy / len * 0.5 * w, dx / len * 0.5 * w);
        self.polygon(&[
            [a[0] + nx, a[1] + ny],
            [b[0] + nx, b[1] + ny],
            [b[0] - nx, b[1] - ny],
            [a[0] - nx, a[1] - ny],
        ])
    }

    /// A polyline of width `w` with round joins and round ends.
    pub fn polyline(&mut self, pts: &[Pt], w: f64) -> &mut Self {
        for pair in pts.windows(2) {
            self.segment(pair[0], pair[1], w);
        }
        for p in pts {
            self.disc(*p, 0.5 * w);
        }
        self
    }

    /// A dashed polyline: `dash` px drawn, `gap` px skipped, measured along the whole line.
    pub fn dashed(&mut self, pts: &[Pt], w: f64, dash: f64, gap: f64) -> &mut Self {
        if !(dash > 0.0 && gap >= 0.0 && (dash + gap).is_finite()) {
            return self.polyline(pts, w);
        }
        let period = dash + gap;
        let mut s0 = 0.0; // arc length at the start of the current segment
        for pair in pts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if !(len.is_finite() && len > 0.0) {
                continue;
            }
            let at = |s: f64| {
                let t = ((s - s0) / len).clamp(0.0, 1.0);
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            // Dash k covers [k period, k period + dash); visit those overlapping [s0, s0 + len).
            let first = (s0 / period).floor();
            let count = ((len / period).ceil() as usize + 1).min(100_000);
            for k in 0..count {
                let d0 = (first + k as f64) * period;
                let (lo, hi) = (d0.max(s0), (d0 + dash).min(s0 + len));
                if hi > lo {
                    self.segment(at(lo), at(hi), w);
                }
            }
            s0 += len;
        }
        self
    }

    /// A `points`-pointed star of outer radius `r` and inner radius `r_in`, one tip up.
    pub fn star(&mut self, c: Pt, r: f64, r_in: f64, points: usize) -> &mut Self {
        let n = 2 * points.clamp(3, 12);
        let pts: Vec<Pt> = (0..n)
            .map(|i| {
                let rr = if i % 2 == 0 { r } else { r_in };
                let a = -0.5 * PI + PI * i as f64 / (n / 2) as f64;
                [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
            })
            .collect();
        self.polygon(&pts)
    }

    /// An upright `+` cross of half-size `r` and bar width `w`.
    pub fn cross(&mut self, c: Pt, r: f64, w: f64) -> &mut Self {
        self.segment([c[0] - r, c[1]], [c[0] + r, c[1]], w);
        self.segment([c[0], c[1] - r], [c[0], c[1] + r], w)
    }
}

/// A circle as a polygon with ~1.5 px edges (12 to 360 vertices).
pub fn circle(c: Pt, r: f64) -> Vec<Pt> {
    let n = ((TAU * r / 1.5).ceil() as usize).clamp(12, 360);
    (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_alternate_along_the_line() {
        // 0..100 px with dash 10, gap 10: 5 dashes, [0,10), [20,30), ...
        let mut s = Shape::new();
        s.dashed(&[[0.0, 0.0], [60.0, 0.0], [100.0, 0.0]], 2.0, 10.0, 10.0);
        // The dash starting exactly at the vertex (60) is drawn once: 5 pieces.
        assert_eq!(s.pieces().len(), 5);
        let b = s.bounds().unwrap();
        assert!(
            (b[0] - 0.0).abs() < 1e-12 && (b[2] - 90.0).abs() < 1e-12,
            "{b:?}"
        );
    }

    #[test]
    fn degenerate_inputs_add_nothing() {
        let mut s = Shape::new();
        s.disc([0.0, 0.0], -1.0).ring([0.0, 0.0], f64::NAN, 1.0);
        s.segment([1.0, 1.0], [1.0, 1.0], 2.0)
            .polygon(&[[0.0, 0.0], [1.0, 1.0]]);
        s.polyline(&[], 2.0).dashed(&[], 1.0, 0.0, 0.0);
        assert!(s.pieces().is_empty() && s.bounds().is_none());
        // A one-point polyline is its round end: a dot.
        s.polyline(&[[3.0, 4.0]], 2.0);
        assert_eq!(s.bounds(), Some([2.0, 3.0, 4.0, 5.0]));
    }

    #[test]
    fn cross_is_two_bars_through_the_centre() {
        let mut s = Shape::new();
        s.cross([5.0, 5.0], 4.0, 2.0);
        assert_eq!(s.pieces().len(), 2);
        assert_eq!(s.bounds(), Some([1.0, 1.0, 9.0, 9.0]));
    }

    #[test]
    fn star_alternates_radii() {
        let mut s = Shape::new();
        s.star([0.0, 0.0], 10.0, 4.0, 5);
        let c = &s.pieces()[0][0];
        assert_eq!(c.len(), 10);
        // First tip points up (y down in pixels).
        assert!((c[0][1] + 10.0).abs() < 1e-12 && c[0][0].abs() < 1e-12);
        assert!((c[1][0].hypot(c[1][1]) - 4.0).abs() < 1e-12);
    }
}
