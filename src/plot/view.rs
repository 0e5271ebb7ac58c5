//! World → pixel mapping for a top view of the NED world.
//!
//! World points are `[north, east]` in metres (DESIGN.md §3). The top view is the usual map of
//! a NED world seen from above: **north is up** on the picture and **east is right**, with one
//! scale for both axes (equal aspect: 1 m is the same number of pixels across and down). So
//! `x_px` grows with east and `y_px` (down) shrinks with north; yaw 0 (north) points up and a
//! positive (clockwise from above) yaw turns towards the right.

use super::canvas::PxRect;

/// A world rectangle `[north_min, north_max] × [east_min, east_max]`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub north_m: [f64; 2],
    pub east_m: [f64; 2],
}

impl Bounds {
    /// The square `center ± half_m` in both axes.
    pub fn square(center_ne_m: [f64; 2], half_m: f64) -> Self {
        let [n, e] = center_ne_m;
        Self {
            north_m: [n - half_m, n + half_m],
            east_m: [e - half_m, e + half_m],
        }
    }

    /// The smallest rectangle holding every finite point, grown by `margin_m` on each side;
    /// `None` when there is no finite point.
    pub fn around(points: impl IntoIterator<Item = [f64; 2]>, margin_m: f64) -> Option<Self> {
        let init = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let b = points
            .into_iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .fold(init, |b, p| {
                [
                    b[0].min(p[0]),
                    b[1].max(p[0]),
                    b[2].min(p[1]),
                    b[3].max(p[1]),
                ]
            });
        if b[0] > b[1] {
            return None;
        }
        let m = if margin_m.is_finite() {
            margin_m.max(0.0)
        } else {
            0.0
        };
        Some(Self {
            north_m: [b[0] - m, b[1] + m],
            east_m: [b[2] - m, b[3] + m],
        })
    }

    /// These bounds made usable: non-finite or reversed ranges become `[-1, 1]` m and a range
    /// narrower than 1 mm is widened to ±0.5 m about its centre.
    pub fn sanitized(&self) -> Self {
        let fix = |r: [f64; 2]| {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
                [-1.0, 1.0]
            } else if r[1] - r[0] < 1e-3 {
                let c = 0.5 * (r[0] + r[1]);
                [c - 0.5, c + 0.5]
            } else {
                r
            }
        };
        Self {
            north_m: fix(self.north_m),
            east_m: fix(self.east_m),
        }
    }

    /// These bounds grown about their centre (never shrunk) so that east span / north span
    /// equals `width_over_height`; unchanged for a non-finite or non-positive ratio.
    pub fn grown_to_aspect(&self, width_over_height: f64) -> Self {
        let r = width_over_height;
        if !(r.is_finite() && r > 0.0) {
            return *self;
        }
        let (dn, de) = (
            self.north_m[1] - self.north_m[0],
            self.east_m[1] - self.east_m[0],
        );
        let [cn, ce] = self.center_ne_m();
        let (dn, de) = if de < dn * r {
            (dn, dn * r)
        } else {
            (de / r, de)
        };
        Self {
            north_m: [cn - 0.5 * dn, cn + 0.5 * dn],
            east_m: [ce - 0.5 * de, ce + 0.5 * de],
        }
    }

    pub fn center_ne_m(&self) -> [f64; 2] {
        [
            0.5 * (self.north_m[0] + self.north_m[1]),
            0.5 * (self.east_m[0] + self.east_m[1]),
        ]
    }
}

/// North-up, east-right, equal-aspect map from world `[north, east]` m to pixel `[x, y]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopViewMap {
    /// The world point drawn at `center_px`, `[north, east]` m.
    pub center_ne_m: [f64; 2],
    pub center_px: [f64; 2],
    /// Pixels per metre, the same along both axes.
    pub px_per_m: f64,
}

