//! World regions of a top view of the NED world.
//!
//! World points are `[north, east]` in metres (docs/ARCHITECTURE.md §3). The top view is
//! the usual map of a NED world seen from above: **north is up** on the picture and **east is
//! right**, with one scale for both axes (equal aspect), so yaw 0 (north) points up and a
//! positive (clockwise from above) yaw turns towards the right.

/// A world rectangle `[north_min, north_max] × [east_min, east_max]`, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// [south, north] edges, m.
    pub north_m: [f64; 2],
    /// [west, east] edges, m.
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

    /// The centre, [north, east], m.
    pub fn center_ne_m(&self) -> [f64; 2] {
        [
            0.5 * (self.north_m[0] + self.north_m[1]),
            0.5 * (self.east_m[0] + self.east_m[1]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
