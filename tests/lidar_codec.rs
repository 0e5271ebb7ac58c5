//! Golden byte streams and property tests for the RPLIDAR decoder (issue 7).
//!
//! The first stream is assembled by hand from Slamtec's protocol document (LR001), one comment
//! per byte; the others are made by the crate's encoder and checked against the points they
//! were made from.

use morphoplan::lidar::rplidar::capsule::{Capsule, DENSE_SAMPLES, EXPRESS_SAMPLES};
use morphoplan::lidar::rplidar::{
    AnswerType, Decoder, Descriptor, Event, Health, HealthStatus, Node, RequestDecoder,
    RevolutionAssembler,
};
use proptest::prelude::*;

fn decode_all(bytes: &[u8]) -> (Vec<Event>, Decoder) {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    d.feed(bytes, &mut out);
    (out, d)
}

fn nodes(events: &[Event]) -> Vec<Node> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Node(n) => Some(*n),
            _ => None,
        })
        .collect()
}

#[rustfmt::skip]
const HAND_STREAM: [u8; 38] = [
    // GET_HEALTH response descriptor
    0xA5, // sync 1
    0x5A, // sync 2
    0x03, // length bits 0..8: 3 bytes
    0x00, // length bits 8..16
    0x00, // length bits 16..24
    0x00, // length bits 24..30 = 0, send mode bits 30..32 = 0 (single)
    0x06, // answer type: device health
    // health payload
    0x00, // status 0 = good
    0x00, // error code low byte
    0x00, // error code high byte
    // SCAN response descriptor
    0xA5, // sync 1
    0x5A, // sync 2
    0x05, // length: 5-byte nodes
    0x00, // length
    0x00, // length
    0x40, // send mode 1 (multiple) in bits 30..32 → 0x40 in the last length byte
    0x81, // answer type: measurement
    // node 1: start of a revolution, quality 15, 0.0°, 1000 mm
    0x3D, // quality 15 << 2 = 0x3C | !S 0 << 1 | S 1
    0x01, // angle_q6 bits 0..7 = 0 << 1 | check bit 1
    0x00, // angle_q6 bits 7..15 = 0
    0xA0, // distance_q2 = 1000 mm · 4 = 4000 = 0x0FA0, low byte
    0x0F, // high byte
    // node 2: quality 47, 90.0° (angle_q6 = 5760 = 0x1680), 2500 mm
    0xBE, // quality 47 << 2 = 0xBC | !S 1 << 1 | S 0
    0x01, // (0x1680 & 0x7F) = 0 << 1 | check bit 1
    0x2D, // 0x1680 >> 7 = 0x2D
    0x10, // distance_q2 = 2500 · 4 = 10000 = 0x2710, low byte
    0x27, // high byte
    // one byte of line noise: S = !S = 1 is no node, the decoder slides past it
    0xFF,
    // node 3: quality 0, 180.5° (angle_q6 = 11552 = 0x2D20), no return
    0x02, // quality 0 | !S 1 << 1 | S 0
    0x41, // (0x2D20 & 0x7F) = 0x20 << 1 = 0x40 | check bit 1
    0x5A, // 0x2D20 >> 7 = 0x5A
    0x00, // distance 0: no valid return
    0x00, //
    // node 4: start of the next revolution, quality 10, 0.25° (angle_q6 = 16), 500 mm
    0x29, // quality 10 << 2 = 0x28 | !S 0 | S 1
    0x21, // 16 << 1 = 0x20 | check bit 1
    0x00, // 16 >> 7 = 0
    0xD0, // distance_q2 = 500 · 4 = 2000 = 0x07D0, low byte
    0x07, // high byte
];

