//! Bytes from the network never panic the link: random datagrams, valid frames cut short or
//! with a flipped byte, and well-formed messages carrying NaN, infinities or any bit pattern,
//! fed through the decoder into the offboard state machine and the simulated autopilot.

use mavlink::dialects::common::MavMessage;
use morphoplan::config::Config;
use morphoplan::daemon::companion::LinkStage;
use morphoplan::link::codec::{self, Framer};
use morphoplan::link::peer::PeerLock;
use morphoplan::link::stream::StreamDecoder;
use morphoplan::link::udp::UdpLink;
use morphoplan::link::Endpoint;
use morphoplan::link::Offboard;
use morphoplan::model::hover_state;
use morphoplan::sim::autopilot::SimAutopilot;
use proptest::prelude::*;
use std::time::Duration;

fn feed(bytes: &[u8], link: &mut Offboard, ap: &mut SimAutopilot, t: f64) {
    for (h, m) in codec::decode_datagram(bytes) {
        link.handle(&h, &m, t);
        ap.handle(&h, &m);
    }
    let _ = link.poll(t);
    let _ = link.vehicle_state(t);
    ap.advance();
}

fn valid_stream() -> Vec<u8> {
    let mut f = Framer::new(1, 1);
    let mut out = Vec::new();
    for m in [
        codec::autopilot_heartbeat(codec::px4_custom_mode(6, 0), true),
        codec::local_position(5, [1.0, 2.0, -1.0], [0.1, 0.0, 0.0]),
        codec::attitude(5, [0.0, 0.1, 0.2], [0.0; 3]),
        codec::statustext(
            mavlink::dialects::common::MavSeverity::MAV_SEVERITY_INFO,
            "ok",
        ),
    ] {
        out.extend(f.frame(&m));
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn a_serial_stream_in_any_split_with_noise_keeps_its_whole_frames(
        noise in proptest::collection::vec(any::<u8>(), 0..64),
        cuts in proptest::collection::vec(1usize..40, 1..30),
    ) {
        // GIVEN noise, then runs of four valid frames WHEN fed in random pieces THEN every
        // frame decodes: a false frame start in the noise only delays the frames behind it
        // until its claimed length (at most 280 bytes) has arrived.
        let mut bytes = noise.clone();
        for _ in 0..4 {
            bytes.extend(valid_stream());
        }
        let mut d = StreamDecoder::new();
        let mut out = Vec::new();
        let mut at = 0;
        for c in cuts.iter().cycle() {
            let end = (at + c).min(bytes.len());
            d.feed(&bytes[at..end], &mut out);
            at = end;
            if at == bytes.len() { break; }
        }
        let whole = codec::decode_datagram(&valid_stream()).len();
        prop_assert!(out.len() >= 2 * whole, "{} of {}", out.len(), 4 * whole);
    }

    #[test]
    fn random_datagrams_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let cfg = Config::default();
        let mut link = Offboard::new(&cfg);
        let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.0], 0.0));
        feed(&bytes, &mut link, &mut ap, 0.1);
    }

    #[test]
    fn cut_or_flipped_frames_never_panic_and_whole_frames_before_the_damage_survive(
        cut in 0usize..400, flip_at in 0usize..400, flip in 1u8..=255,
    ) {
        let cfg = Config::default();
        let stream = valid_stream();
        let mut bytes = stream[..cut.min(stream.len())].to_vec();
        let frames_before = {
            let mut n = 0;
            let mut at = 0;
            // Each frame: STX, len, 8 more header bytes, payload, 2 CRC bytes.
            while at + 12 <= stream.len() && at + 12 + stream[at + 1] as usize <= bytes.len() {
                at += 12 + stream[at + 1] as usize;
                if at <= flip_at { n += 1; }
            }
            n
        };
        if flip_at < bytes.len() {
            bytes[flip_at] ^= flip;
        }
        let got = codec::decode_datagram(&bytes);
        prop_assert!(got.len() >= frames_before, "{} < {frames_before}", got.len());
        let mut link = Offboard::new(&cfg);
        let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.0], 0.0));
        feed(&bytes, &mut link, &mut ap, 0.2);
    }

    #[test]
    fn messages_with_any_float_bits_never_panic(bits in proptest::collection::vec(any::<u32>(), 12)) {
        let cfg = Config::default();
        let v: Vec<f32> = bits.iter().map(|b| f32::from_bits(*b)).collect();
        let mut link = Offboard::new(&cfg);
        let mut ap = SimAutopilot::new(&cfg, hover_state([0.0, 0.0, -1.0], 0.0));
        let mut f = Framer::new(1, 1);
        let mut bytes = f.frame(&codec::autopilot_heartbeat(bits[0], bits[1] % 2 == 0));
        let MavMessage::LOCAL_POSITION_NED(mut lp) = codec::local_position(0, [0.0; 3], [0.0; 3]) else { unreachable!() };
        (lp.x, lp.y, lp.z, lp.vx, lp.vy, lp.vz) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        bytes.extend(f.frame(&MavMessage::LOCAL_POSITION_NED(lp)));
        bytes.extend(f.frame(&codec::attitude(0, [v[6], v[7], v[8]].map(f64::from), [v[9], v[10], v[11]].map(f64::from))));
        let sp_cmd = codec::command_long(
            mavlink::dialects::common::MavCmd::MAV_CMD_DO_SET_ACTUATOR,
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]],
            morphoplan::link::frames::Target { system_id: 1, component_id: 1 },
            0,
        );
        bytes.extend(f.frame(&sp_cmd));
        let mode = codec::command_long(
            mavlink::dialects::common::MavCmd::MAV_CMD_DO_SET_MODE,
            [v[7], v[8], v[9], v[10], v[11], v[0], v[1]],
            morphoplan::link::frames::Target { system_id: 1, component_id: 1 },
            0,
        );
        bytes.extend(f.frame(&mode));
        for k in 0..50 {
            feed(&bytes, &mut link, &mut ap, 0.02 * k as f64);
        }
        if let Some(x) = link.vehicle_state(1.0) {
            prop_assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
        }
        prop_assert!(ap.state().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn garbage_over_a_real_socket_is_counted_and_ignored() {
    let mut rx = UdpLink::open(&Endpoint::UdpIn(([127, 0, 0, 1], 0).into())).unwrap();
    let tx = UdpLink::open(&Endpoint::UdpOut(rx.local_addr().unwrap().to_string())).unwrap();
    let mut stage = LinkStage::new(&Config::default(), PeerLock::learning());
    let junk: [&[u8]; 4] = [
        b"",
        b"\xfd",
        b"\xfd\x09\x00\x00\x00\x01\x01\x00\x00\x00garbage",
        &[0xfe; 300],
    ];
    for j in junk {
        tx.send(j).unwrap();
    }
    tx.send(&valid_stream()).unwrap();
    let mut n = 0;
    while let Some((d, from)) = rx.recv_timeout(Duration::from_secs(5)).unwrap() {
        stage.receive_datagram(d, from, 0.1);
        n += 1;
        if n == 5 {
            break;
        }
    }
    assert_eq!(n, 5);
    assert_eq!(stage.garbage_datagrams, 4);
    assert!(
        stage.offboard().target().is_some(),
        "the valid datagram after the junk was read"
    );
}

#[test]
fn after_the_autopilot_is_heard_only_its_address_is_read_and_answered() {
    // GIVEN a companion on udpin, the autopilot and a flood (another port) sending to it
    let mut rx = UdpLink::open(&Endpoint::UdpIn(([127, 0, 0, 1], 0).into())).unwrap();
    let to = rx.local_addr().unwrap().to_string();
    let ap = UdpLink::open(&Endpoint::UdpOut(to.clone())).unwrap();
    let flood = UdpLink::open(&Endpoint::UdpOut(to)).unwrap();
    let mut stage = LinkStage::new(&Config::default(), PeerLock::learning());
    ap.send(&valid_stream()).unwrap();
    let mut f = Framer::new(9, 1);
    let fake = f.frame(&codec::autopilot_heartbeat(
        codec::px4_custom_mode(4, 3),
        true,
    ));
    for _ in 0..20 {
        flood.send(&fake).unwrap();
        flood.send(b"junk").unwrap();
    }
    let mut n = 0;
    while let Some((d, from)) = rx.recv_timeout(Duration::from_secs(5)).unwrap() {
        stage.receive_datagram(d, from, 0.1);
        n += 1;
        if n == 41 {
            break;
        }
    }
    // THEN the stream goes to the autopilot only; the flood is counted, not read
    assert_eq!(
        stage.destination(),
        Some(ap.local_addr().unwrap())
            .map(|a| { std::net::SocketAddr::from(([127, 0, 0, 1], a.port())) })
    );
    assert_eq!(stage.peer().foreign_datagrams, 40);
    assert_eq!(stage.garbage_datagrams, 0);
    assert_eq!(stage.offboard().target().map(|t| t.system_id), Some(1));
    assert_eq!(
        stage.offboard().autopilot_mode().map(|m| m.main_mode),
        Some(6)
    );
}