impl TopViewMap {
    /// The largest equal-aspect map that shows all of `bounds` inside `rect`, centred.
    pub fn fit(bounds: &Bounds, rect: PxRect) -> Self {
        let b = bounds.sanitized();
        let sx = rect.width() / (b.east_m[1] - b.east_m[0]);
        let sy = rect.height() / (b.north_m[1] - b.north_m[0]);
        let s = sx.min(sy);
        Self {
            center_ne_m: b.center_ne_m(),
            center_px: [0.5 * (rect.x0 + rect.x1), 0.5 * (rect.y0 + rect.y1)],
            px_per_m: if s.is_finite() && s > 0.0 { s } else { 1.0 },
        }
    }

    /// Pixel position of the world point `p_ne_m = [north, east]`, m.
    pub fn to_px(&self, p_ne_m: [f64; 2]) -> [f64; 2] {
        [
            self.center_px[0] + (p_ne_m[1] - self.center_ne_m[1]) * self.px_per_m,
            self.center_px[1] - (p_ne_m[0] - self.center_ne_m[0]) * self.px_per_m,
        ]
    }

    /// World point `[north, east]`, m, drawn at pixel `p_px`.
    pub fn to_world(&self, p_px: [f64; 2]) -> [f64; 2] {
        [
            self.center_ne_m[0] - (p_px[1] - self.center_px[1]) / self.px_per_m,
            self.center_ne_m[1] + (p_px[0] - self.center_px[0]) / self.px_per_m,
        ]
    }

    /// A world length, m, in pixels.
    pub fn len_px(&self, len_m: f64) -> f64 {
        len_m * self.px_per_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> TopViewMap {
        // 4 m east × 2 m north into a 400 × 400 px box: the east span limits, 100 px/m.
        let b = Bounds {
            north_m: [0.0, 2.0],
            east_m: [10.0, 14.0],
        };
        TopViewMap::fit(
            &b,
            PxRect {
                x0: 0.0,
                y0: 0.0,
                x1: 400.0,
                y1: 400.0,
            },
        )
    }

    #[test]
    fn north_is_up_and_east_is_right() {
        let m = map();
        let c = m.to_px([1.0, 12.0]);
        assert_eq!(c, [200.0, 200.0]);
        let north = m.to_px([1.5, 12.0]);
        let east = m.to_px([1.0, 12.5]);
        assert!(
            north[1] < c[1] && north[0] == c[0],
            "north must go up: {north:?}"
        );
        assert!(
            east[0] > c[0] && east[1] == c[1],
            "east must go right: {east:?}"
        );
    }

    #[test]
    fn aspect_is_equal() {
        let m = map();
        let o = m.to_px([0.0, 10.0]);
        let n1 = m.to_px([1.0, 10.0]);
        let e1 = m.to_px([0.0, 11.0]);
        assert_eq!(o[1] - n1[1], 100.0);
        assert_eq!(e1[0] - o[0], 100.0);
        let back = m.to_world(m.to_px([0.3, 13.7]));
        assert!((back[0] - 0.3).abs() < 1e-12 && (back[1] - 13.7).abs() < 1e-12);
    }

    #[test]
    fn bad_bounds_are_sanitized() {
        let b = Bounds {
            north_m: [f64::NAN, 1.0],
            east_m: [3.0, 3.0],
        }
        .sanitized();
        assert_eq!(b.north_m, [-1.0, 1.0]);
        assert_eq!(b.east_m, [2.5, 3.5]);
        assert!(Bounds::around([[f64::NAN, 0.0]], 1.0).is_none());
        let a = Bounds::around([[1.0, 2.0], [3.0, -1.0]], 0.5).unwrap();
        assert_eq!((a.north_m, a.east_m), ([0.5, 3.5], [-1.5, 2.5]));
        // 3 m × 4 m grown to 2:1 (east:north) → 3 m × 6 m about the same centre.
        let g = a.grown_to_aspect(2.0);
        assert_eq!((g.north_m, g.east_m), ([0.5, 3.5], [-2.5, 3.5]));
        assert_eq!(a.grown_to_aspect(f64::NAN), a);
    }
}
