//! Step 5: orthogonal (total) least-squares line fit. Ordinary y-on-x regression fails on
//! walls parallel to y; TLS minimises perpendicular distances and treats both axes alike.

/// A fitted line: centroid and unit direction, (north, east) m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Mean of the fitted points, m.
    pub centroid_m: [f64; 2],
    /// Unit direction of the line.
    pub dir: [f64; 2],
}

impl Line {
    /// The TLS line of `points` (indices into `all`): through the centroid along the
    /// principal axis of the scatter, angle ½ atan2(2 s_ne, s_nn − s_ee). Degenerate input
    /// (one point, or all coincident) gives direction (1, 0), never NaN. Empty input gives
    /// `None`.
    pub fn fit(all: &[[f64; 2]], points: &[u32]) -> Option<Self> {
        if points.is_empty() {
            return None;
        }
        let n = points.len() as f64;
        let (mut cn, mut ce) = (0.0, 0.0);
        for &i in points {
            cn += all[i as usize][0];
            ce += all[i as usize][1];
        }
        let c = [cn / n, ce / n];
        let (mut snn, mut see, mut sne) = (0.0, 0.0, 0.0);
        for &i in points {
            let (dn, de) = (all[i as usize][0] - c[0], all[i as usize][1] - c[1]);
            snn += dn * dn;
            see += de * de;
            sne += dn * de;
        }
        let theta = 0.5 * (2.0 * sne).atan2(snn - see);
        Some(Self {
            centroid_m: c,
            dir: [theta.cos(), theta.sin()],
        })
    }

    /// The orthogonal projection of `p` onto the line.
    pub fn project(&self, p: [f64; 2]) -> [f64; 2] {
        let t =
            (p[0] - self.centroid_m[0]) * self.dir[0] + (p[1] - self.centroid_m[1]) * self.dir[1];
        [
            self.centroid_m[0] + t * self.dir[0],
            self.centroid_m[1] + t * self.dir[1],
        ]
    }

    /// Perpendicular distance from `p` to the line, m.
    pub fn distance_m(&self, p: [f64; 2]) -> f64 {
        let d = [p[0] - self.centroid_m[0], p[1] - self.centroid_m[1]];
        (d[0] * self.dir[1] - d[1] * self.dir[0]).abs()
    }

    /// Root-mean-square perpendicular residual of `points` (indices into `all`), m.
    pub fn rms_residual_m(&self, all: &[[f64; 2]], points: &[u32]) -> f64 {
        if points.is_empty() {
            return 0.0;
        }
        let ss: f64 = points
            .iter()
            .map(|&i| self.distance_m(all[i as usize]).powi(2))
            .sum();
        (ss / points.len() as f64).sqrt()
    }

    /// The direction oriented from `from` towards `to` (both near the line).
    pub fn oriented(&self, from: [f64; 2], to: [f64; 2]) -> [f64; 2] {
        let along = (to[0] - from[0]) * self.dir[0] + (to[1] - from[1]) * self.dir[1];
        if along < 0.0 {
            [-self.dir[0], -self.dir[1]]
        } else {
            self.dir
        }
    }
}

/// Angle between two directions, rad, in [0, π] (directed) .
pub fn directed_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] * b[1] - a[1] * b[0])
        .atan2(a[0] * b[0] + a[1] * b[1])
        .abs()
}

/// Angle between two undirected lines, rad, in [0, π/2].
pub fn line_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] * b[1] - a[1] * b[0])
        .abs()
        .atan2((a[0] * b[0] + a[1] * b[1]).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_parallel_to_east_is_fitted_exactly() {
        // Points along east at north 2: y-on-x regression would be singular here.
        let pts: Vec<[f64; 2]> = (0..10).map(|i| [2.0, i as f64 * 0.1]).collect();
        let idx: Vec<u32> = (0..10).collect();
        let l = Line::fit(&pts, &idx).unwrap();
        assert!(l.dir[0].abs() < 1e-12 && (l.dir[1].abs() - 1.0).abs() < 1e-12);
        let p = l.project([2.5, 0.3]);
        assert!((p[0] - 2.0).abs() < 1e-12 && (p[1] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn degenerate_input_is_not_nan() {
        let pts = [[1.0, 1.0], [1.0, 1.0]];
        let l = Line::fit(&pts, &[0, 1]).unwrap();
        assert!(l.dir.iter().all(|v| v.is_finite()));
        assert!(Line::fit(&pts, &[]).is_none());
    }

    #[test]
    fn angles() {
        assert!((directed_angle([1.0, 0.0], [-1.0, 0.0]) - std::f64::consts::PI).abs() < 1e-12);
        assert!(line_angle([1.0, 0.0], [-1.0, 0.0]).abs() < 1e-12);
    }
}
