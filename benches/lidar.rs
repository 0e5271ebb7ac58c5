//! RPLIDAR decoder throughput (issue 7): bytes per second through `Decoder::feed` and the
//! revolution assembler, for streams made by the device emulator.
//!
//! Reference rate: the fastest RPLIDAR line is the S2/S3's 1 Mbaud UART, 8N1 = 100 kB/s at
//! most (its 32 k samples/s in dense capsules need 32000 · 84/40 = 67.2 kB/s). The goal is
//! ≥ 50 × 100 kB/s = 5 MB/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use morphoplan::lidar::emulator::{Emulator, EmulatorConfig};
use morphoplan::lidar::rplidar::{Decoder, Event, Request, RevolutionAssembler};
use morphoplan::perception::Scan;
use std::hint::black_box;

fn stream(req: Request) -> Vec<u8> {
    let beams = 3200;
    let scan = Scan {
        stamp_s: 0.0,
        angles_rad: (0..beams)
            .map(|i| i as f64 * std::f64::consts::TAU / beams as f64)
            .collect(),
        ranges_m: (0..beams).map(|i| 0.3 + (i % 500) as f64 * 0.02).collect(),
        quality: None,
    };
    let mut emu = Emulator::new(EmulatorConfig::default());
    emu.push_revolution(&scan);
    emu.receive(&req.to_bytes());
    emu.stream(20_000);
    emu.take_output()
}

fn decode(bytes: &[u8]) -> usize {
    let mut d = Decoder::new();
    let mut asm = RevolutionAssembler::new();
    let mut events = Vec::with_capacity(1024);
    let mut revs = 0;
    // 4 kB reads, as the serial transport does.
    for chunk in bytes.chunks(4096) {
        events.clear();
        d.feed(chunk, &mut events);
        for e in &events {
            if let Event::Node(n) = e {
                revs += usize::from(asm.push(n, 0.0).is_some());
            }
        }
    }
    revs
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("rplidar_decode");
    let express = |m| Request::ExpressScan {
        working_mode: m,
        flags: 0,
        param: 0,
    };
    for (name, req) in [
        ("standard", Request::Scan),
        ("express", express(1)),
        ("dense", express(2)),
    ] {
        let bytes = stream(req);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_function(name, |b| b.iter(|| decode(black_box(&bytes))));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
