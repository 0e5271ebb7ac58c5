//! `morphoplan segments SCAN.csv [--pose north,east,yaw] [--config FILE]`: a scan file →
//! world-frame obstacle segments as JSON on stdout.

use anyhow::{bail, Context, Result};
use morphoplan::config::Config;
use morphoplan::perception::{read_scan_csv, ScanPose, Segment, SegmentExtractor};
use serde::Serialize;
use std::path::Path;

#[derive(Serialize)]
struct Output<'a> {
    segments: &'a [Segment],
}

/// Parses `north,east,yaw` (m, m, rad) into a level pose at altitude 0.
///
/// # Errors
/// When there are not exactly three finite numbers.
pub fn parse_pose(text: &str) -> Result<ScanPose> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--pose {text:?}: expected north,east,yaw (m, m, rad)"))?;
    match v.as_slice() {
        [n, e, y] if v.iter().all(|x| x.is_finite()) => Ok(ScanPose::planar(*n, *e, *y)),
        _ => bail!("--pose {text:?}: expected three finite numbers north,east,yaw (m, m, rad)"),
    }
}

/// Runs the command and returns the JSON text.
///
/// # Errors
/// A config or scan file that cannot be read or parsed; the message names the file and line.
pub fn run(scan_file: &Path, pose: Option<&str>, config: Option<&Path>) -> Result<String> {
    let cfg = match config {
        Some(f) => Config::load(f)?,
        None => Config::default(),
    };
    let pose = pose.map(parse_pose).transpose()?.unwrap_or_default();
    let scan = read_scan_csv(scan_file)?;
    let mut extractor = SegmentExtractor::new(&cfg.perception, &cfg.lidar);
    let segments = extractor.extract(&scan, &pose);
    Ok(serde_json::to_string(&Output { segments })?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_parses_and_rejects() {
        let p = parse_pose("1.5, -2, 0.3").unwrap();
        assert_eq!(p.p_ned_m, [1.5, -2.0, 0.0]);
        assert_eq!(p.euler_rad, [0.0, 0.0, 0.3]);
        assert!(parse_pose("1,2").is_err());
        assert!(parse_pose("1,2,x").is_err());
        assert!(parse_pose("1,2,inf").is_err());
    }
}
