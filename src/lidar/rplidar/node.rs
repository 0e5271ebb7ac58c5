//! One measurement and the standard SCAN node (answer type 0x81).
//!
//! Standard node, 5 bytes:
//! ```text
//! byte 0: bit 0 S (start of a new revolution), bit 1 !S, bits 2..8 quality (6 bit)
//! byte 1: bit 0 C (check bit, always 1), bits 1..8 angle_q6 bits 0..7
//! byte 2: angle_q6 bits 7..15          angle = angle_q6 / 64 degrees, clockwise
//! byte 3..5: distance_q2 u16 LE        distance = distance_q2 / 4 mm, 0 = no return
//! ```

/// Full circle in Q6 degrees (360 · 64).
pub const FULL_TURN_Q6: u16 = 360 * 64;

/// One measurement as the device reports it, in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Node {
    /// Bearing, degrees · 64, clockwise seen from above, in [0, 360 · 64).
    pub angle_q6: u16,
    /// Distance, mm · 4; 0 means no valid return.
    pub dist_q2: u32,
    /// Quality 0..=63 (capsule modes report 47 for a return, 0 without).
    pub quality: u8,
    /// First node of a new revolution.
    pub start: bool,
}

impl Node {
    /// Encoded size of a standard node, bytes.
    pub const SIZE: usize = 5;

    /// Bearing, rad, clockwise in the sensor frame.
    pub fn angle_rad(&self) -> f64 {
        (f64::from(self.angle_q6) / 64.0).to_radians()
    }

    /// Range, m; 0 for no return.
    pub fn range_m(&self) -> f64 {
        f64::from(self.dist_q2) / 4000.0
    }

    /// Decodes a standard node; `None` when the S/!S pair, the check bit or the angle range
    /// say these 5 bytes are not a node (the decoder then slides by one byte).
    pub fn decode_standard(b: &[u8; 5]) -> Option<Node> {
        let s = b[0] & 1;
        let not_s = (b[0] >> 1) & 1;
        if s == not_s || b[1] & 1 != 1 {
            return None;
        }
        let angle_q6 = (u16::from(b[1]) >> 1) | (u16::from(b[2]) << 7);
        if angle_q6 >= FULL_TURN_Q6 {
            return None;
        }
        Some(Node {
            angle_q6,
            dist_q2: u32::from(u16::from_le_bytes([b[3], b[4]])),
            quality: b[0] >> 2,
            start: s == 1,
        })
    }

    /// Encodes a standard node; quality is cut to 6 bits, angle to 15, distance to 16.
    pub fn encode_standard(&self) -> [u8; 5] {
        let s = u8::from(self.start);
        let angle = self.angle_q6 & 0x7FFF;
        let dist = self.dist_q2.min(u32::from(u16::MAX)) as u16;
        let d = dist.to_le_bytes();
        [
            (self.quality & 0x3F) << 2 | (s ^ 1) << 1 | s,
            ((angle & 0x7F) as u8) << 1 | 1,
            (angle >> 7) as u8,
            d[0],
            d[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_node_roundtrip() {
        let n = Node {
            angle_q6: 12345,
            dist_q2: 4 * 1500,
            quality: 15,
            start: true,
        };
        assert_eq!(Node::decode_standard(&n.encode_standard()), Some(n));
        assert!((n.range_m() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn bad_check_bits_are_rejected() {
        // S = !S = 1.
        assert_eq!(Node::decode_standard(&[0x03, 0x01, 0, 0, 0]), None);
        // C = 0.
        assert_eq!(Node::decode_standard(&[0x02, 0x00, 0, 0, 0]), None);
        // angle_q6 = 0x7FFF > 360·64.
        assert_eq!(Node::decode_standard(&[0x02, 0xFF, 0xFF, 0, 0]), None);
    }
}
