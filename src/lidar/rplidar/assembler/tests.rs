use super::*;

fn node(angle_deg: f64, mm: u32, start: bool) -> Node {
    Node {
        angle_q6: (angle_deg * 64.0).round() as u16 % FULL_TURN_Q6,
        dist_q2: mm * 4,
        quality: 10,
        start,
    }
}

/// `turns` clean turns of `n` nodes each, the first of each flagged; range = 1000 + index mm.
fn turns(n: usize, turns: usize) -> Vec<Node> {
    (0..turns * n)
        .map(|k| {
            node(
                (k % n) as f64 * 360.0 / n as f64,
                1000 + (k % n) as u32,
                k % n == 0,
            )
        })
        .collect()
}

fn feed(a: &mut RevolutionAssembler, nodes: &[Node]) -> Vec<Scan> {
    nodes
        .iter()
        .enumerate()
        .filter_map(|(i, n)| a.push(n, i as f64))
        .collect()
}

fn loose() -> Integrity {
    Integrity::new(3, 200.0)
}

#[test]
fn splits_on_the_turn_and_drops_the_partial_head() {
    let mut a = RevolutionAssembler::with_limits(loose());
    let stream = [
        node(300.0, 1, false), // before the first start: dropped
        node(0.0, 1000, true),
        node(90.0, 0, false), // no return: kept as range 0
        node(180.0, 2000, false),
        node(270.0, 1200, false),
        node(1.0, 1500, true),
    ];
    let scans = feed(&mut a, &stream);
    assert_eq!(scans.len(), 1);
    let s = &scans[0];
    assert_eq!(s.stamp_s, 1.0);
    assert_eq!(s.ranges_m, vec![1.0, 0.0, 2.0, 1.2]);
    assert!((s.angles_rad[2] - std::f64::consts::PI).abs() < 1e-12);
    assert_eq!(s.quality.as_deref(), Some(&[10u8, 10, 10, 10][..]));
}

#[test]
fn a_start_flag_without_a_wrap_is_not_a_new_revolution() {
    // GIVEN two clean turns of 360 nodes with a stray start flag at 120° in the first
    let mut stream = turns(360, 3);
    stream[120].start = true;
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    // THEN two whole revolutions (the third is still open), the flag counted
    assert_eq!(scans.len(), 2);
    assert!(scans.iter().all(|s| s.ranges_m.len() == 360));
    assert_eq!(a.stats.stray_start_flags, 1);
}

#[test]
fn a_revolution_is_complete_when_its_angles_cover_the_turn_without_a_flag() {
    // GIVEN turns whose start flags (after the first) were lost
    let mut stream = turns(200, 3);
    for n in stream.iter_mut().skip(1) {
        n.start = false;
    }
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    assert_eq!(scans.len(), 2);
    assert!(scans.iter().all(|s| s.ranges_m.len() == 200));
}

#[test]
fn implausible_nodes_are_dropped_and_the_turn_stays_whole() {
    // GIVEN a clean turn with a phantom 5° ahead (within the gap) and one 180° away
    let clean = turns(360, 2);
    let mut stream = clean[..100].to_vec();
    stream.push(node(104.0, 110, false)); // phantom at 0.11 m, just ahead
    stream.extend_from_slice(&clean[100..200]);
    stream.push(node(20.0, 110, true)); // phantom far away, with a start flag
    stream.extend_from_slice(&clean[200..]);
    stream.push(node(0.5, 1000, true));
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    let first = &scans[0];
    assert_eq!(first.ranges_m.len(), 360);
    assert!(
        first.ranges_m.iter().all(|&r| r >= 1.0),
        "a phantom got through"
    );
    assert_eq!(a.stats.implausible_nodes, 2);
}

