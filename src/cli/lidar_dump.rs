//! `morphoplan lidar-dump --lidar SOURCE [--revolutions N] [--config FILE]`: prints the
//! revolutions of a LiDAR source as CSV `revolution,angle_rad,range_m,quality`, angles in
//! the sensor frame, radians, clockwise as the device reports them; only valid returns
//! (finite, > 0). Quality is empty where the source has none.

use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::lidar::source::LidarSource;
use morphoplan::perception::Scan;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// Runs the dump to `out`; stops after `revolutions` (all of a file when `None`).
///
/// # Errors
/// A bad source string, an unreadable file, a silent device, or a closed output.
pub fn run(
    source: &str,
    revolutions: Option<usize>,
    config: Option<&Path>,
    out: &mut impl Write,
) -> Result<()> {
    let cfg = match config {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    };
    let src: LidarSource = source.parse()?;
    let mut stream = src
        .open(&cfg.lidar, Instant::now())
        .with_context(|| format!("opening {source}"))?;
    writeln!(out, "revolution,angle_rad,range_m,quality")?;
    let mut k = 0;
    while revolutions.is_none_or(|n| k < n) {
        let Some(scan) = stream.next_scan()? else {
            break;
        };
        write_revolution(out, k, &scan)?;
        k += 1;
    }
    out.flush()?;
    Ok(())
}

fn write_revolution(out: &mut impl Write, k: usize, scan: &Scan) -> std::io::Result<()> {
    for (i, (a, r)) in scan.angles_rad.iter().zip(&scan.ranges_m).enumerate() {
        if !(r.is_finite() && *r > 0.0) {
            continue;
        }
        match scan.quality.as_ref().and_then(|q| q.get(i)) {
            Some(q) => writeln!(out, "{k},{a},{r},{q}")?,
            None => writeln!(out, "{k},{a},{r},")?,
        }
    }
    Ok(())
}