#[test]
fn hand_assembled_stream_decodes_to_known_points() {
    let (events, d) = decode_all(&HAND_STREAM);
    assert_eq!(
        events[..3],
        [
            Event::Descriptor(Descriptor::single(3, AnswerType::DevHealth)),
            Event::Health(Health {
                status: HealthStatus::Good,
                error_code: 0
            }),
            Event::Descriptor(Descriptor::multiple(5, AnswerType::Measurement)),
        ]
    );
    let got: Vec<(u16, u32, u8, bool)> = nodes(&events)
        .iter()
        .map(|n| (n.angle_q6, n.dist_q2, n.quality, n.start))
        .collect();
    assert_eq!(
        got,
        vec![
            (0, 4000, 15, true),
            (5760, 10000, 47, false),
            (11552, 0, 0, false),
            (16, 2000, 10, true)
        ]
    );
    assert_eq!(d.stats.skipped_bytes, 1);

    // Three nodes a turn, up to 180° apart: loose integrity limits for this hand-made stream.
    let mut asm =
        RevolutionAssembler::with_limits(morphoplan::lidar::rplidar::Integrity::new(3, 200.0));
    let scans: Vec<_> = nodes(&events)
        .iter()
        .filter_map(|n| asm.push(n, 0.0))
        .collect();
    assert_eq!(scans.len(), 1);
    assert_eq!(scans[0].ranges_m, vec![1.0, 2.5, 0.0]);
    let deg: Vec<f64> = scans[0].angles_rad.iter().map(|a| a.to_degrees()).collect();
    assert!(
        (deg[1] - 90.0).abs() < 1e-9 && (deg[2] - 180.5).abs() < 1e-9,
        "{deg:?}"
    );
}

/// Capsules for an evenly spread revolution of `per_turn` samples starting at 0°, `turns`
/// times round; sample i has distance `mm(i)`. Returns the bytes and the expected nodes.
fn capsule_stream(dense: bool, per_turn: usize, turns: usize) -> (Vec<u8>, Vec<(u16, u32)>) {
    let n = if dense {
        DENSE_SAMPLES
    } else {
        EXPRESS_SAMPLES
    };
    let total = per_turn * turns;
    let angle_q6 = |i: usize| ((i % per_turn) * 360 * 64 / per_turn) as u16;
    let mm = |i: usize| 200 + (i * 37 % 3000) as u16;
    let answer = if dense {
        AnswerType::DenseCapsuled
    } else {
        AnswerType::Capsuled
    };
    let mut bytes = Descriptor::multiple(84, answer).encode().to_vec();
    for k in 0..total / n {
        let c = Capsule {
            start_angle_q6: angle_q6(k * n),
            new_scan: k == 0,
            distances_mm: (k * n..(k + 1) * n).map(mm).collect(),
            offsets_q3: if dense { vec![] } else { vec![0; n] },
        };
        bytes.extend(if dense {
            c.encode_dense()
        } else {
            c.encode_express()
        });
    }
    // Every capsule but the last decodes (the last waits for its successor).
    let expect = (0..total - n)
        .map(|i| (angle_q6(i), u32::from(mm(i)) * 4))
        .collect();
    (bytes, expect)
}

#[test]
fn encoder_made_express_and_dense_streams_decode_to_their_points() {
    for dense in [false, true] {
        // 640 samples a turn: both 32 and 40 divide it, and 360·64/640 = 36 Q6 exactly.
        let (bytes, expect) = capsule_stream(dense, 640, 3);
        let (events, d) = decode_all(&bytes);
        let got: Vec<(u16, u32)> = nodes(&events)
            .iter()
            .map(|n| (n.angle_q6, n.dist_q2))
            .collect();
        assert_eq!(got, expect, "dense = {dense}");
        assert_eq!(d.stats.skipped_bytes, 0);
        let starts = nodes(&events).iter().filter(|n| n.start).count();
        // Wraps after the first turn are flagged; the stream's first sample has no predecessor.
        assert_eq!(starts, 2, "dense = {dense}");
    }
}

fn standard_stream(points: &[(u16, u16)]) -> (Vec<u8>, Vec<Node>) {
    let mut bytes = Descriptor::multiple(5, AnswerType::Measurement)
        .encode()
        .to_vec();
    let nodes: Vec<Node> = points
        .iter()
        .enumerate()
        .map(|(i, &(a, d))| Node {
            angle_q6: a,
            dist_q2: u32::from(d),
            quality: (i % 64) as u8,
            start: i % 50 == 0,
        })
        .collect();
    for n in &nodes {
        bytes.extend(n.encode_standard());
    }
    (bytes, nodes)
}

fn split_feed(bytes: &[u8], cuts: &[usize]) -> Vec<Event> {
    let mut d = Decoder::new();
    let mut out = Vec::new();
    let mut at = 0;
    for &c in cuts {
        let c = (at + c).min(bytes.len());
        d.feed(&bytes[at..c], &mut out);
        at = c;
    }
    d.feed(&bytes[at..], &mut out);
    out
}