#[test]
fn a_gap_or_too_few_points_rejects_the_revolution_and_is_counted() {
    // GIVEN a turn missing 20° of nodes, then a turn of 60 nodes (6° apart)
    let mut stream: Vec<Node> = turns(360, 1)
        .into_iter()
        .filter(|n| !(3200..4480).contains(&n.angle_q6))
        .collect();
    stream.extend(turns(60, 1));
    stream.extend(turns(360, 1));
    let mut a = RevolutionAssembler::new();
    assert!(feed(&mut a, &stream).is_empty());
    assert_eq!(
        (a.stats.gaps, a.stats.too_few_points),
        (1, 1),
        "{:?}",
        a.stats
    );
    assert_eq!(
        a.take_rejection(),
        Some(Rejection::TooFewPoints { points: 60 })
    );
}

#[test]
fn a_corrupted_byte_stream_gives_only_whole_revolutions() {
    // GIVEN the emulator's standard-node stream of 40 turns with 2 % of the bytes replaced
    // (byte-level: each node is 5 bytes, so ~10 % of the nodes are hit)
    use crate::lidar::emulator::frames::{revolution_nodes, FrameStream, StreamKind};
    use crate::lidar::rplidar::{Decoder, Event};
    let scan = Scan {
        stamp_s: 0.0,
        angles_rad: (0..400)
            .map(|i| f64::from(i) * std::f64::consts::TAU / 400.0)
            .collect(),
        ranges_m: (0..400).map(|i| 1.0 + f64::from(i) * 0.001).collect(),
        quality: None,
    };
    let truth = revolution_nodes(&scan);
    let mut fs = FrameStream::default();
    fs.push_revolution(&scan);
    let d = crate::lidar::rplidar::Descriptor::multiple(
        5,
        crate::lidar::rplidar::AnswerType::Measurement,
    );
    let mut bytes = d.encode().to_vec();
    for _ in 0..400 * 40 {
        fs.next_frame(StreamKind::Standard, &mut bytes);
    }
    let mut rng = crate::sim::Rng::new(7);
    for b in bytes.iter_mut().skip(7) {
        if rng.uniform() < 0.02 {
            *b = (rng.uniform() * 256.0) as u8;
        }
    }
    let mut events = Vec::new();
    Decoder::new().feed(&bytes, &mut events);
    let mut a = RevolutionAssembler::new();
    let mut scans = Vec::new();
    for e in &events {
        if let Event::Node(n) = e {
            scans.extend(a.push(n, 0.0));
        }
    }
    // THEN revolutions come out, each whole, and hardly any return is a phantom: out of
    // angular order (no true node within 1°) or nearer than any wall (the walls are ≥ 1 m
    // away). A corrupted distance at a true angle cannot be told from a true one: standard
    // nodes carry no checksum, so only ~5 % of those (the ones below 0.9 m) count here.
    assert!(
        scans.len() >= 10,
        "{} revolutions, {:?}",
        scans.len(),
        a.stats
    );
    let mut phantoms = 0;
    for s in &scans {
        assert!(s.ranges_m.len() >= 100);
        for (ang, r) in s.angles_rad.iter().zip(&s.ranges_m) {
            let q6 = (ang.to_degrees() * 64.0).round() as i64;
            let on_the_turn = truth
                .iter()
                .any(|t| (i64::from(t.angle_q6) - q6).abs() <= 64);
            phantoms += usize::from(!on_the_turn || (*r > 0.0 && *r < 0.9));
        }
    }
    let total: usize = scans.iter().map(|s| s.ranges_m.len()).sum();
    assert!(
        phantoms * 200 < total,
        "{phantoms} phantoms in {total}, {:?}",
        a.stats
    );
    assert!(a.stats.implausible_nodes > 100, "{:?}", a.stats);
}

