//! LiDAR source strings, used everywhere a scan stream is read:
//!
//! * `rplidar:/dev/ttyUSB0[:baud]` — a live RPLIDAR on a serial port ([`super::serial`]);
//!   without `:baud`, `lidar.baud` applies;
//! * `ld19:/dev/ttyUSB0[:baud]` — a live LDROBOT LD19 / LD06 ([`super::ld19`], 230400 baud
//!   by default);
//! * `rplidar-capture:FILE` — raw bytes as read from the serial line, starting with a
//!   response descriptor (stamps: revolution index / `lidar.rate_hz`);
//! * `replay:LOG.mcap` — the scans of a flight record, or of any MCAP file with a LaserScan
//!   channel such as a `ros2 bag record` file ([`crate::record::read_scans`]);
//! * `csv:SCAN.csv` — header `angle_rad,range_m[,quality]` (one revolution) or
//!   `revolution,angle_rad,range_m[,quality]` (several, as `lidar-dump` prints them), read by
//!   [`crate::perception::read_scans_csv`].
//!
//! Every source yields scans in the sensor frame (angles clockwise, radians, as the device
//! reports them); [`to_body_frame`] applies the mount yaw and flip of `[lidar]`.

use super::rplidar::{Decoder, Event, Integrity, RevolutionAssembler};
use super::serial::{LidarCounts, SerialConfig, SerialError, SerialLidar};
use super::{ld19, ld19_serial};
use crate::config::LidarConfig;
use crate::perception::{read_scans_csv, Scan};
use crate::record::{read_scans, RecordReader};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::{Duration, Instant};

