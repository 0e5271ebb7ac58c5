//! Measurement nodes → one [`Scan`] per revolution, split on the start flag.

use super::node::Node;
use crate::perception::Scan;

/// Most nodes kept for one revolution; past it the revolution is dropped (no start flag
/// for that long means the stream is not a scan). The fastest devices give ~3200 per turn.
pub const MAX_NODES_PER_REVOLUTION: usize = 16_384;

/// Collects nodes until the next start flag.
///
/// Angles go out in radians in the sensor frame, clockwise as the device reports them;
/// a node without a return keeps range 0 (an invalid return for perception, DESIGN.md §5).
/// Nodes before the first start flag (a partial revolution) are dropped.
#[derive(Debug, Default)]
pub struct RevolutionAssembler {
    current: Option<Scan>,
    /// Revolutions dropped for exceeding [`MAX_NODES_PER_REVOLUTION`].
    pub overflows: u64,
}

impl RevolutionAssembler {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a node received at `stamp_s` (monotonic, s); returns the revolution it closes.
    /// A revolution's stamp is the receive time of its first node.
    pub fn push(&mut self, node: &Node, stamp_s: f64) -> Option<Scan> {
        let done = if node.start {
            self.current.take()
        } else {
            None
        };
        if node.start && self.current.is_none() {
            self.current = Some(Scan {
                stamp_s,
                angles_rad: Vec::with_capacity(1024),
                ranges_m: Vec::with_capacity(1024),
                quality: Some(Vec::with_capacity(1024)),
            });
        }
        if let Some(scan) = self.current.as_mut() {
            if scan.angles_rad.len() >= MAX_NODES_PER_REVOLUTION {
                self.current = None;
                self.overflows += 1;
            } else {
                scan.angles_rad.push(node.angle_rad());
                scan.ranges_m.push(node.range_m());
                if let Some(q) = scan.quality.as_mut() {
                    q.push(node.quality);
                }
            }
        }
        done.filter(|s| !s.angles_rad.is_empty())
    }

    /// Drops the revolution in progress (after a reconnect or a new scan command).
    pub fn reset(&mut self) {
        self.current = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(angle_deg: u16, mm: u32, start: bool) -> Node {
        Node {
            angle_q6: angle_deg * 64,
            dist_q2: mm * 4,
            quality: 10,
            start,
        }
    }

    #[test]
    fn splits_on_start_and_drops_the_partial_head() {
        let mut a = RevolutionAssembler::new();
        let stream = [
            node(300, 1, false), // before the first start: dropped
            node(0, 1000, true),
            node(90, 0, false), // no return: kept as range 0
            node(180, 2000, false),
            node(1, 1500, true),
        ];
        let scans: Vec<Scan> = stream
            .iter()
            .enumerate()
            .filter_map(|(i, n)| a.push(n, i as f64))
            .collect();
        assert_eq!(scans.len(), 1);
        let s = &scans[0];
        assert_eq!(s.stamp_s, 1.0);
        assert_eq!(s.ranges_m, vec![1.0, 0.0, 2.0]);
        assert!((s.angles_rad[2] - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(s.quality.as_deref(), Some(&[10u8, 10, 10][..]));
    }
}