#[test]
fn a_node_past_a_full_turn_is_dropped_and_counted_and_the_turn_stays_whole() {
    let mut a = RevolutionAssembler::with_limits(loose());
    let mut stream = turns(360, 2);
    // Angles of 360° and more cannot come from the device: two of them, mid-turn.
    let past = |q6: u16| Node {
        angle_q6: q6,
        dist_q2: 4 * 7777,
        quality: 10,
        start: false,
    };
    stream.insert(100, past(FULL_TURN_Q6));
    stream.insert(200, past(u16::MAX));
    let scans = feed(&mut a, &stream);
    assert_eq!(a.stats.implausible_nodes, 2);
    assert_eq!(scans.len(), 1);
    assert_eq!(scans[0].ranges_m.len(), 360);
    assert!(scans[0].ranges_m.iter().all(|r| (r - 7.777).abs() > 1e-9));
}

/// Jitter must not add up: counted as no progress, 36 nodes 0.25° behind made a turn's
/// angles look 9° longer, and each revolution closed 9° early.
#[test]
fn a_node_a_hair_behind_the_last_is_jitter_kept_in_place_not_disorder() {
    let mut a = RevolutionAssembler::with_limits(loose());
    let mut stream = turns(360, 3);
    // Every tenth node 0.25° behind the one before it (interpolated capsule angles).
    for k in (5..stream.len()).step_by(10) {
        let prev = stream[k - 1].angle_q6;
        stream[k].angle_q6 = (prev + FULL_TURN_Q6 - 16) % FULL_TURN_Q6;
    }
    let scans = feed(&mut a, &stream);
    assert_eq!(a.stats.implausible_nodes, 0, "{:?}", a.stats);
    // Two whole turns, each closed by the next turn's start and flag, none early.
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    assert_eq!(a.stats.stray_start_flags, 0, "{:?}", a.stats);
    for s in &scans {
        assert_eq!(s.ranges_m.len(), 360);
        assert_eq!(
            s.ranges_m[0], 1.0,
            "a revolution starts at the turn's first node"
        );
    }
}

#[test]
fn far_phantoms_that_do_not_follow_each_other_are_each_dropped_and_counted() {
    // GIVEN a clean turn with two far phantoms in a row, 180° and 40° apart from each other
    let clean = turns(360, 2);
    let mut stream = clean[..100].to_vec();
    stream.push(node(280.0, 110, false));
    stream.push(node(320.0, 110, false));
    stream.extend_from_slice(&clean[100..]);
    stream.push(node(0.5, 1000, true));
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    assert_eq!(a.stats.implausible_nodes, 2, "{:?}", a.stats);
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    assert!(scans.iter().all(|s| s.ranges_m.iter().all(|&r| r >= 1.0)));
}

#[test]
fn a_jump_is_taken_on_its_eighth_node_in_a_row() {
    let mut a = RevolutionAssembler::new();
    let clean = turns(360, 1);
    feed(&mut a, &clean[..100]);
    // Nodes 1° apart from 200° on: the eighth makes the jump real.
    for i in 0..RESYNC {
        assert!(a.push(&node(200.0 + i as f64, 3000, false), 1.0).is_none());
        let taken = a.pending.is_empty();
        assert_eq!(taken, i + 1 == RESYNC, "after {} nodes", i + 1);
    }
    assert_eq!(a.nodes.last().map(|n| n.angle_q6), Some(207 * 64));
}

#[test]
fn a_phantom_right_after_a_revolution_s_first_node_is_the_outlier() {
    // GIVEN a turn whose second node is a phantom 5° ahead, the third back at 1°
    let clean = turns(360, 2);
    let mut stream = vec![clean[0]];
    stream.push(node(5.0, 110, false));
    stream.extend_from_slice(&clean[1..]);
    stream.push(node(0.5, 1000, true));
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    assert_eq!(a.stats.implausible_nodes, 1, "{:?}", a.stats);
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    assert_eq!(scans[0].ranges_m.len(), 360);
    assert!(
        scans[0].ranges_m.iter().all(|&r| r >= 1.0),
        "the phantom got through"
    );
}

