//! Steps 4–6 of Algorithm 1 for one cluster: break points, line fits, merging.
//!
//! Break points (step 4), made robust to range noise:
//! - a *range jump*: consecutive points farther apart than `jump_m` (2ε by default);
//! - a *direction change*: a run is split at its point farthest from the chord joining its
//!   ends when the TLS directions of the two sides (sharing the split point in a short run,
//!   leaving it out in a long one) differ by more than `break_angle_rad`, or when the
//!   bend deviates from straight by more than
//!   `deviation_m`, estimated as l1 · l2 · sin(turn) / chord from the sides' lengths (for
//!   an arc split in the middle, (chord / 4) · sin(turn)). Each side must span at least
//!   `baseline_m`: at 0.3 m beams are 3.7 mm apart, below the range noise, so a window of
//!   a few points measures noise. In a long run the turn must also exceed three standard
//!   errors of what the sides' residuals explain, and a notch (parallel sides) breaks on
//!   its deepest point's offset from the chord. When the farthest point is too near an end
//!   to split at (a stray return, a corner a point from the end), that end is cut back and
//!   the rest searched again, so it cannot hide a corner inside. The break is refined to
//!   the best two-line split nearby, and the sides are split again the same way. See
//!   `Run::break_at` (in `breaks`).
//!
//! Each final piece loses end points that lie off the line of its core (grazing returns,
//! points past a corner; see `Run::trimmed_piece`), is fitted by total least squares
//! (step 5, O(1) per fit from prefix moments), and pieces of fewer than three points are
//! dropped. Adjacent nearly parallel, close pieces are merged (step 6), and a scrap shorter
//! than `baseline_m` whose points lie on its neighbour's line is absorbed into it.

mod breaks;

use super::fit::line_angle;
use super::moments::Moments;
use super::types::Segment;

/// The thresholds of steps 4–6, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitParams {
    /// Range-jump break distance, m.
    pub jump_m: f64,
    /// Direction-change break angle, rad.
    pub break_angle_rad: f64,
    /// Minimum points on each side of a direction break, besides the break point.
    pub window_points: usize,
    /// Bend deviation break distance, m: split when (chord / 4) · sin(turn) exceeds it.
    pub deviation_m: f64,
    /// Minimum span of each side of a direction break, m; shorter pieces are absorbed.
    pub baseline_m: f64,
    /// Merge adjacent pieces whose lines differ by less than this, rad …
    pub merge_angle_rad: f64,
    /// … and whose facing endpoints are closer than this, m.
    pub merge_distance_m: f64,
}

/// Fewer points than this give no segment: two points always look like a line, and a pair
/// of grazing returns on either side of a gap narrower than 2ε would bridge it.
const MIN_PIECE_POINTS: usize = 3;

/// An inclusive index range into the cluster's ordered sequence, with its fitted segment.
#[derive(Debug, Clone, Copy)]
struct Piece {
    lo: usize,
    hi: usize,
    start_m: [f64; 2],
    end_m: [f64; 2],
    dir: [f64; 2],
}

/// Reusable workspace for steps 4–6.
#[derive(Debug, Clone, Default)]
pub struct Splitter {
    stack: Vec<(usize, usize)>,
    pieces: Vec<Piece>,
    moments: Moments,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// One cluster's ordered points with their moments: the fits all the steps share.
struct Run<'a> {
    pts: &'a [[f64; 2]],
    seq: &'a [u32],
    m: &'a Moments,
    prm: &'a SplitParams,
}

impl Splitter {
    /// Appends to `out` the segments of one cluster, whose points `seq` (indices into `pts`,
    /// world north/east m) are in scan order. Each piece of at least three points is fitted
    /// by TLS; its segment runs between the projections of its first and last points.
    pub fn cluster_segments(
        &mut self,
        pts: &[[f64; 2]],
        seq: &[u32],
        cluster: usize,
        prm: &SplitParams,
        out: &mut Vec<Segment>,
    ) {
        self.pieces.clear();
        let mut moments = std::mem::take(&mut self.moments);
        moments.build(pts, seq);
        let run = Run {
            pts,
            seq,
            m: &moments,
            prm,
        };
        let mut run_lo = 0;
        for j in 1..=seq.len() {
            if j == seq.len() || dist(run.p(j - 1), run.p(j)) > prm.jump_m {
                self.split_run(&run, run_lo, j - 1);
                run_lo = j;
            }
        }
        self.merge_into(&run, cluster, out);
        self.moments = moments;
    }

