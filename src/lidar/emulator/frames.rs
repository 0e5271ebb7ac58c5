//! The emulator's measurement stream: revolutions → nodes → standard nodes or capsules.

use crate::lidar::rplidar::capsule::{Capsule, CAPSULE_SIZE, DENSE_SAMPLES, EXPRESS_SAMPLES};
use crate::lidar::rplidar::node::{Node, FULL_TURN_Q6};
use crate::perception::Scan;
use std::collections::VecDeque;

/// What a scan command streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamKind {
    /// SCAN: 5-byte nodes (answer type 0x81).
    Standard,
    /// EXPRESS_SCAN legacy capsules (0x82).
    Express,
    /// EXPRESS_SCAN dense capsules (0x85).
    Dense,
}

impl StreamKind {
    /// Samples per frame (node or capsule).
    pub fn samples_per_frame(self) -> usize {
        match self {
            StreamKind::Standard => 1,
            StreamKind::Express => EXPRESS_SAMPLES,
            StreamKind::Dense => DENSE_SAMPLES,
        }
    }
}

/// One revolution as device nodes: angles wrapped into [0°, 360°), sorted, the first one
/// flagged as the start. Invalid returns (NaN, ≤ 0, ∞, beyond 16383 mm in Q2) go out as 0.
pub fn revolution_nodes(scan: &Scan) -> Vec<Node> {
    let mut nodes: Vec<Node> = scan
        .angles_rad
        .iter()
        .zip(&scan.ranges_m)
        .enumerate()
        .map(|(i, (&a, &r))| {
            let q6 = (a.to_degrees() * 64.0)
                .round()
                .rem_euclid(f64::from(FULL_TURN_Q6));
            let mm_q2 = if r.is_finite() && r > 0.0 {
                (r * 4000.0).round()
            } else {
                0.0
            };
            let dist_q2 = if mm_q2 <= f64::from(u16::MAX) {
                mm_q2 as u32
            } else {
                0
            };
            let quality = scan.quality.as_ref().and_then(|q| q.get(i).copied());
            Node {
                angle_q6: (q6 as u16).min(FULL_TURN_Q6 - 1),
                dist_q2,
                quality: if dist_q2 == 0 {
                    0
                } else {
                    quality.unwrap_or(47).min(63)
                },
                start: false,
            }
        })
        .collect();
    nodes.sort_by_key(|n| n.angle_q6);
    if let Some(first) = nodes.first_mut() {
        first.start = true;
    }
    nodes
}

/// An endless node stream: the queued revolutions in order, the last one repeated (the
/// motor keeps turning), framed in the selected kind.
#[derive(Debug, Default)]
pub struct FrameStream {
    queue: VecDeque<Vec<Node>>,
    current: Vec<Node>,
    index: usize,
    lookahead: VecDeque<Node>,
    first_capsule: bool,
}

impl FrameStream {
    /// Queues a revolution to play after the ones already queued.
    pub fn push_revolution(&mut self, scan: &Scan) {
        let nodes = revolution_nodes(scan);
        if !nodes.is_empty() {
            self.queue.push_back(nodes);
        }
    }

    /// Revolutions queued and not yet started.
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// Samples of the current revolution not yet framed.
    pub fn remaining(&self) -> usize {
        self.current.len().saturating_sub(self.index) + self.lookahead.len()
    }

    /// Restarts framing (a new scan command): the next frame begins a revolution.
    pub fn restart(&mut self) {
        self.lookahead.clear();
        self.index = self.current.len();
        self.first_capsule = true;
    }

    fn next_node(&mut self) -> Option<Node> {
        if self.index >= self.current.len() {
            if let Some(next) = self.queue.pop_front() {
                self.current = next;
            }
            self.index = 0;
        }
        let n = self.current.get(self.index).copied();
        self.index += 1;
        n
    }

    fn fill(&mut self, n: usize) -> bool {
        while self.lookahead.len() < n {
            match self.next_node() {
                Some(node) => self.lookahead.push_back(node),
                None => return false,
            }
        }
        true
    }

    /// Appends one frame of `kind` to `out`; false when there is nothing to stream yet.
    pub fn next_frame(&mut self, kind: StreamKind, out: &mut Vec<u8>) -> bool {
        let n = kind.samples_per_frame();
        // A capsule needs the next capsule's first angle to place its samples.
        let need = if kind == StreamKind::Standard {
            1
        } else {
            n + 1
        };
        if !self.fill(need) {
            return false;
        }
        let group: Vec<Node> = self.lookahead.drain(..n).collect();
        match kind {
            StreamKind::Standard => out.extend(group[0].encode_standard()),
            _ => {
                let next_q6 = self.lookahead.front().map_or(0, |n| n.angle_q6);
                out.extend(self.capsule(kind, &group, next_q6));
            }
        }
        true
    }

    fn capsule(&mut self, kind: StreamKind, group: &[Node], next_q6: u16) -> [u8; CAPSULE_SIZE] {
        let mut c = Capsule {
            start_angle_q6: group[0].angle_q6,
            new_scan: std::mem::take(&mut self.first_capsule),
            distances_mm: group.iter().map(|n| ((n.dist_q2 + 2) / 4) as u16).collect(),
            offsets_q3: Vec::new(),
        };
        if kind == StreamKind::Express {
            let angles: Vec<u16> = group.iter().map(|n| n.angle_q6).collect();
            c.fit_offsets(next_q6, &angles);
            c.encode_express()
        } else {
            c.encode_dense()
        }
    }
}