#[test]
fn a_start_flag_with_the_wrap_closes_a_turn_just_short_of_full() {
    // GIVEN revolutions flagged at 2°, nodes 1° apart to 354°, the next flag at 1°
    let turn = |first: f64| -> Vec<Node> {
        (0..353)
            .map(|i| node(first + i as f64, 1000 + i, i == 0))
            .collect()
    };
    let mut stream = turn(2.0);
    stream.extend(turn(1.0));
    stream.extend(turn(1.0));
    let mut a = RevolutionAssembler::with_limits(Integrity::new(100, 10.0));
    let scans = feed(&mut a, &stream);
    // The flag at 1° closes the first (352° of progress, within the 10° gap of the turn).
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    assert_eq!(scans[0].ranges_m.len(), 353);
    assert!((scans[0].angles_rad[0] - 2f64.to_radians()).abs() < 1e-9);
    assert!((scans[1].angles_rad[0] - 1f64.to_radians()).abs() < 1e-9);
    assert_eq!(a.stats.stray_start_flags, 0, "{:?}", a.stats);
}

#[test]
fn a_start_flag_on_a_jittered_node_mid_turn_is_stray() {
    let mut stream = turns(360, 3);
    // A node 0.25° behind the one before it, flagged, half-way round the second turn.
    let prev = stream[539].angle_q6;
    stream[540].angle_q6 = prev - 16;
    stream[540].start = true;
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &stream);
    assert_eq!(scans.len(), 2, "{:?}", a.stats);
    assert!(scans.iter().all(|s| s.ranges_m.len() == 360));
    assert_eq!(a.stats.stray_start_flags, 1, "{:?}", a.stats);
}

#[test]
fn a_turn_missing_its_last_degrees_is_rejected_for_its_closing_gap() {
    // GIVEN turns whose nodes stop at 339°, each closed by the next turn's 0°
    let tail_less = |turns_n: usize| -> Vec<Node> {
        turns(360, turns_n)
            .into_iter()
            .filter(|n| n.angle_q6 < 340 * 64)
            .collect()
    };
    let mut a = RevolutionAssembler::new();
    let scans = feed(&mut a, &tail_less(3));
    // The 21° from the last node round to the first would read as free space.
    assert!(scans.is_empty(), "{:?}", a.stats);
    assert_eq!(a.stats.gaps, 2, "{:?}", a.stats);
    assert_eq!(a.stats.revolutions, 0);
    assert_eq!(a.take_rejection(), Some(Rejection::Gap { gap_deg: 21.0 }));
}

#[test]
fn a_reset_drops_the_revolution_in_progress_and_waits_for_a_start_flag() {
    let clean = turns(360, 3);
    let mut a = RevolutionAssembler::with_limits(loose());
    // Half a turn, then a reconnect: the other half and the next turns.
    feed(&mut a, &clean[..180]);
    a.reset();
    let scans = feed(&mut a, &clean[180..]);
    // The second half of the first turn comes before any start flag: it is dropped, not
    // joined to the half before the reset.
    assert_eq!(scans.len(), 1, "{:?}", a.stats);
    assert_eq!(scans[0].ranges_m[0], 1.0);
    assert_eq!(scans[0].ranges_m.len(), 360);
    assert_eq!(a.stats.revolutions, 1);
}

#[test]
fn a_stalled_head_overflows_the_revolution_and_is_counted() {
    // GIVEN a start, then a head stalled at 90°: the same angle for 1.2 revolutions' worth
    // of the largest one kept
    let mut stream = vec![node(0.0, 1000, true)];
    stream.extend(std::iter::repeat_n(
        node(90.0, 1000, false),
        MAX_NODES_PER_REVOLUTION * 6 / 5,
    ));
    let mut a = RevolutionAssembler::with_limits(loose());
    assert!(feed(&mut a, &stream).is_empty());
    assert_eq!(a.stats.overflows, 1, "{:?}", a.stats);
    assert_eq!(a.stats.revolutions, 0);
    // What is kept after the overflow is a new revolution in progress, not the old one.
    assert!(
        a.nodes.len() < MAX_NODES_PER_REVOLUTION / 4,
        "{}",
        a.nodes.len()
    );
}