fn descriptor_prefix() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        Just(vec![]),
        Just(
            Descriptor::multiple(5, AnswerType::Measurement)
                .encode()
                .to_vec()
        ),
        Just(
            Descriptor::multiple(84, AnswerType::Capsuled)
                .encode()
                .to_vec()
        ),
        Just(
            Descriptor::multiple(84, AnswerType::DenseCapsuled)
                .encode()
                .to_vec()
        ),
        Just(
            Descriptor::single(20, AnswerType::DevInfo)
                .encode()
                .to_vec()
        ),
        Just(
            Descriptor::single(4, AnswerType::LidarConf)
                .encode()
                .to_vec()
        ),
    ]
}

proptest! {
    #[test]
    fn garbage_never_panics(prefix in descriptor_prefix(), junk in prop::collection::vec(any::<u8>(), 0..3000),
                            cuts in prop::collection::vec(0usize..300, 0..20)) {
        let mut bytes = prefix;
        bytes.extend(junk);
        let _ = split_feed(&bytes, &cuts);
        let _ = RequestDecoder::new().feed(&bytes);
    }

    #[test]
    fn any_split_gives_the_same_events(points in prop::collection::vec((0u16..23040, any::<u16>()), 1..200),
                                       cuts in prop::collection::vec(0usize..40, 0..30)) {
        let (bytes, _) = standard_stream(&points);
        prop_assert_eq!(split_feed(&bytes, &cuts), decode_all(&bytes).0);
    }

    #[test]
    fn standard_stream_resyncs_after_garbage(points in prop::collection::vec((0u16..23040, any::<u16>()), 60..120),
                                             junk in prop::collection::vec(any::<u8>(), 1..100),
                                             at in 0usize..40) {
        let (bytes, expect) = standard_stream(&points);
        let cut = 7 + at * 5 + 2; // inside node `at`
        let mut noisy = bytes[..cut].to_vec();
        noisy.extend(&junk);
        noisy.extend(&bytes[cut..]);
        let got = nodes(&decode_all(&noisy).0);
        // After at most 10 frames the decoder is aligned again: the last 10 nodes come out.
        prop_assert!(got.len() >= 10);
        prop_assert_eq!(&got[got.len() - 10..], &expect[expect.len() - 10..]);
    }

    #[test]
    fn truncated_stream_decodes_a_prefix(cut in 0usize..4000, dense in any::<bool>()) {
        let (bytes, _) = capsule_stream(dense, 640, 2);
        let full = nodes(&decode_all(&bytes).0);
        let part = nodes(&decode_all(&bytes[..cut.min(bytes.len())]).0);
        prop_assert_eq!(&full[..part.len()], &part[..]);
    }

    #[test]
    fn corrupted_capsule_is_dropped_and_the_stream_resyncs(at in 8usize..1000, flip in 1u8..=255,
                                                           junk in prop::collection::vec(any::<u8>(), 0..50),
                                                           dense in any::<bool>()) {
        let (bytes, expect) = capsule_stream(dense, 640, 2);
        // Damage from byte 7 on: the capsules (a damaged descriptor leaves the stream's type
        // unknown; the transport restarts the scan when no revolution comes).
        let mut bad = bytes[..at].to_vec();
        bad[at - 1] ^= flip;
        bad.extend(&junk);
        bad.extend(&bytes[at..]);
        let got: Vec<(u16, u32)> = nodes(&decode_all(&bad).0).iter().map(|n| (n.angle_q6, n.dist_q2)).collect();
        // The damage sits in capsule ≤ 11; capsules from 14 on decode exactly as before.
        let from = 14 * if dense { DENSE_SAMPLES } else { EXPRESS_SAMPLES };
        let keep = expect.len() - from;
        prop_assert!(got.len() >= keep);
        prop_assert_eq!(&got[got.len() - keep..], &expect[from..]);
    }
}

/// Standard nodes whose bytes cannot pass for a node when read out of step, so the decoder is
/// back in step exactly one node after a corrupted one. A 5-byte window starting at byte
/// 1, 2, 3 or 4 of a node has, as its byte 1, byte 2 (angle_q6 >> 7), byte 3 or byte 4 (the
/// distance bytes) of that node or byte 0 of the next; C must be 1 there. Even angle_q6 >> 7,
/// even distance bytes and non-start nodes (byte 0 bit 0 = S = 0) make every such window fail.
fn standard_nodes_that_resync_at_once(count: usize) -> Vec<(u16, u16)> {
    (0..count)
        .map(|i| {
            let angle = ((2 * i) % 180) as u16 * 128 + (i % 128) as u16; // angle_q6 >> 7 even
            let dist = (0x0202 + 0x0404 * (i % 60)) as u16; // both bytes even
            (angle, dist)
        })
        .collect()
}

