//! Measurement nodes → one [`Scan`] per revolution, only whole ones.
//!
//! A corrupted byte stream yields nodes with random angles and ranges (phantom returns) and
//! random start flags; a revolution assembled naively from it splits into 2–3-point pieces.
//! So the angles, not the flags, decide:
//!
//! * the first revolution starts at the first start flag (the nodes before it are a partial
//!   turn);
//! * each node must step forward from the previous one by at most `max_gap` (modulo a turn).
//!   A node further ahead — or behind — is implausible: held back, and taken only when the
//!   next few nodes follow it (a real jump); a node accepted just before one that falls
//!   between it and its predecessor was the implausible one and is dropped;
//! * a revolution is complete when its accumulated angle covers the turn, whatever the flags
//!   say; a start flag without an angle wrap is not a new revolution, one with a wrap near the
//!   end of the turn closes it;
//! * a complete revolution with fewer than `min_points` measurements, or a gap between
//!   consecutive measurements (the closing one included) larger than `max_gap`, is rejected and
//!   counted: a hole in a scan reads as free space to perception, so it is never planned on.
//!
//! Angles go out in radians in the sensor frame, clockwise as the device reports them; a node
//! without a return keeps range 0 (an invalid return for perception).

use super::node::{Node, FULL_TURN_Q6};
use crate::perception::Scan;

/// Most nodes kept for one revolution; past it the revolution is dropped. The fastest devices
/// give ~3200 per turn.
pub const MAX_NODES_PER_REVOLUTION: usize = 16_384;

/// A node this far behind the last one (Q6, 0.5°) is angular jitter, not disorder.
const JITTER_Q6: u32 = 32;
/// Nodes in a row, each following the one before, that make a jump real.
const RESYNC: usize = 8;

/// What a whole revolution must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrity {
    /// Fewest measurements (returns or not).
    pub min_points: usize,
    /// Largest step between consecutive measurements, Q6 degrees (degrees · 64).
    pub max_gap_q6: u32,
}

impl Integrity {
    /// From `lidar.min_points_per_turn` and `lidar.max_gap_deg`.
    pub fn new(min_points: usize, max_gap_deg: f64) -> Self {
        let q6 = (max_gap_deg.clamp(0.0, 360.0) * 64.0).round() as u32;
        Self {
            min_points: min_points.max(1),
            max_gap_q6: q6.max(1),
        }
    }
}

impl Default for Integrity {
    fn default() -> Self {
        Self::new(100, 10.0)
    }
}

/// What the assembler dropped, and why.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AssemblyStats {
    /// Revolutions delivered.
    pub revolutions: u64,
    /// Revolutions rejected for too few measurements.
    pub too_few_points: u64,
    /// Revolutions rejected for a gap over `max_gap`.
    pub gaps: u64,
    /// Revolutions dropped for exceeding [`MAX_NODES_PER_REVOLUTION`].
    pub overflows: u64,
    /// Nodes dropped as implausible (out of angular order).
    pub implausible_nodes: u64,
    /// Start flags that came without an angle wrap (ignored).
    pub stray_start_flags: u64,
}

/// Why a complete revolution was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rejection {
    /// Fewer measurements than `min_points`.
    TooFewPoints {
        /// Measurements the revolution held.
        points: usize,
    },
    /// An angular gap wider than `max_gap`.
    Gap {
        /// The widest gap, degrees.
        gap_deg: f64,
    },
}

/// Forward angular step from `a` to `b`, Q6 degrees in [0, 360·64).
fn fwd(a: u16, b: u16) -> u32 {
    (u32::from(b) + u32::from(FULL_TURN_Q6) - u32::from(a)) % u32::from(FULL_TURN_Q6)
}

/// Collects nodes into whole revolutions.
#[derive(Debug, Default)]
pub struct RevolutionAssembler {
    limits: Integrity,
    nodes: Vec<Node>,
    started: bool,
    stamp_s: f64,
    /// Accumulated forward angle of `nodes`, Q6.
    progress_q6: u32,
    /// Nodes too far from the last accepted one, waiting for more to confirm them.
    pending: Vec<(Node, f64)>,
    /// What was delivered and dropped so far.
    pub stats: AssemblyStats,
    last_rejection: Option<Rejection>,
}

impl RevolutionAssembler {
    /// With the default limits (100 measurements, 10° gap).
    pub fn new() -> Self {
        Self::with_limits(Integrity::default())
    }

    /// With the given integrity checks.
    pub fn with_limits(limits: Integrity) -> Self {
        Self {
            limits,
            ..Self::default()
        }
    }

    /// Why the last complete revolution was rejected (taken: None after the call).
    pub fn take_rejection(&mut self) -> Option<Rejection> {
        self.last_rejection.take()
    }

    /// Adds a node received at `stamp_s` (monotonic, s); returns the whole revolution it
    /// completes, if any. A revolution's stamp is the receive time of its first node.
    pub fn push(&mut self, node: &Node, stamp_s: f64) -> Option<Scan> {
        if node.angle_q6 >= FULL_TURN_Q6 {
            self.stats.implausible_nodes += 1;
            return None;
        }
        if !self.started {
            if node.start {
                self.started = true;
                self.begin(node, stamp_s);
            }
            return None;
        }
        let Some(last) = self.nodes.last().copied() else {
            self.begin(node, stamp_s);
            return None;
        };
        let step = fwd(last.angle_q6, node.angle_q6);
        let back = u32::from(FULL_TURN_Q6) - step;
        if back <= JITTER_Q6 {
            // A hair behind the last (interpolated capsule angles): the same place. Its step
            // back comes off the progress, which the next node's step from here adds again:
            // counted as no progress instead, every such node made the revolution look longer
            // than its angles, and it closed early, its last degrees left to the next one.
            self.progress_q6 = self.progress_q6.saturating_sub(back);
            return self.advance(node, 0, stamp_s);
        }
        if step <= self.limits.max_gap_q6 {
            self.stats.implausible_nodes += self.pending.len() as u64;
            self.pending.clear();
            return self.advance(node, step, stamp_s);
        }
        if self.last_was_outlier(node) {
            let outlier = self.nodes.pop().expect("a last node");
            self.stats.implausible_nodes += 1;
            let back = self
                .nodes
                .last()
                .map_or(0, |p| fwd(p.angle_q6, outlier.angle_q6));
            self.progress_q6 -= back;
            let prev = *self.nodes.last().expect("a node before the outlier");
            return self.advance(node, fwd(prev.angle_q6, node.angle_q6), stamp_s);
        }
        self.hold_back(*node, stamp_s)
    }

