//! MAVLink frames from a byte stream (a UART), read in any split (pure, sans-IO). UDP carries
//! whole frames per datagram ([`super::codec::decode_datagram`]); a serial line does not, so
//! bytes are buffered until a frame is complete by the length its header gives.
//!
//! Frame sizes (MAVLink 2): magic 0xFD, len, incompat flags, compat flags, seq, sys, comp,
//! msgid (3 bytes), payload (len), CRC (2), signature (13 when incompat bit 0 is set);
//! MAVLink 1: magic 0xFE, len, seq, sys, comp, msgid, payload, CRC (2).

use super::codec::{decode_datagram, MavHeader, MavMessage};

const MAGIC_V2: u8 = 0xFD;
const MAGIC_V1: u8 = 0xFE;

/// The stream's buffer and what it skipped.
#[derive(Debug, Default)]
pub struct StreamDecoder {
    buf: Vec<u8>,
    /// Bytes that were not part of a valid frame (line noise, unknown messages, bad CRCs).
    pub skipped_bytes: u64,
}

/// The total length of the frame starting at `b[0]` (a magic byte), once the header is there.
fn frame_len(b: &[u8]) -> Option<usize> {
    match *b.first()? {
        MAGIC_V2 => {
            let (len, incompat) = (usize::from(*b.get(1)?), *b.get(2)?);
            Some(10 + len + 2 + if incompat & 1 == 1 { 13 } else { 0 })
        }
        MAGIC_V1 => Some(6 + usize::from(*b.get(1)?) + 2),
        _ => None,
    }
}

/// Whether `msgs` is the one frame that starts at `b[0]` (and not a frame found further in,
/// after a false start: that one is read when the scan gets there).
fn is_frame_at_start(b: &[u8], msgs: &[(MavHeader, MavMessage)]) -> bool {
    let [(h, _)] = msgs else { return false };
    let at = if b[0] == MAGIC_V2 { 4 } else { 2 };
    b.get(at..at + 3).is_some_and(|ids| {
        ids[0] == h.sequence && u32::from(ids[1]) == h.system_id && ids[2] == h.component_id
    })
}

impl StreamDecoder {
    /// A decoder with nothing buffered.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes bytes as read; appends every message they complete. Never panics; the buffer
    /// never holds more than one frame's worth past a magic byte (a false frame start delays
    /// the frames behind it until that many bytes have come, then they are read).
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<(MavHeader, MavMessage)>) {
        self.buf.extend_from_slice(bytes);
        let mut start = 0;
        loop {
            let rest = &self.buf[start..];
            let Some(i) = rest.iter().position(|&b| b == MAGIC_V2 || b == MAGIC_V1) else {
                self.skipped_bytes += rest.len() as u64;
                start = self.buf.len();
                break;
            };
            self.skipped_bytes += i as u64;
            start += i;
            let rest = &self.buf[start..];
            let Some(n) = frame_len(rest) else { break };
            if rest.len() < n {
                break;
            }
            let msgs = decode_datagram(&rest[..n]);
            if !is_frame_at_start(&rest[..n], &msgs) {
                // Not a frame after all: resynchronize one byte further.
                self.skipped_bytes += 1;
                start += 1;
            } else {
                out.extend(msgs);
                start += n;
            }
        }
        self.buf.drain(..start);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::codec::{self, Framer};

    fn frames() -> Vec<u8> {
        let mut f = Framer::new(1, 1);
        let mut out = Vec::new();
        out.extend(f.frame(&codec::autopilot_heartbeat(0, false)));
        out.extend(f.frame(&codec::local_position(7, [1.0, 2.0, -3.0], [0.0; 3])));
        out.extend(f.frame(&codec::attitude(7, [0.1, 0.2, 0.3], [0.0; 3])));
        out
    }

    #[test]
    fn frames_split_at_every_byte_decode_whole() {
        // GIVEN three frames WHEN fed one byte at a time THEN three messages, nothing skipped.
        let bytes = frames();
        let mut d = StreamDecoder::new();
        let mut out = Vec::new();
        for b in &bytes {
            d.feed(std::slice::from_ref(b), &mut out);
        }
        assert_eq!(out.len(), 3);
        assert_eq!(d.skipped_bytes, 0);
        assert!(matches!(out[1].1, MavMessage::LOCAL_POSITION_NED(_)));
    }

    #[test]
    fn noise_and_a_corrupted_frame_are_skipped_and_counted() {
        // GIVEN noise (with a stray magic byte), a frame with a flipped payload byte, then a
        // good frame WHEN fed in one piece THEN only the good frames come out.
        let good = frames();
        let mut bytes = vec![0x00, 0xFD, 0x03, 0x55];
        let mut bad = good.clone();
        bad[12] ^= 0x40; // inside the first frame's payload: its CRC fails
        bytes.extend(&bad);
        bytes.extend(&good);
        let mut d = StreamDecoder::new();
        let mut out = Vec::new();
        d.feed(&bytes, &mut out);
        assert_eq!(out.len(), 2 + 3, "{out:?}");
        assert!(d.skipped_bytes > 4);
    }
}