    /// Direction breaks within one jump-free run [lo, hi], depth first so pieces stay in order.
    fn split_run(&mut self, run: &Run, lo: usize, hi: usize) {
        self.stack.clear();
        self.stack.push((lo, hi));
        while let Some((a, b)) = self.stack.pop() {
            match run.break_at(a, b) {
                Some(k) => {
                    self.stack.push((k, b));
                    self.stack.push((a, k));
                }
                None => self.pieces.extend(run.trimmed_piece(a, b)),
            }
        }
    }

    /// Step 6: merge adjacent pieces (see `Run::merged`) and emit.
    fn merge_into(&self, run: &Run, cluster: usize, out: &mut Vec<Segment>) {
        let mut iter = self.pieces.iter().copied();
        let Some(mut cur) = iter.next() else { return };
        for next in iter {
            match run.merged(&cur, &next) {
                Some(m) => cur = m,
                None => {
                    out.push(segment(&cur, cluster));
                    cur = next;
                }
            }
        }
        out.push(segment(&cur, cluster));
    }
}

fn segment(p: &Piece, cluster: usize) -> Segment {
    Segment {
        start_m: p.start_m,
        end_m: p.end_m,
        cluster,
    }
}

impl Run<'_> {
    fn p(&self, k: usize) -> [f64; 2] {
        self.pts[self.seq[k] as usize]
    }

    /// TLS fit of seq[lo..=hi] (step 5) and its segment between the end projections.
    fn piece(&self, lo: usize, hi: usize) -> Option<Piece> {
        let (line, _) = self.m.fit(lo, hi)?;
        Some(Piece {
            lo,
            hi,
            start_m: line.project(self.p(lo)),
            end_m: line.project(self.p(hi)),
            dir: line.dir,
        })
    }

    /// Drops end points that lie off the line — an isolated return at a grazing face, or
    /// the first points past a corner too close to the end for a break. The line is fitted
    /// to the core (the piece without `window_points` at each end), so end outliers cannot
    /// bend it; from the core outwards, points are kept while within max(`deviation_m`,
    /// 3 × the core's RMS residual) of it. Then fits what is left if it keeps enough points.
    fn trimmed_piece(&self, lo: usize, hi: usize) -> Option<Piece> {
        let w = self.prm.window_points.max(1);
        if hi + 1 < lo + MIN_PIECE_POINTS {
            return None;
        }
        if hi + 1 < lo + 2 * w + MIN_PIECE_POINTS {
            return self.piece(lo, hi); // too short to tell a core from its ends
        }
        let (core_lo, core_hi) = (lo + w, hi - w);
        let (line, rss) = self.m.fit(core_lo, core_hi)?;
        let rms = (rss / (core_hi + 1 - core_lo) as f64).sqrt();
        let tol = self.prm.deviation_m.max(3.0 * rms);
        let on = |k: usize| line.distance_m(self.p(k)) <= tol;
        let mut new_lo = core_lo;
        while new_lo > lo && on(new_lo - 1) {
            new_lo -= 1;
        }
        let mut new_hi = core_hi;
        while new_hi < hi && on(new_hi + 1) {
            new_hi += 1;
        }
        self.piece(new_lo, new_hi)
    }

    /// Step 6 for two adjacent pieces whose facing ends are closer than `merge_distance_m`:
    /// their union, refitted and trimmed, when they are nearly parallel and the union does
    /// not itself meet the break rule (which would undo a bend), or when the shorter is a
    /// scrap under `baseline_m` whose points all lie on the longer one's line (within the
    /// trimming tolerance): its direction is noise, so the angle test cannot judge it.
    fn merged(&self, a: &Piece, b: &Piece) -> Option<Piece> {
        if dist(a.end_m, b.start_m) >= self.prm.merge_distance_m {
            return None;
        }
        let parallel = line_angle(a.dir, b.dir) < self.prm.merge_angle_rad
            && self.break_at(a.lo, b.hi).is_none();
        let (short, long) = if a.len() < b.len() { (a, b) } else { (b, a) };
        let absorbed = || short.len() < self.prm.baseline_m && self.on_line_of(long, short);
        if parallel || absorbed() {
            self.trimmed_piece(a.lo, b.hi)
        } else {
            None
        }
    }

    /// Whether every point of `other` lies within max(`deviation_m`, 3 × RMS residual) of
    /// the line fitted to `piece`.
    fn on_line_of(&self, piece: &Piece, other: &Piece) -> bool {
        let Some((line, rss)) = self.m.fit(piece.lo, piece.hi) else {
            return false;
        };
        let rms = (rss / (piece.hi + 1 - piece.lo) as f64).sqrt();
        let tol = self.prm.deviation_m.max(3.0 * rms);
        (other.lo..=other.hi).all(|k| line.distance_m(self.p(k)) <= tol)
    }
}

