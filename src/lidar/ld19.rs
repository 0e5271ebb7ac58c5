//! The LDROBOT LD19 / LD06 protocol (the paper's hardware used an LD19), without I/O.
//!
//! The device streams, unasked, at 230400 baud, 47-byte packets of 12 points:
//! ```text
//! 0      0x54 header
//! 1      0x2C VerLen: version 1 (bits 5..8), 12 points (bits 0..5)
//! 2..4   speed u16 LE, degrees/s
//! 4..6   start angle u16 LE, 0.01°
//! 6..42  12 × { distance u16 LE mm (0 = no return), intensity u8 }
//! 42..44 end angle u16 LE, 0.01°
//! 44..46 timestamp u16 LE, ms (wraps at 30000)
//! 46     CRC8 of bytes 0..46: polynomial 0x4D, initial 0, not reflected
//! ```
//! Point i lies at `start + i·(end − start)/11` (wrapped), clockwise. The decoder turns points
//! into [`Node`]s (angle to Q6, intensity to the 6-bit quality) so the RPLIDAR
//! [`super::rplidar::RevolutionAssembler`] splits revolutions, on the angle wrap.

use super::rplidar::node::{Node, FULL_TURN_Q6};

/// First byte of every packet.
pub const HEADER: u8 = 0x54;
/// Second byte: version 1, 12 points.
pub const VER_LEN: u8 = 0x2C;
/// Bytes per packet, CRC included.
pub const PACKET_SIZE: usize = 47;
/// Points per packet.
pub const POINTS: usize = 12;
/// The line rate, bit/s.
pub const BAUD: u32 = 230_400;

/// CRC8, polynomial 0x4D, initial value 0, MSB first.
pub fn crc8(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |mut c, b| {
        c ^= b;
        for _ in 0..8 {
            c = if c & 0x80 != 0 {
                (c << 1) ^ 0x4D
            } else {
                c << 1
            };
        }
        c
    })
}

/// One decoded packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// Rotation speed, degrees/s.
    pub speed_dps: u16,
    /// Bearing of the first point, 0.01°.
    pub start_cdeg: u16,
    /// Bearing of the last point, 0.01°.
    pub end_cdeg: u16,
    /// The device's timestamp, ms (wraps at 30000).
    pub timestamp_ms: u16,
    /// (distance mm, intensity) per point.
    pub points: [(u16, u8); POINTS],
}

impl Packet {
    /// Decodes 47 bytes; `None` on a wrong header or CRC.
    pub fn decode(b: &[u8; PACKET_SIZE]) -> Option<Packet> {
        if b[0] != HEADER || b[1] != VER_LEN || crc8(&b[..46]) != b[46] {
            return None;
        }
        let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
        let mut points = [(0, 0); POINTS];
        for (i, p) in points.iter_mut().enumerate() {
            *p = (u16_at(6 + 3 * i), b[8 + 3 * i]);
        }
        Some(Packet {
            speed_dps: u16_at(2),
            start_cdeg: u16_at(4),
            end_cdeg: u16_at(42),
            timestamp_ms: u16_at(44),
            points,
        })
    }

    /// The packet's 47 bytes, CRC included.
    pub fn encode(&self) -> [u8; PACKET_SIZE] {
        let mut b = [0u8; PACKET_SIZE];
        b[0] = HEADER;
        b[1] = VER_LEN;
        b[2..4].copy_from_slice(&self.speed_dps.to_le_bytes());
        b[4..6].copy_from_slice(&self.start_cdeg.to_le_bytes());
        for (i, (d, q)) in self.points.iter().enumerate() {
            b[6 + 3 * i..8 + 3 * i].copy_from_slice(&d.to_le_bytes());
            b[8 + 3 * i] = *q;
        }
        b[42..44].copy_from_slice(&self.end_cdeg.to_le_bytes());
        b[44..46].copy_from_slice(&self.timestamp_ms.to_le_bytes());
        b[46] = crc8(&b[..46]);
        b
    }

    /// Point angles, 0.01° in [0, 36000).
    pub fn angles_cdeg(&self) -> [u32; POINTS] {
        let (s, mut e) = (
            u32::from(self.start_cdeg) % 36000,
            u32::from(self.end_cdeg) % 36000,
        );
        if e < s {
            e += 36000;
        }
        let step = f64::from(e - s) / (POINTS - 1) as f64;
        std::array::from_fn(|i| (f64::from(s) + step * i as f64).round() as u32 % 36000)
    }
}

