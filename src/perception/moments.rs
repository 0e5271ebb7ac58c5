//! Prefix sums of first and second moments along a cluster's point sequence, so the TLS
//! line (and its residual) of any contiguous range comes in O(1) instead of O(n): the break
//! search, the end trimming and the merge test refit many overlapping ranges.

use super::fit::Line;

/// Moments of seq[0..i] for every i, about a local origin (the first point) so the squares
/// stay small and the subtraction in the scatter matrix keeps its precision.
#[derive(Debug, Clone, Default)]
pub struct Moments {
    origin_m: [f64; 2],
    /// (Σx, Σy, Σx², Σy², Σxy) of the first i points, relative to `origin_m`.
    prefix: Vec<[f64; 5]>,
}

impl Moments {
    /// Refills the prefix sums for the points `seq` (indices into `pts`, north/east m).
    pub fn build(&mut self, pts: &[[f64; 2]], seq: &[u32]) {
        self.origin_m = seq.first().map_or([0.0; 2], |&i| pts[i as usize]);
        self.prefix.clear();
        let mut acc = [0.0; 5];
        self.prefix.push(acc);
        for &i in seq {
            let p = pts[i as usize];
            let (x, y) = (p[0] - self.origin_m[0], p[1] - self.origin_m[1]);
            acc[0] += x;
            acc[1] += y;
            acc[2] += x * x;
            acc[3] += y * y;
            acc[4] += x * y;
            self.prefix.push(acc);
        }
    }

    /// The TLS line of seq[lo..=hi] and its residual sum of squares, m² (the scatter
    /// matrix's smaller eigenvalue). `None` for an empty or out-of-range span.
    pub fn fit(&self, lo: usize, hi: usize) -> Option<(Line, f64)> {
        self.fit_spread(lo, hi).map(|(line, rss, _)| (line, rss))
    }

    /// [`Self::fit`] plus the scatter along the line, m² (the larger eigenvalue, Σ t² of the
    /// points' positions t along it): the direction's variance is σ² / spread for point
    /// noise σ, which the break rule needs to tell a bend from noise.
    pub fn fit_spread(&self, lo: usize, hi: usize) -> Option<(Line, f64, f64)> {
        if hi < lo || hi + 1 >= self.prefix.len() {
            return None;
        }
        let (a, b) = (self.prefix[lo], self.prefix[hi + 1]);
        let n = (hi + 1 - lo) as f64;
        let s: [f64; 5] = std::array::from_fn(|k| b[k] - a[k]);
        let (cx, cy) = (s[0] / n, s[1] / n);
        let snn = (s[2] - n * cx * cx).max(0.0);
        let see = (s[3] - n * cy * cy).max(0.0);
        let sne = s[4] - n * cx * cy;
        let theta = 0.5 * (2.0 * sne).atan2(snn - see);
        let half_diff = 0.5 * (snn - see);
        let rss = (0.5 * (snn + see) - half_diff.hypot(sne)).max(0.0);
        let spread = 0.5 * (snn + see) + half_diff.hypot(sne);
        let line = Line {
            centroid_m: [self.origin_m[0] + cx, self.origin_m[1] + cy],
            dir: [theta.cos(), theta.sin()],
        };
        Some((line, rss, spread))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_fit_and_residual() {
        let pts: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.05;
                [1000.0 + t, -500.0 + 0.3 * t + 0.01 * (i as f64 * 1.7).sin()]
            })
            .collect();
        let seq: Vec<u32> = (0..40).collect();
        let mut m = Moments::default();
        m.build(&pts, &seq);
        for (lo, hi) in [(0, 39), (5, 20), (30, 33)] {
            let (l, rss) = m.fit(lo, hi).unwrap();
            let d = Line::fit(&pts, &seq[lo..=hi]).unwrap();
            assert!((l.dir[0] * d.dir[1] - l.dir[1] * d.dir[0]).abs() < 1e-9);
            assert!((l.centroid_m[0] - d.centroid_m[0]).abs() < 1e-9);
            let direct = d.rms_residual_m(&pts, &seq[lo..=hi]).powi(2) * (hi + 1 - lo) as f64;
            assert!((rss - direct).abs() < 1e-9, "{rss} vs {direct}");
        }
        assert!(m.fit(3, 2).is_none() && m.fit(0, 40).is_none());
        // 40 points 0.05 m apart along a line: spread = Σ t² = 0.05² · 40 · (40² − 1) / 12.
        let line: Vec<[f64; 2]> = (0..40)
            .map(|i| [i as f64 * 0.03, i as f64 * 0.04])
            .collect();
        m.build(&line, &seq);
        let (_, rss, spread) = m.fit_spread(0, 39).unwrap();
        assert!(rss < 1e-12 && (spread - 0.0025 * 40.0 * 1599.0 / 12.0).abs() < 1e-9);
    }
}
