//! The serial LiDAR transport: one std thread per device, revolutions over a channel.
//!
//! Each session opens the port, lets the device's `Protocol` ready it, then decodes
//! and assembles revolutions until told to stop. The RPLIDAR protocol (`rplidar.rs`) stops
//! any running scan, asks GET_INFO and GET_HEALTH, picks the scan mode (`lidar.scan_mode`;
//! `auto` asks GET_LIDAR_CONF for the typical mode on firmware ≥ 1.24), starts the motor
//! (DTR low on A1; PWM through the accessory board on A2/A3 when GET_ACC_BOARD_FLAG says so)
//! and the scan; the LD19 ([`super::ld19_serial`]) streams unasked. When the device
//! disappears, stalls or reports an error the session ends, is logged, and a new one starts
//! after a doubling backoff.

mod rplidar;
mod session;

use crate::config::ScanMode;
use crate::lidar::rplidar::{AssemblyStats, Integrity};
use crate::perception::Scan;
use rplidar::Rplidar;
use session::{session, Outlet};
pub(crate) use session::{Port, Protocol};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tracing::warn;

/// Why a session with the device ended.
#[derive(Debug, thiserror::Error)]
pub enum SerialError {
    /// The serial device could not be opened.
    #[error("cannot open {path}: {source}")]
    Open {
        /// The device.
        path: String,
        /// What serialport said.
        #[source]
        source: serialport::Error,
    },
    /// Reading or writing the line failed.
    #[error("serial I/O: {0}")]
    Io(#[from] std::io::Error),
    /// A command got no answer within `answer_timeout` (the command's name).
    #[error("the device did not answer {0} in time")]
    NoAnswer(&'static str),
    /// GET_HEALTH reports a hardware fault (the device's error code).
    #[error("the device reports health error code {0:#06x}")]
    Unhealthy(u16),
    /// No revolution within the stall timeout; the session restarts.
    #[error("no revolution for {0:?}")]
    Stalled(Duration),
}

/// How to reach and drive the device.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialConfig {
    /// The serial device, e.g. `/dev/ttyUSB0`.
    pub path: String,
    /// Line rate, bit/s.
    pub baud: u32,
    /// Standard, express or dense scans, or the device's typical mode.
    pub scan_mode: ScanMode,
    /// PWM duty for A2/A3 accessory boards, 0..=1023 (Slamtec's default 660).
    pub motor_pwm: u16,
    /// How long to wait for a single response.
    pub answer_timeout: Duration,
    /// A scan that delivers no revolution for this long is restarted (covers a silent line
    /// and a stream that cannot be decoded). Default 3 s: motors take ~1 s to spin up.
    pub stall_timeout: Duration,
    /// First and longest wait before reconnecting.
    pub backoff_min: Duration,
    /// … and longest.
    pub backoff_max: Duration,
    /// Revolutions buffered for a slow reader; the oldest are not kept beyond this (newer
    /// revolutions are dropped and counted while it is full).
    pub channel_capacity: usize,
    /// What a revolution must satisfy to be delivered (`lidar.min_points_per_turn`,
    /// `lidar.max_gap_deg`).
    pub integrity: Integrity,
}

/// Counts shared with the reader: revolutions delivered and rejected, sessions opened.
#[derive(Debug, Default)]
pub struct LidarStats {
    revolutions: AtomicU64,
    rejected: AtomicU64,
    implausible_nodes: AtomicU64,
    sessions: AtomicU64,
}

/// A snapshot of [`LidarStats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LidarCounts {
    /// Revolutions delivered.
    pub revolutions: u64,
    /// Revolutions rejected by the integrity checks.
    pub rejected: u64,
    /// Nodes dropped as implausible (out of angular order), in the current session.
    pub implausible_nodes: u64,
    /// Sessions opened: 1 + reconnects.
    pub sessions: u64,
}

