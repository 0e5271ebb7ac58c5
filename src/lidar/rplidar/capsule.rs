//! EXPRESS_SCAN capsules: legacy (answer type 0x82) and dense (0x85), 84 bytes each.
//!
//! Common header:
//! ```text
//! byte 0: 0xA in bits 4..8, checksum bits 0..4     checksum = XOR of bytes 2..84
//! byte 1: 0x5 in bits 4..8, checksum bits 4..8 in bits 0..4
//! byte 2..4: u16 LE: bits 0..15 start_angle_q6, bit 15 S (first capsule after the command)
//! ```
//! Legacy body: 16 cabins of 5 bytes, two samples each:
//! ```text
//! u16 LE d1: bits 2..16 distance 1 (mm), bits 0..2 = bits 4..6 of dθ1
//! u16 LE d2: bits 2..16 distance 2 (mm), bits 0..2 = bits 4..6 of dθ2
//! u8: bits 0..4 = bits 0..4 of dθ1, bits 4..8 = bits 0..4 of dθ2    dθ: Q3 degrees, 6 bit
//! ```
//! Dense body: 40 × u16 LE distance (mm).
//!
//! A capsule's samples are spread evenly from its own start angle to the *next* capsule's,
//! so capsule k decodes when capsule k + 1 arrives. Sample i of a legacy capsule lies at
//! `ω_k + i·Δ/32 − dθ_i`, of a dense one at `ω_k + i·Δ/40`, where Δ is the angle from ω_k to
//! ω_{k+1} (wrapped into [0, 360)). Computed in Q16 degrees like Slamtec's SDK. Capsules
//! carry no per-sample start flag: [`CapsulePairer`] sets it where the angle wraps past 0°.

use super::node::{Node, FULL_TURN_Q6};

/// Capsule size, bytes.
pub const CAPSULE_SIZE: usize = 84;
/// Samples per legacy capsule.
pub const EXPRESS_SAMPLES: usize = 32;
/// Samples per dense capsule.
pub const DENSE_SAMPLES: usize = 40;
/// Quality reported for a capsule sample with a return (the SDK's 0x2F).
pub const CAPSULE_QUALITY: u8 = 0x2F;

const FULL_TURN_Q16: i64 = 360 << 16;

/// A capsule's header and samples, before the next capsule fixes its angles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Capsule {
    /// Start angle ω, Q6 degrees (15 bits).
    pub start_angle_q6: u16,
    /// S: first capsule after the scan command.
    pub new_scan: bool,
    /// Distances, mm (14 bits in legacy, 16 in dense): 32 or 40 of them.
    pub distances_mm: Vec<u16>,
    /// dθ per sample, Q3 degrees (6 bits); empty for dense capsules.
    pub offsets_q3: Vec<u8>,
}

/// Why 84 bytes are not a capsule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CapsuleFault {
    /// Sync nibbles 0xA / 0x5 missing: not aligned on a capsule.
    Sync,
    /// Sync nibbles fine, XOR checksum wrong: corrupted.
    Checksum,
}

fn xor(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, b| a ^ b)
}

/// Checks sync nibbles and checksum of an 84-byte frame.
pub fn check(b: &[u8; CAPSULE_SIZE]) -> Result<(), CapsuleFault> {
    if b[0] >> 4 != 0xA || b[1] >> 4 != 0x5 {
        return Err(CapsuleFault::Sync);
    }
    let sum = (b[0] & 0x0F) | (b[1] & 0x0F) << 4;
    if xor(&b[2..]) != sum {
        return Err(CapsuleFault::Checksum);
    }
    Ok(())
}

fn header(b: &[u8; CAPSULE_SIZE]) -> (u16, bool) {
    let w = u16::from_le_bytes([b[2], b[3]]);
    (w & 0x7FFF, w & 0x8000 != 0)
}

fn seal(b: &mut [u8; CAPSULE_SIZE], start_angle_q6: u16, new_scan: bool) {
    let w = (start_angle_q6 & 0x7FFF) | if new_scan { 0x8000 } else { 0 };
    b[2..4].copy_from_slice(&w.to_le_bytes());
    let sum = xor(&b[2..]);
    b[0] = 0xA0 | (sum & 0x0F);
    b[1] = 0x50 | (sum >> 4);
}