#[test]
fn a_corrupted_standard_node_is_dropped_counted_and_every_other_node_arrives() {
    let points = standard_nodes_that_resync_at_once(60);
    // standard_stream sets S on node 0 only among these (i % 50 == 0 for i = 0 and 50):
    // keep the corrupted node and the next away from them.
    for (what, byte, mask) in [("check bit C", 1usize, 0x01u8), ("S = !S", 0, 0x01)] {
        for j in [1usize, 17, 48] {
            let (mut bytes, sent) = standard_stream(&points);
            let at = Descriptor::SIZE + j * Node::SIZE + byte;
            bytes[at] ^= mask;
            assert_eq!(
                Node::decode_standard(&bytes[at - byte..][..5].try_into().unwrap()),
                None
            );
            let (events, d) = decode_all(&bytes);
            let mut want = sent.clone();
            want.remove(j);
            assert_eq!(nodes(&events), want, "{what} broken in node {j}");
            assert_eq!(d.stats.dropped_nodes, 1, "{what} broken in node {j}");
            assert_eq!(
                d.stats.skipped_bytes,
                Node::SIZE as u64,
                "{what} in node {j}"
            );
        }
    }
}

#[test]
fn a_corrupted_capsule_is_dropped_counted_and_every_other_node_arrives() {
    for dense in [false, true] {
        let n = if dense {
            DENSE_SAMPLES
        } else {
            EXPRESS_SAMPLES
        };
        let (good, expect) = capsule_stream(dense, 640, 2);
        let capsules = (good.len() - Descriptor::SIZE) / 84;
        // A distance byte (checksum fails), or the sync nibble of byte 0 (0xA → 0xE).
        for (what, offset, mask, bad_sums) in
            [("distance", 40usize, 0x10u8, 1u64), ("sync", 0, 0x40, 0)]
        {
            for j in [0usize, 1, 7, capsules - 2] {
                let mut bytes = good.clone();
                bytes[Descriptor::SIZE + j * 84 + offset] ^= mask;
                let (events, d) = decode_all(&bytes);
                let got: Vec<(u16, u32)> = nodes(&events)
                    .iter()
                    .map(|n| (n.angle_q6, n.dist_q2))
                    .collect();
                // Capsule j is lost, and capsule j − 1 with it: its samples spread up to
                // capsule j's start angle. Every other capsule decodes as before.
                let lost = j.saturating_sub(1) * n..(j + 1) * n;
                let want: Vec<(u16, u32)> = expect
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !lost.contains(i))
                    .map(|(_, p)| *p)
                    .collect();
                let ctx = format!("dense {dense}, {what} of capsule {j} corrupted");
                assert_eq!(got, want, "{ctx}");
                assert_eq!(d.stats.bad_checksums, bad_sums, "{ctx}");
                assert_eq!(d.stats.dropped_nodes, lost.len() as u64, "{ctx}");
                assert_eq!(d.stats.skipped_bytes, 84, "{ctx}");
            }
        }
    }
}

#[test]
fn a_clean_stream_drops_nothing() {
    for dense in [false, true] {
        let (bytes, expect) = capsule_stream(dense, 640, 2);
        let (events, d) = decode_all(&bytes);
        assert_eq!(nodes(&events).len(), expect.len());
        assert_eq!(d.stats, Default::default(), "dense {dense}");
    }
    let (bytes, sent) = standard_stream(&standard_nodes_that_resync_at_once(60));
    let (events, d) = decode_all(&bytes);
    assert_eq!(nodes(&events), sent);
    assert_eq!(d.stats, Default::default());
}

#[test]
fn a_reset_drops_a_half_received_stream_and_waits_for_the_next_descriptor() {
    // GIVEN a measurement stream cut off two bytes into a node (a request was just sent)
    let (first, _) = standard_stream(&[(100, 400), (200, 800)]);
    let mut d = Decoder::new();
    assert_eq!(d.stream(), None, "no descriptor yet");
    let mut out = Vec::new();
    d.feed(&first[..first.len() - 3], &mut out);
    let desc = Descriptor::multiple(5, AnswerType::Measurement);
    assert_eq!(d.stream(), Some(desc), "decoding a measurement stream");
    assert_eq!(nodes(&out).len(), 1);
    // WHEN the decoder is reset and the device answers with a new stream
    d.reset();
    assert_eq!(d.stream(), None, "waiting for a descriptor after the reset");
    let (second, sent) = standard_stream(&[(1000, 1200), (2000, 1600), (3000, 2000)]);
    let mut out = Vec::new();
    d.feed(&second, &mut out);
    // THEN exactly the new stream's nodes arrive: the old stream's two bytes are gone (kept,
    // they would shift every node of the new stream), and nothing was counted as dropped
    assert_eq!(nodes(&out), sent);
    assert_eq!(d.stats, Default::default(), "{:?}", d.stats);
    assert_eq!(d.stream(), Some(desc));
}

