//! Flight-record size per minute of flight, with and without zstd chunks (the README's
//! figure). A measurement, not a check, so it is ignored by default:
//!
//! `cargo test --release --test record_size -- --ignored --nocapture`

use morphoplan::config::Config;
use morphoplan::mpc::WallClock;
use morphoplan::pipeline::Cycle;
use morphoplan::record::{Recorder, RecorderOptions};
use morphoplan::sim::runner;
use morphoplan::sim::World;
use std::path::Path;

fn record_bytes(world: &World, compress: bool) -> (usize, f64) {
    let cfg = Config::default();
    let opts = RecorderOptions {
        compress,
        ..RecorderOptions::default()
    };
    let mut rec = Recorder::new(Vec::new(), &cfg, opts).expect("recorder");
    let mut last_t = 0.0;
    {
        let mut obs = |e: &Cycle| {
            rec.write_cycle(e).expect("write");
            last_t = e.t_s;
        };
        runner::run(world, &cfg, &WallClock::new(), &mut obs);
    }
    (rec.finish().expect("finish").len(), last_t)
}

#[test]
#[ignore = "a measurement: run with --ignored --nocapture"]
fn record_size_per_minute() {
    for name in ["narrow_window", "cluttered_pillars"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/scenarios/{name}.toml"));
        let world = World::load(&p).expect("scenario");
        for compress in [false, true] {
            let (n, t) = record_bytes(&world, compress);
            println!(
                "{name}: {} {:.1} s flown, {n} bytes, {:.2} MB per minute",
                if compress { "zstd" } else { "uncompressed" },
                t,
                n as f64 / t * 60.0 / 1e6
            );
        }
    }
}