impl Piece {
    fn len(&self) -> f64 {
        dist(self.start_m, self.end_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prm() -> SplitParams {
        SplitParams {
            jump_m: 0.4,
            break_angle_rad: 20f64.to_radians(),
            window_points: 3,
            deviation_m: 0.015,
            baseline_m: 0.06,
            merge_angle_rad: 0.1,
            merge_distance_m: 0.2,
        }
    }

    fn run(pts: &[[f64; 2]]) -> Vec<Segment> {
        let seq: Vec<u32> = (0..pts.len() as u32).collect();
        let mut out = Vec::new();
        Splitter::default().cluster_segments(pts, &seq, 7, &prm(), &mut out);
        out
    }

    #[test]
    fn l_corner_gives_two_segments_meeting_at_the_corner() {
        // Along north from (0,0) to (1,0), then along east to (1,1): 21 + 20 points.
        let mut pts: Vec<[f64; 2]> = (0..=20).map(|i| [i as f64 * 0.05, 0.0]).collect();
        pts.extend((1..=20).map(|i| [1.0, i as f64 * 0.05]));
        let s = run(&pts);
        assert_eq!(s.len(), 2, "{s:?}");
        assert!(dist(s[0].end_m, [1.0, 0.0]) < 1e-9 && dist(s[1].start_m, [1.0, 0.0]) < 1e-9);
        assert!(dist(s[0].start_m, [0.0, 0.0]) < 1e-9 && dist(s[1].end_m, [1.0, 1.0]) < 1e-9);
        assert!(s.iter().all(|s| s.cluster == 7));
    }

    #[test]
    fn range_jump_splits_a_straight_run() {
        let mut pts: Vec<[f64; 2]> = (0..10).map(|i| [i as f64 * 0.05, 0.0]).collect();
        pts.extend((0..10).map(|i| [1.0 + i as f64 * 0.05, 0.0]));
        assert_eq!(run(&pts).len(), 2);
    }

    fn kinked(legs_points: usize, step_m: f64, turn_deg: f64) -> Vec<[f64; 2]> {
        let t = turn_deg.to_radians();
        let mut pts: Vec<[f64; 2]> = (0..=legs_points)
            .map(|i| [i as f64 * step_m, 0.0])
            .collect();
        let c = pts[legs_points];
        pts.extend((1..=legs_points).map(|i| {
            let d = i as f64 * step_m;
            [c[0] + d * t.cos(), d * t.sin()]
        }));
        pts
    }

    #[test]
    fn slight_short_bend_is_one_segment() {
        // 3° over 2 × 0.25 m: deviation ≈ 0.5 / 4 · sin 3° = 6.5 mm < 15 mm, turn < 20°.
        assert_eq!(run(&kinked(10, 0.025, 3.0)).len(), 1);
    }

    #[test]
    fn long_kink_below_the_angle_splits_on_deviation() {
        // 10° over 2 × 1 m: below 20°, but it bends 0.25 · 2 · sin 10° = 87 mm from straight.
        let s = run(&kinked(20, 0.05, 10.0));
        assert_eq!(s.len(), 2);
        assert!(dist(s[0].end_m, [1.0, 0.0]) < 1e-9);
    }

    #[test]
    fn a_corner_hidden_by_an_end_hook_still_splits() {
        // A hook (0, −0.2), (0, −0.1) up to the corner (0, 0), a face along north to (1.2, 0),
        // then a face turning 40° for 0.48 m to (1.568, 0.309). The chord from the first
        // point to the last passes 0.190 m from the corner (index 2, inside the end window)
        // and only 0.180 m from the 40° turn at (1.2, 0) (index 32), which must still split.
        let mut pts = vec![[0.0, -0.2], [0.0, -0.1]];
        pts.extend((0..=30).map(|i| [i as f64 * 0.04, 0.0]));
        let (c, s) = (40f64.to_radians().cos(), 40f64.to_radians().sin());
        pts.extend((1..=12).map(|j| [1.2 + 0.04 * j as f64 * c, 0.04 * j as f64 * s]));
        let segs = run(&pts);
        assert_eq!(segs.len(), 2, "{segs:?}");
        // The hook is trimmed; the faces meet at the turn.
        assert!(dist(segs[0].start_m, [0.0, 0.0]) < 1e-9, "{segs:?}");
        assert!(dist(segs[0].end_m, [1.2, 0.0]) < 1e-9 && dist(segs[1].start_m, [1.2, 0.0]) < 1e-9);
        assert!(dist(segs[1].end_m, pts[44]) < 1e-9, "{segs:?}");
    }

    #[test]
    fn lone_points_and_empty_input_give_nothing() {
        assert!(run(&[]).is_empty());
        assert!(run(&[[0.0, 0.0]]).is_empty());
    }
}