impl Capsule {
    /// Parses a checked legacy capsule.
    pub fn parse_express(b: &[u8; CAPSULE_SIZE]) -> Capsule {
        let (start_angle_q6, new_scan) = header(b);
        let mut distances_mm = Vec::with_capacity(EXPRESS_SAMPLES);
        let mut offsets_q3 = Vec::with_capacity(EXPRESS_SAMPLES);
        for cabin in b[4..].chunks_exact(5) {
            let d1 = u16::from_le_bytes([cabin[0], cabin[1]]);
            let d2 = u16::from_le_bytes([cabin[2], cabin[3]]);
            distances_mm.extend([d1 >> 2, d2 >> 2]);
            offsets_q3.push((cabin[4] & 0x0F) | ((d1 & 0x3) as u8) << 4);
            offsets_q3.push((cabin[4] >> 4) | ((d2 & 0x3) as u8) << 4);
        }
        Capsule {
            start_angle_q6,
            new_scan,
            distances_mm,
            offsets_q3,
        }
    }

    /// Parses a checked dense capsule.
    pub fn parse_dense(b: &[u8; CAPSULE_SIZE]) -> Capsule {
        let (start_angle_q6, new_scan) = header(b);
        let distances_mm = b[4..]
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect();
        Capsule {
            start_angle_q6,
            new_scan,
            distances_mm,
            offsets_q3: Vec::new(),
        }
    }

    /// Encodes as a legacy capsule; missing samples are 0 (no return), distances are cut to
    /// 14 bits and offsets to 6.
    pub fn encode_express(&self) -> [u8; CAPSULE_SIZE] {
        let mut b = [0u8; CAPSULE_SIZE];
        let d = |i: usize| self.distances_mm.get(i).copied().unwrap_or(0).min(0x3FFF);
        let o = |i: usize| self.offsets_q3.get(i).copied().unwrap_or(0) & 0x3F;
        for (c, cabin) in b[4..].chunks_exact_mut(5).enumerate() {
            let (i, j) = (2 * c, 2 * c + 1);
            let d1 = d(i) << 2 | u16::from(o(i) >> 4);
            let d2 = d(j) << 2 | u16::from(o(j) >> 4);
            cabin[..2].copy_from_slice(&d1.to_le_bytes());
            cabin[2..4].copy_from_slice(&d2.to_le_bytes());
            cabin[4] = (o(i) & 0x0F) | (o(j) & 0x0F) << 4;
        }
        seal(&mut b, self.start_angle_q6, self.new_scan);
        b
    }

    /// Encodes as a dense capsule; missing samples are 0.
    pub fn encode_dense(&self) -> [u8; CAPSULE_SIZE] {
        let mut b = [0u8; CAPSULE_SIZE];
        for (i, c) in b[4..].chunks_exact_mut(2).enumerate() {
            let d = self.distances_mm.get(i).copied().unwrap_or(0);
            c.copy_from_slice(&d.to_le_bytes());
        }
        seal(&mut b, self.start_angle_q6, self.new_scan);
        b
    }

    /// The samples of `self`, spread up to `next_start_q6` (the next capsule's ω), appended
    /// to `out` without start flags.
    pub fn nodes(&self, next_start_q6: u16, out: &mut Vec<Node>) {
        let n = self.distances_mm.len().max(1) as i64;
        let (a0, a1) = (i64::from(self.start_angle_q6), i64::from(next_start_q6));
        let mut diff_q16 = (a1 - a0) << 10;
        if diff_q16 < 0 {
            diff_q16 += FULL_TURN_Q16;
        }
        let inc_q16 = diff_q16 / n;
        let mut cur_q16 = a0 << 10;
        for (i, &mm) in self.distances_mm.iter().enumerate() {
            let offset_q16 = i64::from(self.offsets_q3.get(i).copied().unwrap_or(0)) << 13;
            // In [0, a full turn): rem_euclid keeps it below FULL_TURN_Q16 = FULL_TURN_Q6 << 10.
            let angle_q6 = ((cur_q16 - offset_q16).rem_euclid(FULL_TURN_Q16) >> 10) as u16;
            out.push(Node {
                angle_q6,
                dist_q2: u32::from(mm) << 2,
                quality: if mm > 0 { CAPSULE_QUALITY } else { 0 },
                start: false,
            });
            cur_q16 += inc_q16;
        }
    }