/// Why a source string or its stream failed.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The source string does not parse.
    #[error("bad LiDAR source {input:?}: {reason} (expected rplidar:/dev/ttyUSB0[:baud], ld19:/dev/ttyUSB0[:baud], rplidar-capture:FILE, replay:LOG.mcap or csv:SCAN.csv)")]
    Parse {
        /// The string given.
        input: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file source could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A `csv:` file (perception's scan CSV reader; the message names the file and line).
    #[error(transparent)]
    Csv(#[from] crate::perception::ScanCsvError),
    /// A `replay:` file is not a readable record.
    #[error("{path}: {source}")]
    Record {
        /// The file.
        path: PathBuf,
        /// What the reader found.
        #[source]
        source: crate::record::RecordError,
    },
    /// A live device sent no revolution within the wait.
    #[error("no revolution from {path} for {waited_s} s")]
    Silent {
        /// The serial device.
        path: String,
        /// How long it was waited for, s.
        waited_s: u64,
    },
    /// A live device that cannot be opened at start (missing path, no permission).
    #[error("LiDAR: {0}")]
    Device(#[from] SerialError),
}

/// What a bounded wait for a revolution gave.
#[derive(Debug)]
pub enum Next {
    /// A revolution (sensor frame).
    Scan(Scan),
    /// Nothing within the wait (a live device only).
    Timeout,
    /// The end of a file, or the transport ended.
    End,
}

/// A parsed source string.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LidarSource {
    /// A live RPLIDAR; without a baud, `lidar.baud`.
    Rplidar {
        /// The serial device.
        path: String,
        /// The line rate, bit/s, when the string gives one.
        baud: Option<u32>,
    },
    /// LDROBOT LD19 / LD06; default 230400 baud.
    Ld19 {
        /// The serial device.
        path: String,
        /// The line rate, bit/s, when the string gives one.
        baud: Option<u32>,
    },
    /// Raw serial bytes captured from an RPLIDAR, from the response descriptor on.
    RplidarCapture(PathBuf),
    /// The scans of an MCAP file (a flight record or a ros2 bag).
    Replay(PathBuf),
    /// A scan CSV file: one revolution, or several with a `revolution` column.
    Csv(PathBuf),
}

impl FromStr for LidarSource {
    type Err = SourceError;

    fn from_str(s: &str) -> Result<Self, SourceError> {
        let bad = |reason: &str| SourceError::Parse {
            input: s.to_string(),
            reason: reason.to_string(),
        };
        let (scheme, rest) = s.split_once(':').ok_or_else(|| bad("no scheme"))?;
        if rest.is_empty() {
            return Err(bad("empty path"));
        }
        let serial = |device: fn(String, Option<u32>) -> Self| {
            parse_serial(rest)
                .map(|(path, baud)| device(path, baud))
                .map_err(|r| bad(&r))
        };
        match scheme {
            "rplidar" => serial(|path, baud| Self::Rplidar { path, baud }),
            "ld19" => serial(|path, baud| Self::Ld19 { path, baud }),
            "rplidar-capture" => Ok(Self::RplidarCapture(rest.into())),
            "replay" => Ok(Self::Replay(rest.into())),
            "csv" => Ok(Self::Csv(rest.into())),
            other => Err(bad(&format!("unknown scheme {other:?}"))),
        }
    }
}

fn parse_serial(rest: &str) -> Result<(String, Option<u32>), String> {
    let (path, baud) = match rest.rsplit_once(':') {
        Some((p, b)) if !b.is_empty() && b.bytes().all(|c| c.is_ascii_digit()) => {
            let baud: u32 = b
                .parse()
                .map_err(|_| format!("baud {b:?} is out of range"))?;
            if !(9_600..=4_000_000).contains(&baud) {
                return Err(format!("baud {baud} is outside [9600, 4000000]"));
            }
            (p, Some(baud))
        }
        _ => (rest, None),
    };
    if path.is_empty() {
        return Err("empty device path".into());
    }
    Ok((path.to_string(), baud))
}

/// A stream of revolutions.
pub enum ScanStream {
    /// A device read on its own thread.
    Live {
        /// The device's session.
        lidar: SerialLidar,
        /// Its serial device, for messages.
        path: String,
        /// How long `next_scan` waits before the device counts as silent.
        wait: Duration,
    },
    /// The revolutions of a file, read whole.
    Buffered(VecDeque<Scan>),
}

impl ScanStream {
    /// The next revolution, waiting at most `wait` for a live device (a file answers at once).
    pub fn next_within(&mut self, wait: Duration) -> Next {
        match self {
            ScanStream::Buffered(q) => q.pop_front().map_or(Next::End, Next::Scan),
            ScanStream::Live { lidar, .. } => match lidar.recv_timeout(wait) {
                Ok(s) => Next::Scan(s),
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Next::End,
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Next::Timeout,
            },
        }
    }

    /// A live device's counts (None for a file).
    pub fn counts(&self) -> Option<LidarCounts> {
        match self {
            ScanStream::Live { lidar, .. } => Some(lidar.counts()),
            ScanStream::Buffered(_) => None,
        }
    }

    /// Asks a live device's thread to stop, without waiting for it.
    pub fn request_stop(&self) {
        if let ScanStream::Live { lidar, .. } = self {
            lidar.request_stop();
        }
    }

    /// The next revolution; `Ok(None)` at the end of a file.
    ///
    /// # Errors
    /// [`SourceError::Silent`] when a live device sends nothing for the wait time.
    pub fn next_scan(&mut self) -> Result<Option<Scan>, SourceError> {
        match self {
            ScanStream::Buffered(q) => Ok(q.pop_front()),
            ScanStream::Live { lidar, path, wait } => match lidar.recv_timeout(*wait) {
                Ok(s) => Ok(Some(s)),
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Ok(None),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(SourceError::Silent {
                    path: path.clone(),
                    waited_s: wait.as_secs(),
                }),
            },
        }
    }
}

impl LidarSource {
    /// Opens the source; a live device is retried in the background, files are read whole.
    ///
    /// # Errors
    /// [`SourceError`] naming the file and what was wrong.
    pub fn open(&self, cfg: &LidarConfig, epoch: Instant) -> Result<ScanStream, SourceError> {
        match self {
            LidarSource::Rplidar { path, baud } => {
                let mut sc = SerialConfig::new(path, baud.unwrap_or(cfg.baud), cfg.scan_mode);
                sc.integrity = integrity(cfg);
                live(path, SerialLidar::spawn(sc, epoch)?)
            }
            LidarSource::Ld19 { path, baud } => {
                let mut sc = SerialConfig::new(path, baud.unwrap_or(ld19::BAUD), cfg.scan_mode);
                sc.integrity = integrity(cfg);
                live(path, ld19_serial::spawn(sc, epoch)?)
            }
            LidarSource::RplidarCapture(p) => {
                let bytes = std::fs::read(p).map_err(|source| SourceError::Io {
                    path: p.clone(),
                    source,
                })?;
                Ok(ScanStream::Buffered(decode_capture(&bytes, cfg).into()))
            }
            LidarSource::Csv(p) => Ok(ScanStream::Buffered(read_scans_csv(p)?.into())),
            LidarSource::Replay(p) => {
                let err = |source| SourceError::Record {
                    path: p.clone(),
                    source,
                };
                let reader = RecordReader::open(p).map_err(err)?;
                Ok(ScanStream::Buffered(
                    read_scans(reader).map_err(err)?.into(),
                ))
            }
        }
    }
}

/// The integrity rules of `[lidar]`.
pub fn integrity(cfg: &LidarConfig) -> Integrity {
    Integrity::new(cfg.min_points_per_turn, cfg.max_gap_deg)
}

/// The stream of a live device on `path`; [`ScanStream::next_scan`] calls the device silent
/// after 10 s without a revolution.
fn live(path: &str, lidar: SerialLidar) -> Result<ScanStream, SourceError> {
    Ok(ScanStream::Live {
        lidar,
        path: path.to_string(),
        wait: Duration::from_secs(10),
    })
}

/// Decodes raw serial bytes into whole revolutions (`[lidar]` integrity rules) stamped
/// `index / lidar.rate_hz`.
pub fn decode_capture(bytes: &[u8], cfg: &LidarConfig) -> Vec<Scan> {
    let rate_hz = cfg.rate_hz;
    let mut events = Vec::new();
    Decoder::new().feed(bytes, &mut events);
    let mut asm = RevolutionAssembler::with_limits(integrity(cfg));
    let mut scans = Vec::new();
    for e in &events {
        if let Event::Node(n) = e {
            let t = scans.len() as f64 / rate_hz.max(1e-9);
            scans.extend(asm.push(n, t));
        }
    }
    scans
}

/// Sensor frame → body frame (body FRD; bearings clockwise seen from above): flip (upside-down mount) mirrors the bearing,
/// then the mount yaw is added, clockwise, degrees in config.
pub fn to_body_frame(scan: &mut Scan, cfg: &LidarConfig) {
    let yaw = cfg.mount_yaw_deg.to_radians();
    for a in &mut scan.angles_rad {
        let s = if cfg.flip { -*a } else { *a };
        *a = (s + yaw).rem_euclid(std::f64::consts::TAU);
    }
}

#[cfg(test)]
mod tests;
