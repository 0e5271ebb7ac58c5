use super::*;
use crate::lidar::rplidar::{Decoder, Event, RevolutionAssembler};

fn scan(beams: usize, phase: f64) -> Scan {
    Scan {
        stamp_s: 0.0,
        angles_rad: (0..beams)
            .map(|i| i as f64 * std::f64::consts::TAU / beams as f64)
            .collect(),
        ranges_m: (0..beams)
            .map(|i| {
                if i % 17 == 3 {
                    0.0
                } else {
                    1.0 + 0.5 * (i as f64 * 0.1 + phase).sin()
                }
            })
            .collect(),
        quality: None,
    }
}

fn ask(emu: &mut Emulator, r: Request) -> Vec<Event> {
    emu.receive(&r.to_bytes());
    let mut out = Vec::new();
    Decoder::new().feed(&emu.take_output(), &mut out);
    out
}

#[test]
fn answers_info_health_and_sdk_conf_queries() {
    let mut emu = Emulator::new(EmulatorConfig::default());
    let e = ask(&mut emu, Request::GetInfo);
    assert!(
        matches!(&e[1], Event::Info(i) if i.firmware() == 0x011D),
        "{e:?}"
    );
    let e = ask(&mut emu, Request::GetHealth);
    assert!(matches!(&e[1], Event::Health(h) if h.status == HealthStatus::Good));
    let conf = |entry, extra: &[u8]| Request::GetLidarConf {
        entry,
        extra: extra.to_vec(),
    };
    let e = ask(&mut emu, conf(conf::SCAN_MODE_TYPICAL, &[]));
    assert!(
        matches!(&e[1], Event::Conf(c) if c.as_u16() == Some(1)),
        "{e:?}"
    );
    let e = ask(&mut emu, conf(conf::SCAN_MODE_US_PER_SAMPLE, &[1, 0]));
    assert!(
        matches!(&e[1], Event::Conf(c) if c.as_u32() == Some(250 * 256)),
        "{e:?}"
    );
    let e = ask(&mut emu, conf(conf::SCAN_MODE_NAME, &[2, 0]));
    assert!(
        matches!(&e[1], Event::Conf(c) if c.value == b"DenseBoost\0"),
        "{e:?}"
    );
    let e = ask(&mut emu, conf(conf::DESIRED_ROT_FREQ, &[]));
    assert!(
        matches!(&e[1], Event::Conf(c) if c.value == [0x58, 0x02, 0x94, 0x02]),
        "{e:?}"
    );
}

/// GIVEN a revolution WHEN streamed in `req`'s mode THEN host-side decoding gives it back.
fn streams_back(req: Request, angle_tol_deg: f64, range_tol_m: f64) {
    let mut emu = Emulator::new(EmulatorConfig::default());
    let sent = scan(640, 0.3);
    emu.push_revolution(&sent);
    emu.receive(&req.to_bytes());
    emu.stream(4 * 640);
    let mut events = Vec::new();
    Decoder::new().feed(&emu.take_output(), &mut events);
    let mut asm = RevolutionAssembler::new();
    let revs: Vec<Scan> = events
        .iter()
        .filter_map(|e| match e {
            Event::Node(n) => asm.push(n, 0.0),
            _ => None,
        })
        .collect();
    assert!(revs.len() >= 2, "{req:?}: {} revolutions", revs.len());
    let got = &revs[1];
    assert_eq!(got.ranges_m.len(), sent.ranges_m.len(), "{req:?}");
    for i in 0..sent.ranges_m.len() {
        let da = (got.angles_rad[i] - sent.angles_rad[i]).to_degrees().abs();
        assert!(da <= angle_tol_deg, "{req:?} beam {i}: angle off by {da}°");
        let dr = (got.ranges_m[i] - sent.ranges_m[i]).abs();
        assert!(dr <= range_tol_m, "{req:?} beam {i}: range off by {dr} m");
    }
}

#[test]
fn streams_standard_express_and_dense() {
    // Standard: Q6 degrees and Q2 mm, rounded (half a step each).
    streams_back(Request::Scan, 1.0 / 128.0, 0.000_126);
    // Capsules: whole mm (half a mm + the Q2 rounding); express dθ in Q3 degrees.
    let express = Request::ExpressScan {
        working_mode: 1,
        flags: 0,
        param: 0,
    };
    streams_back(express, 0.07, 0.000_626);
    let dense = Request::ExpressScan {
        working_mode: 2,
        flags: 0,
        param: 0,
    };
    streams_back(dense, 0.01, 0.000_626);
}

#[test]
fn stop_ends_the_stream_and_reset_prints_a_banner() {
    let mut emu = Emulator::new(EmulatorConfig::default());
    emu.push_revolution(&scan(100, 0.0));
    emu.receive(&Request::Scan.to_bytes());
    emu.receive(&Request::Stop.to_bytes());
    emu.stream(10);
    assert_eq!(emu.take_output().len(), 7, "only the descriptor");
    emu.receive(&Request::Reset.to_bytes());
    assert_eq!(emu.take_output(), BOOT_BANNER);
    assert!(ask(&mut emu, Request::GetHealth).len() == 2);
}