    /// A node far from the last accepted one joins the held-back track; [`RESYNC`] nodes in a
    /// row that follow each other are a real jump (the track is taken, and the revolution
    /// will show the gap). Garbage rarely makes such a run.
    fn hold_back(&mut self, node: Node, stamp_s: f64) -> Option<Scan> {
        let follows = self
            .pending
            .last()
            .is_some_and(|(p, _)| fwd(p.angle_q6, node.angle_q6) <= self.limits.max_gap_q6);
        if !follows {
            self.stats.implausible_nodes += self.pending.len() as u64;
            self.pending.clear();
        }
        self.pending.push((node, stamp_s));
        if self.pending.len() < RESYNC {
            return None;
        }
        let mut done = None;
        for (n, t) in std::mem::take(&mut self.pending) {
            let step = step_from(&self.nodes, &n);
            done = done.or(self.advance(&n, step, t));
        }
        done
    }

    /// Whether the last accepted node is the implausible one: `node` lies between the one
    /// before it and it.
    fn last_was_outlier(&self, node: &Node) -> bool {
        let n = self.nodes.len();
        if n < 2 {
            return false;
        }
        let (prev, last) = (self.nodes[n - 2], self.nodes[n - 1]);
        let to_node = fwd(prev.angle_q6, node.angle_q6);
        to_node <= self.limits.max_gap_q6 && to_node < fwd(prev.angle_q6, last.angle_q6)
    }

    /// Accepts `node` `step` ahead of the last; closes the revolution when the turn is covered
    /// or a start flag comes with the wrap.
    fn advance(&mut self, node: &Node, step: u32, stamp_s: f64) -> Option<Scan> {
        let turn = u32::from(FULL_TURN_Q6);
        let covered = self.progress_q6 + step >= turn;
        let wrapped = self
            .nodes
            .last()
            .is_some_and(|l| node.angle_q6 < l.angle_q6);
        let flag_closes =
            node.start && wrapped && self.progress_q6 + self.limits.max_gap_q6 >= turn;
        if node.start && !flag_closes && !covered {
            self.stats.stray_start_flags += 1;
        }
        if covered || flag_closes {
            let done = self.close();
            self.begin(node, stamp_s);
            return done;
        }
        if self.nodes.len() >= MAX_NODES_PER_REVOLUTION {
            self.stats.overflows += 1;
            self.begin(node, stamp_s);
            return None;
        }
        self.progress_q6 += step;
        self.nodes.push(*node);
        None
    }

    fn begin(&mut self, node: &Node, stamp_s: f64) {
        self.nodes.clear();
        self.nodes.push(*node);
        self.progress_q6 = 0;
        self.stamp_s = stamp_s;
    }

    /// The finished revolution, when it passes the integrity checks.
    fn close(&mut self) -> Option<Scan> {
        let n = self.nodes.len();
        let closing = match (self.nodes.first(), self.nodes.last()) {
            (Some(a), Some(b)) => fwd(b.angle_q6, a.angle_q6),
            _ => 0,
        };
        // The progress is exact, jitter included, and a revolution closes once it covers the
        // turn, so its last node never lies past its first: the closing step needs no jitter
        // allowance (one would read a revolution of almost no progress as closed).
        let step = |a: &Node, b: &Node| {
            let f = fwd(a.angle_q6, b.angle_q6);
            if u32::from(FULL_TURN_Q6) - f <= JITTER_Q6 {
                0
            } else {
                f
            }
        };
        let widest = self
            .nodes
            .windows(2)
            .map(|w| step(&w[0], &w[1]))
            .chain([closing])
            .max()
            .unwrap_or(0);
        let rejection = if n < self.limits.min_points {
            self.stats.too_few_points += 1;
            Some(Rejection::TooFewPoints { points: n })
        } else if widest > self.limits.max_gap_q6 {
            self.stats.gaps += 1;
            Some(Rejection::Gap {
                gap_deg: f64::from(widest) / 64.0,
            })
        } else {
            None
        };
        if rejection.is_some() {
            self.last_rejection = rejection;
            return None;
        }
        self.stats.revolutions += 1;
        Some(Scan {
            stamp_s: self.stamp_s,
            angles_rad: self.nodes.iter().map(Node::angle_rad).collect(),
            ranges_m: self.nodes.iter().map(Node::range_m).collect(),
            quality: Some(self.nodes.iter().map(|n| n.quality).collect()),
        })
    }

    /// Drops the revolution in progress (after a reconnect or a new scan command).
    pub fn reset(&mut self) {
        self.nodes.clear();
        self.started = false;
        self.pending.clear();
        self.progress_q6 = 0;
    }
}

/// The forward step from the last of `nodes` to `n` (0 for the first).
fn step_from(nodes: &[Node], n: &Node) -> u32 {
    nodes.last().map_or(0, |l| fwd(l.angle_q6, n.angle_q6))
}

#[cfg(test)]
mod tests;