    /// Offsets dθ (Q3) that place sample i at `angles_q6[i]` given this capsule's start and
    /// the next one's, clamped to what 6 unsigned bits carry (0 … 7.875°).
    pub fn fit_offsets(&mut self, next_start_q6: u16, angles_q6: &[u16]) {
        let n = self.distances_mm.len().max(1) as i64;
        let mut diff_q16 = (i64::from(next_start_q6) - i64::from(self.start_angle_q6)) << 10;
        if diff_q16 < 0 {
            diff_q16 += FULL_TURN_Q16;
        }
        let inc_q16 = diff_q16 / n;
        let base = i64::from(self.start_angle_q6) << 10;
        self.offsets_q3 = angles_q6
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let nominal = base + i as i64 * inc_q16;
                let mut d = (nominal - (i64::from(a) << 10)).rem_euclid(FULL_TURN_Q16);
                if d > FULL_TURN_Q16 / 2 {
                    d -= FULL_TURN_Q16;
                }
                ((d + (1 << 12)) >> 13).clamp(0, 63) as u8
            })
            .collect();
    }
}

/// Pairs consecutive capsules: capsule k's nodes come out when capsule k + 1 arrives.
#[derive(Debug, Default)]
pub struct CapsulePairer {
    prev: Option<Capsule>,
    last_angle_q6: Option<u16>,
}

impl CapsulePairer {
    /// Accepts the next capsule, appending the previous one's nodes to `out`. A capsule with
    /// S set starts over (its predecessor belongs to an earlier scan command).
    pub fn push(&mut self, c: Capsule, out: &mut Vec<Node>) {
        if let Some(p) = self.prev.take() {
            if !c.new_scan {
                let first = out.len();
                p.nodes(c.start_angle_q6, out);
                self.flag_wraps(&mut out[first..]);
            }
        }
        self.prev = Some(c);
    }

    /// Marks the first sample of each revolution: where the angle falls by more than half
    /// a turn (dθ may move neighbours back by a few degrees; that is no wrap).
    fn flag_wraps(&mut self, nodes: &mut [Node]) {
        for n in nodes {
            if let Some(last) = self.last_angle_q6 {
                n.start = n.angle_q6 + FULL_TURN_Q6 / 2 < last;
            }
            self.last_angle_q6 = Some(n.angle_q6);
        }
    }