#[test]
fn garbage_without_a_sync_is_counted_byte_for_byte_and_a_trailing_a5_is_kept() {
    // GIVEN 300 bytes that hold no A5 5A sync, the last one an A5
    let mut garbage: Vec<u8> = (0..299u32).map(|i| (i * 7 % 0xA5) as u8).collect();
    assert!(!garbage.contains(&0xA5));
    garbage.push(0xA5);
    let mut d = Decoder::new();
    let mut out = Vec::new();
    // WHEN they come in two reads
    d.feed(&garbage[..150], &mut out);
    d.feed(&garbage[150..], &mut out);
    // THEN nothing is decoded and every byte but the trailing A5 is counted as skipped
    assert!(out.is_empty(), "{out:?}");
    assert_eq!(d.stats.skipped_bytes, 299);
    // AND the A5 starts the descriptor that follows
    let (stream, sent) = standard_stream(&[(640, 1000)]);
    assert_eq!(stream[0], 0xA5);
    d.feed(&stream[1..], &mut out);
    assert_eq!(nodes(&out), sent);
    assert_eq!(d.stats.skipped_bytes, 299);
}

#[test]
fn a_single_response_too_short_for_its_type_is_passed_raw_and_counted() {
    // GIVEN two GET_HEALTH answers of 2 bytes (a health answer is 3), then a good one
    let mut bytes = Vec::new();
    for _ in 0..2 {
        bytes.extend(Descriptor::single(2, AnswerType::DevHealth).encode());
        bytes.extend([0x00, 0x00]);
    }
    let good = Health {
        status: HealthStatus::Warning,
        error_code: 0x1234,
    };
    bytes.extend(Descriptor::single(3, AnswerType::DevHealth).encode());
    bytes.extend(good.encode());
    let (events, d) = decode_all(&bytes);
    // THEN each short one is a raw response, counted; the good one decodes
    let raw = Event::Response {
        answer: AnswerType::DevHealth,
        payload: vec![0, 0],
    };
    let answers: Vec<&Event> = events
        .iter()
        .filter(|e| !matches!(e, Event::Descriptor(_)))
        .collect();
    assert_eq!(answers, [&raw, &raw, &Event::Health(good)], "{events:?}");
    assert_eq!(d.stats.bad_responses, 2);
    assert_eq!(d.stats.skipped_bytes, 0);
}

#[test]
fn a_stream_descriptor_with_the_wrong_frame_size_is_garbage_and_a_single_one_is_not() {
    // A measurement stream's frames have its type's size: 5, 84 (express and dense), 132
    // (ultra). A descriptor claiming another size is garbage that happens to hold a sync: it
    // is skipped, and the stream that follows decodes as if it were not there.
    let (stream, sent) = standard_stream(&[(640, 1000), (1280, 2000), (1920, 3000)]);
    for (answer, len) in [
        (AnswerType::Measurement, 6),
        (AnswerType::Capsuled, 80),
        (AnswerType::DenseCapsuled, 5),
        (AnswerType::UltraCapsuled, 84),
    ] {
        let mut bytes = Descriptor::multiple(len, answer).encode().to_vec();
        bytes.extend(&stream);
        let (events, d) = decode_all(&bytes);
        assert_eq!(nodes(&events), sent, "{answer:?} {len}");
        let descriptors: Vec<&Event> = events
            .iter()
            .filter(|e| matches!(e, Event::Descriptor(_)))
            .collect();
        assert_eq!(descriptors.len(), 1, "{answer:?} {len}: {events:?}");
        assert!(d.stats.skipped_bytes > 0, "{answer:?} {len}");
    }
    // A single response of any length up to the bound is plausible, even an empty one.
    let mut bytes = Descriptor::single(0, AnswerType::Other(0x42))
        .encode()
        .to_vec();
    bytes.extend(&stream);
    let (events, d) = decode_all(&bytes);
    let empty = Event::Response {
        answer: AnswerType::Other(0x42),
        payload: vec![],
    };
    assert!(events.contains(&empty), "{events:?}");
    assert_eq!(nodes(&events), sent);
    assert_eq!(d.stats.skipped_bytes, 0);
}