/// Incremental LD19 decoder: resynchronizes on the next `54 2C` after garbage or a bad CRC.
#[derive(Debug, Default)]
pub struct Ld19Decoder {
    buf: Vec<u8>,
    last_q6: Option<u16>,
    /// Bytes skipped while looking for a packet.
    pub skipped_bytes: u64,
}

impl Ld19Decoder {
    /// A decoder with nothing buffered.
    pub fn new() -> Self {
        Self::default()
    }

    /// Decodes `bytes`, appending one node per point; a node is flagged as a revolution
    /// start where the angle falls by more than half a turn.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Node>) {
        self.buf.extend_from_slice(bytes);
        let mut pos = 0;
        while self.buf.len() - pos >= PACKET_SIZE {
            let raw: &[u8; PACKET_SIZE] = self.buf[pos..pos + PACKET_SIZE]
                .try_into()
                .unwrap_or(&[0; PACKET_SIZE]);
            match Packet::decode(raw) {
                Some(p) => {
                    self.nodes(&p, out);
                    pos += PACKET_SIZE;
                }
                None => {
                    self.skipped_bytes += 1;
                    pos += 1;
                }
            }
        }
        self.buf.drain(..pos);
    }

    fn nodes(&mut self, p: &Packet, out: &mut Vec<Node>) {
        for (&(mm, intensity), cdeg) in p.points.iter().zip(p.angles_cdeg()) {
            let q6 = ((cdeg * 64 + 50) / 100).min(u32::from(FULL_TURN_Q6) - 1) as u16;
            let start = self.last_q6.is_some_and(|l| q6 + FULL_TURN_Q6 / 2 < l);
            self.last_q6 = Some(q6);
            out.push(Node {
                angle_q6: q6,
                dist_q2: u32::from(mm) * 4,
                quality: intensity >> 2,
                start,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example packet of LDROBOT's LD06 development manual; its CRC byte (0x50) checks.
    const MANUAL_PACKET: [u8; 47] = [
        0x54, 0x2C, // header, VerLen
        0x68, 0x08, // speed 0x0868 = 2152 °/s
        0xAB, 0x7E, // start 0x7EAB = 32427 → 324.27°
        0xE0, 0x00, 0xE4, // 224 mm, intensity 228
        0xDC, 0x00, 0xE2, 0xD9, 0x00, 0xE5, 0xD5, 0x00, 0xE3, 0xD3, 0x00, 0xE4, 0xD0, 0x00, 0xE9,
        0xCD, 0x00, 0xE4, 0xCA, 0x00, 0xE2, 0xC7, 0x00, 0xE9, 0xC5, 0x00, 0xE5, 0xC2, 0x00, 0xE5,
        0xC0, 0x00, 0xE5, // 192 mm, intensity 229
        0xBE, 0x82, // end 0x82BE = 33470 → 334.70°
        0x3A, 0x1A, // timestamp 6714 ms
        0x50, // CRC8
    ];

    #[test]
    fn crc_table_head_matches_poly_0x4d() {
        assert_eq!([crc8(&[0]), crc8(&[1]), crc8(&[2])], [0x00, 0x4D, 0x9A]);
    }

    #[test]
    fn manual_packet_decodes_to_its_points() {
        let p = Packet::decode(&MANUAL_PACKET).expect("valid");
        assert_eq!(
            (p.speed_dps, p.start_cdeg, p.end_cdeg, p.timestamp_ms),
            (2152, 32427, 33470, 6714)
        );
        let mm: Vec<u16> = p.points.iter().map(|x| x.0).collect();
        assert_eq!(
            mm,
            [224, 220, 217, 213, 211, 208, 205, 202, 199, 197, 194, 192]
        );
        // step (33470 − 32427)/11 = 94.8 cdeg
        assert_eq!(p.angles_cdeg()[1], 32522);
        assert_eq!(p.angles_cdeg()[11], 33470);
        assert_eq!(p.encode(), MANUAL_PACKET);
    }

    #[test]
    fn resyncs_after_garbage_and_bad_crc() {
        let mut bad = MANUAL_PACKET;
        bad[10] ^= 1;
        let mut stream = vec![0x54, 0x2C, 0x00];
        stream.extend(bad);
        stream.extend(MANUAL_PACKET);
        let mut d = Ld19Decoder::new();
        let mut out = Vec::new();
        for c in stream.chunks(5) {
            d.feed(c, &mut out);
        }
        assert_eq!(out.len(), 12);
        assert_eq!(out[0].dist_q2, 224 * 4);
        assert!(d.skipped_bytes >= 3 + 47);
    }
}