    /// Forgets the pending capsule (after corruption or a new command).
    pub fn reset(&mut self) {
        self.prev = None;
        self.last_angle_q6 = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn capsule(start: u16, base_mm: u16, n: usize) -> Capsule {
        Capsule {
            start_angle_q6: start,
            new_scan: false,
            distances_mm: (0..n as u16).map(|i| base_mm + i).collect(),
            offsets_q3: vec![0; if n == EXPRESS_SAMPLES { n } else { 0 }],
        }
    }

    #[test]
    fn express_encode_parse_roundtrip_and_checksum() {
        let mut c = capsule(100 * 64, 1000, EXPRESS_SAMPLES);
        // Offsets whose high bits ride in the distance words, for a cabin's first sample and
        // its second.
        c.offsets_q3[2] = 0x35;
        c.offsets_q3[3] = 0x2B;
        let b = c.encode_express();
        assert_eq!(check(&b), Ok(()));
        assert_eq!(Capsule::parse_express(&b), c);
        let mut bad = b;
        bad[40] ^= 0x10;
        assert_eq!(check(&bad), Err(CapsuleFault::Checksum));
    }

    #[test]
    fn express_angles_spread_to_next_start() {
        // GIVEN ω_k = 10°, ω_k+1 = 14°: WHEN decoded THEN sample i sits at 10 + i·4/32 deg.
        // Sample 5 has no return (distance 0): it carries no quality.
        let mut c = capsule(10 * 64, 500, EXPRESS_SAMPLES);
        c.distances_mm[5] = 0;
        let mut out = Vec::new();
        c.nodes(14 * 64, &mut out);
        assert_eq!(out.len(), 32);
        for (i, n) in out.iter().enumerate() {
            assert_eq!(n.angle_q6, 10 * 64 + (i as u16) * 8, "sample {i}");
            let mm = if i == 5 { 0 } else { 500 + i as u16 };
            assert_eq!(n.dist_q2, u32::from(mm) * 4);
            let quality = if i == 5 { 0 } else { CAPSULE_QUALITY };
            assert_eq!(n.quality, quality, "sample {i}");
        }
    }

    #[test]
    fn a_capsule_whose_successor_starts_at_its_own_angle_spans_nothing_not_a_full_turn() {
        // GIVEN ω_k = ω_k+1 = 90° (a stalled head): its samples stay at 90°, they are not
        // spread round the whole turn as a ring of returns at every angle
        let c = capsule(90 * 64, 800, DENSE_SAMPLES);
        let mut out = Vec::new();
        c.nodes(90 * 64, &mut out);
        assert_eq!(out.len(), DENSE_SAMPLES);
        assert!(out.iter().all(|n| n.angle_q6 == 90 * 64), "{out:?}");
    }

    #[test]
    fn dense_pairs_wrap_and_flag_the_first_sample_past_zero() {
        // ω_k = 359°, ω_k+1 = 1.5° (Δ = 2.5°, 1/16° per sample): sample 16 lands on 0°.
        let c = capsule(359 * 64, 700, DENSE_SAMPLES);
        let b = c.encode_dense();
        assert_eq!(check(&b), Ok(()));
        let parsed = Capsule::parse_dense(&b);
        let next = capsule(96, 0, DENSE_SAMPLES);
        let mut out = Vec::new();
        let mut pairer = CapsulePairer::default();
        pairer.push(parsed, &mut out);
        pairer.push(next, &mut out);
        let starts: Vec<usize> = (0..40).filter(|&i| out[i].start).collect();
        assert_eq!(starts, vec![16]);
        assert_eq!(out[16].angle_q6, 0);
        assert_eq!(out[15].angle_q6, 360 * 64 - 4);
    }

    #[test]
    fn fitted_offsets_round_to_the_nearest_eighth_across_the_wrap_and_on_a_stalled_head() {
        // GIVEN ω_k = 358°, ω_k+1 = 2° (1/8° per sample across 0°), every sample 5/64° earlier
        // than the even spread THEN dθ = 0.625 rounds to 1 (Q3)
        let mut c = capsule(358 * 64, 900, EXPRESS_SAMPLES);
        let full = 360 * 64;
        let angles: Vec<u16> = (0..32).map(|i| (358 * 64 + i * 8 - 5) % full).collect();
        c.fit_offsets(2 * 64, &angles);
        assert!(c.offsets_q3.iter().all(|&o| o == 1), "{:?}", c.offsets_q3);
        // GIVEN the next capsule at the same angle (a stalled head) and every sample 1° back
        // THEN dθ = 8 for all: no spread round the turn
        let angles = vec![89 * 64; 32];
        c.start_angle_q6 = 90 * 64;
        c.fit_offsets(90 * 64, &angles);
        assert!(c.offsets_q3.iter().all(|&o| o == 8), "{:?}", c.offsets_q3);
    }

    #[test]
    fn a_sample_its_offset_moves_back_past_its_neighbour_starts_no_revolution() {
        // GIVEN ω = 10°, then 14°: sample 1 moved back 2° by its offset (to 8.125°, before
        // sample 0 at 10°)
        let mut c = capsule(10 * 64, 600, EXPRESS_SAMPLES);
        c.offsets_q3[1] = 16;
        let mut pairer = CapsulePairer::default();
        let mut out = Vec::new();
        pairer.push(c, &mut out);
        pairer.push(capsule(14 * 64, 600, EXPRESS_SAMPLES), &mut out);
        // THEN that is no wrap: no sample starts a revolution
        assert_eq!(out.len(), EXPRESS_SAMPLES);
        assert!(out[1].angle_q6 < out[0].angle_q6, "test set-up: {out:?}");
        assert!(out.iter().all(|n| !n.start), "{out:?}");
    }

    #[test]
    fn fitted_offsets_move_samples_back() {
        let mut c = capsule(20 * 64, 900, EXPRESS_SAMPLES);
        // Every sample 1° earlier than the even spread: dθ = 8 in Q3.
        let angles: Vec<u16> = (0..32).map(|i| 19 * 64 + i * 8).collect();
        c.fit_offsets(24 * 64, &angles);
        assert!(c.offsets_q3.iter().all(|&o| o == 8));
        let mut out = Vec::new();
        c.nodes(24 * 64, &mut out);
        let got: Vec<u16> = out.iter().map(|n| n.angle_q6).collect();
        assert_eq!(got, angles);
    }
}