impl LidarStats {
    pub(crate) fn note_session(&self) {
        self.sessions.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn note_rejection(&self) {
        self.rejected.fetch_add(1, Ordering::Relaxed);
    }

    /// A revolution was delivered; `a` holds the session's assembler counts.
    pub(crate) fn note_revolution(&self, a: &AssemblyStats) {
        self.revolutions.fetch_add(1, Ordering::Relaxed);
        self.implausible_nodes
            .fetch_max(a.implausible_nodes, Ordering::Relaxed);
    }

    /// The counts now.
    pub fn counts(&self) -> LidarCounts {
        LidarCounts {
            revolutions: self.revolutions.load(Ordering::Relaxed),
            rejected: self.rejected.load(Ordering::Relaxed),
            implausible_nodes: self.implausible_nodes.load(Ordering::Relaxed),
            sessions: self.sessions.load(Ordering::Relaxed),
        }
    }
}

impl SerialConfig {
    /// `path` at `baud` in `scan_mode`; the rest at its defaults: PWM 660, 1 s answer and 3 s
    /// stall timeouts, 0.1–5 s backoff, 16 revolutions buffered, the default integrity checks.
    pub fn new(path: &str, baud: u32, scan_mode: ScanMode) -> Self {
        Self {
            path: path.to_string(),
            baud,
            scan_mode,
            motor_pwm: 660,
            answer_timeout: Duration::from_millis(1000),
            stall_timeout: Duration::from_secs(3),
            backoff_min: Duration::from_millis(100),
            backoff_max: Duration::from_secs(5),
            channel_capacity: 16,
            integrity: Integrity::default(),
        }
    }
}

/// A running transport: revolutions arrive on [`SerialLidar::recv_timeout`]; stop it with
/// [`SerialLidar::stop`] (dropping it stops it too).
pub struct SerialLidar {
    rx: Receiver<Scan>,
    stats: Arc<LidarStats>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl SerialLidar {
    /// Starts an RPLIDAR thread. Revolution stamps are seconds since `epoch` at the
    /// receipt of each revolution's first node (monotonic).
    ///
    /// # Errors
    /// [`SerialError::Open`] when the device cannot be opened now (a missing path, no
    /// permission): a device that is not there at start is an error, not something to wait
    /// for. Later losses are retried. [`SerialError::Io`] when the OS refuses a thread.
    pub fn spawn(cfg: SerialConfig, epoch: Instant) -> Result<Self, SerialError> {
        Self::spawn_protocol::<Rplidar>(cfg, epoch)
    }

    /// Starts a thread that runs sessions of protocol `P` until stopped, reconnecting with
    /// backoff; stamps as in [`SerialLidar::spawn`].
    ///
    /// # Errors
    /// As [`SerialLidar::spawn`].
    pub(crate) fn spawn_protocol<P: Protocol + 'static>(
        cfg: SerialConfig,
        epoch: Instant,
    ) -> Result<Self, SerialError> {
        drop(session::Port::open(&cfg)?);
        let (tx, rx) = mpsc::sync_channel(cfg.channel_capacity.max(1));
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(LidarStats::default());
        let (flag, counts) = (stop.clone(), stats.clone());
        let thread = std::thread::Builder::new()
            .name(P::THREAD.into())
            .spawn(move || supervise::<P>(&cfg, epoch, &tx, &flag, &counts))?;
        Ok(Self {
            rx,
            stats,
            stop,
            thread: Some(thread),
        })
    }

    /// The transport's counts so far.
    pub fn counts(&self) -> LidarCounts {
        self.stats.counts()
    }

    /// Asks the thread to stop without waiting for it (it leaves the device idle when it can).
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// The next revolution, waiting at most `timeout`.
    ///
    /// # Errors
    /// `Timeout` when none came, `Disconnected` after the thread ended.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Scan, RecvTimeoutError> {
        self.rx.recv_timeout(timeout)
    }

    /// Ends the session (an RPLIDAR's scan and motor are stopped) and joins the thread.
    pub fn stop(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SerialLidar {
    fn drop(&mut self) {
        self.halt();
    }
}

/// Sessions until stopped, with a doubling backoff between failed ones.
fn supervise<P: Protocol>(
    cfg: &SerialConfig,
    epoch: Instant,
    tx: &SyncSender<Scan>,
    stop: &AtomicBool,
    stats: &LidarStats,
) {
    let mut backoff = cfg.backoff_min;
    while !stop.load(Ordering::Relaxed) {
        let mut out = Outlet::new(tx, epoch, stats);
        match session::<P>(cfg, stop, &mut out) {
            Ok(()) => return,
            Err(e) => {
                if out.delivered {
                    backoff = cfg.backoff_min;
                }
                warn!(
                    "lidar {}: {e}; no scans until it is back, reconnecting in {} ms",
                    cfg.path,
                    backoff.as_millis()
                );
            }
        }
        sleep_unless_stopped(backoff, stop);
        backoff = (backoff * 2).min(cfg.backoff_max);
    }
}

fn sleep_unless_stopped(d: Duration, stop: &AtomicBool) {
    let until = Instant::now() + d;
    while !stop.load(Ordering::Relaxed) && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(10).min(d));
    }
}
