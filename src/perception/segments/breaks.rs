//! Step 4's direction breaks within one jump-free run: where to split it, and whether the
//! bend there is a corner rather than range noise (see the parent module's summary).

use super::{dist, Run};
use crate::perception::fit::directed_angle;
use std::f64::consts::FRAC_PI_2;

/// A direction break needs a turn of at least this many standard errors of the turn that
/// range noise alone would give (from the two sides' residuals and spreads): at close
/// range two fitted sides a few centimetres long can disagree by 20° on a flat face. Three
/// keeps the rate of noise breaks per test near 0.3 % while a corner's turn is far above.
const BREAK_SIGNIFICANCE: f64 = 3.0;

impl Run<'_> {
    /// The side seq[lo..=hi] of a candidate break: its direction, oriented from its first to
    /// its last point, its residual sum of squares and its spread along the line (m²).
    fn side(&self, lo: usize, hi: usize) -> Option<([f64; 2], f64, f64)> {
        let (line, rss, spread) = self.m.fit_spread(lo, hi)?;
        Some((line.oriented(self.p(lo), self.p(hi)), rss, spread))
    }

    /// The split point of seq[a..=b], if any: its point farthest from the chord, when
    /// `is_corner` finds a corner there. Each side must span at least `baseline_m`, so the
    /// window grows with the beam density: at close range a few points measure noise. In a
    /// long run (at least 4 `window_points` + 1 points) the split point must also lie at
    /// least `window_points` from either end, so each side's direction averages the noise;
    /// a bend among the last few points is an end effect, left to trimming. A short run (a
    /// small or far obstacle, at least five points) may split at any interior point, so a
    /// pillar's two faces do not become one diagonal; a side too short for a segment is
    /// dropped later.
    ///
    /// An end effect (a corner a point or two from an end, a stray return, an end point on
    /// a neighbouring obstacle behind a gap under `jump_m`) can lie farther from the chord
    /// than a real corner inside the run, and says nothing about it. So when the farthest
    /// point is one, that end is cut back to the first point where a split would be allowed
    /// and the rest searched again under the same window rules (the other end may be cut
    /// once too, when its own end effect hides the corner next). The end effect stays out of
    /// the fitted sides, where it would tilt one and fake a turn, and a run is still tested
    /// at one candidate only, so noise breaks stay as rare as the test makes them.
    pub(super) fn break_at(&self, a: usize, b: usize) -> Option<usize> {
        let full = self.prm.window_points.max(1);
        // Runs shorter than two full windows count their windows as two points.
        let w = if b >= a + 2 * full { full } else { 2 };
        let long = b >= a + 4 * w;
        // Each end is cut back at most once, to the first point past k where a split would
        // be allowed: the bounds of the stretch searched, and whether each end was cut.
        let (mut lo, mut hi, mut cut_lo, mut cut_hi) = (a, b, false, false);
        loop {
            let (k, off_k) = self.farthest_from_chord(lo, hi, w)?;
            let ok = |j: &usize| self.admissible(lo, hi, w, long, *j);
            if ok(&k) {
                return self
                    .is_corner(lo, hi, k, long, off_k)
                    .then(|| self.refine(lo, hi, k, w));
            }
            if k - lo <= hi - k && !cut_lo {
                (lo, cut_lo) = ((k + 1..hi).find(ok)?, true);
            } else if k - lo > hi - k && !cut_hi {
                (hi, cut_hi) = ((lo + 1..k).rev().find(ok)?, true);
            } else {
                return None;
            }
        }
    }

    /// The interior point of seq[a..=b] farthest from the chord and its distance from it, m
    /// (from seq[a] when the chord is degenerate); `None` for a run under two windows `w`.
    fn farthest_from_chord(&self, a: usize, b: usize, w: usize) -> Option<(usize, f64)> {
        if b < a + 2 * w {
            return None;
        }
        let (pa, pb) = (self.p(a), self.p(b));
        let chord = [pb[0] - pa[0], pb[1] - pa[1]];
        let len = chord[0].hypot(chord[1]);
        let off = |k: usize| {
            let p = self.p(k);
            let d = [p[0] - pa[0], p[1] - pa[1]];
            if len > 1e-12 {
                (d[0] * chord[1] - d[1] * chord[0]).abs() / len
            } else {
                d[0].hypot(d[1])
            }
        };
        let k = (a + 1..b).max_by(|&i, &j| off(i).total_cmp(&off(j)))?;
        Some((k, off(k)))
    }

    /// Whether seq[a..=b] may split at k: k keeps `baseline_m` to either end and, in a long
    /// run, `w` points.
    fn admissible(&self, a: usize, b: usize, w: usize, long: bool, k: usize) -> bool {
        let (pa, pk, pb) = (self.p(a), self.p(k), self.p(b));
        (!long || (a + w..=b - w).contains(&k))
            && dist(pa, pk).min(dist(pk, pb)) >= self.prm.baseline_m
    }

    /// Whether the sides of seq[a..=b] at k (which lies `off_k_m` from the chord) turn by
    /// more than the break angle or bend more than `deviation_m` from straight, and the turn
    /// is significant: more than `BREAK_SIGNIFICANCE` standard errors of the turn the sides'
    /// own residuals explain; or whether k is the bottom of a notch.
    fn is_corner(&self, a: usize, b: usize, k: usize, long: bool, off_k_m: f64) -> bool {
        // In a long run the sides leave point k out: it is the run's most extreme point, and
        // as the shared end of both fits it would tilt them apart on a noisy straight face.
        // A short run has too few points to spare one, and shares it.
        let gap = usize::from(long);
        let (Some((d1, rss1, spread1)), Some((d2, rss2, spread2))) =
            (self.side(a, k - gap), self.side(k + gap, b))
        else {
            return false;
        };
        let turn = directed_angle(d1, d2);
        // Sides of lengths l1, l2 meeting at that turn bend l1 · l2 · sin(turn) / chord from
        // the chord: for an arc split in the middle chord · turn / 4 (sagitta R·turn²/2 with
        // chord 2R·turn), and a short side against a long one bends less than that.
        let (pa, pk, pb) = (self.p(a), self.p(k), self.p(b));
        let (l1, l2) = (dist(pa, pk), dist(pk, pb));
        let deviation = l1 * l2 * turn.min(FRAC_PI_2).sin() / dist(pa, pb).max(1e-12);
        let bends = turn > self.prm.break_angle_rad || deviation > self.prm.deviation_m;
        // Noise variance per point from both sides (two parameters each), and the variance
        // of each side's direction, σ² / spread. Residuals beyond `deviation_m` are not
        // noise but structure the sides hide (a further corner, a curve), which must not
        // make a real break look insignificant, so σ is capped there.
        let dof = (b + 2 - a - 2 * gap).saturating_sub(4).max(1) as f64;
        let var = ((rss1 + rss2) / dof).min(self.prm.deviation_m.powi(2));
        let turn_sd = (var * (1.0 / spread1.max(1e-12) + 1.0 / spread2.max(1e-12))).sqrt();
        // A notch (a face, a recess, a parallel face) has parallel sides and no turn, but
        // its deepest point lies off the chord by far more than the noise.
        let notch = off_k_m
            > self
                .prm
                .deviation_m
                .max(2.0 * BREAK_SIGNIFICANCE * var.sqrt());
        // A short run (a small or far obstacle: few, sparse points) keeps the plain rule;
        // its few residuals say little about the noise, and `baseline_m` already keeps a
        // dense short run whole.
        let significant = bends && (!long || turn > BREAK_SIGNIFICANCE * turn_sd);
        significant || notch
    }

    /// The break point near `k` (within `baseline_m`, keeping `w` points a side) that fits
    /// the two sides best, i.e. minimises their summed residuals: the farthest point from the
    /// chord is the corner only up to the noise, and a side ending a few points past the
    /// corner would carry the other face's first points.
    fn refine(&self, a: usize, b: usize, k: usize, w: usize) -> usize {
        let cost = |j: usize| match (self.m.fit(a, j), self.m.fit(j, b)) {
            (Some((_, r1)), Some((_, r2))) => r1 + r2,
            _ => f64::INFINITY,
        };
        let near = |j: usize| dist(self.p(j), self.p(k)) <= self.prm.baseline_m;
        let (mut lo, mut hi) = (k, k);
        while lo > a + w && near(lo - 1) {
            lo -= 1;
        }
        while hi + w < b && near(hi + 1) {
            hi += 1;
        }
        (lo..=hi)
            .min_by(|&i, &j| cost(i).total_cmp(&cost(j)))
            .unwrap_or(k)
    }
}
