//! One session with a serial LiDAR, whatever its protocol: open the port, let the protocol
//! ready the device, then read, decode and assemble revolutions until told to stop.

use super::{SerialConfig, SerialError};
use crate::lidar::rplidar::{Node, Rejection, RevolutionAssembler};
use crate::perception::Scan;
use serialport::SerialPort;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::time::{Duration, Instant};
use tracing::{debug, warn};

/// What differs between the devices on this transport: how the device is readied, how its
/// bytes decode into measurement nodes, and how it is left. Each session gets a fresh value.
pub(crate) trait Protocol: Default {
    /// The transport thread's name.
    const THREAD: &'static str;

    /// Readies the open device to stream (RPLIDAR: requests and motor).
    ///
    /// # Errors
    /// When the device cannot be readied; the session ends and a new one is tried.
    fn start(&mut self, port: &mut Port, cfg: &SerialConfig) -> Result<(), SerialError>;

    /// Decodes `bytes` (read in any split), appending the measurement nodes they complete.
    fn feed(&mut self, bytes: &[u8], nodes: &mut Vec<Node>);

    /// Leaves the device idle once the stream has ended; best effort, the port may be gone.
    fn finish(&mut self, _port: &mut Port) {}
}

/// An open serial port and its read buffer.
pub(crate) struct Port {
    pub(super) device: Box<dyn SerialPort>,
    buf: Vec<u8>,
}

impl Port {
    /// Opens the port with a short read timeout.
    pub(super) fn open(cfg: &SerialConfig) -> Result<Self, SerialError> {
        let device = serialport::new(&cfg.path, cfg.baud)
            .timeout(Duration::from_millis(20))
            .open()
            .map_err(|source| SerialError::Open {
                path: cfg.path.clone(),
                source,
            })?;
        Ok(Self {
            device,
            buf: vec![0; 4096],
        })
    }

    /// Reads once, waiting up to the port timeout; empty on timeout.
    ///
    /// # Errors
    /// End of file (the device is gone) and any other I/O error.
    pub(super) fn read(&mut self) -> Result<&[u8], SerialError> {
        match self.device.read(&mut self.buf) {
            Ok(0) => Err(SerialError::Io(std::io::ErrorKind::UnexpectedEof.into())),
            Ok(n) => Ok(&self.buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(&[]),
            Err(e) => Err(e.into()),
        }
    }
}

/// Where a session's revolutions go: the reader's channel, and the epoch they are stamped
/// from (seconds, monotonic).
pub(super) struct Outlet<'a> {
    tx: &'a SyncSender<Scan>,
    epoch: Instant,
    stats: &'a super::LidarStats,
    /// Whether a revolution reached the reader in this session.
    pub(super) delivered: bool,
    dropped: u64,
}

impl<'a> Outlet<'a> {
    pub(super) fn new(
        tx: &'a SyncSender<Scan>,
        epoch: Instant,
        stats: &'a super::LidarStats,
    ) -> Self {
        Self {
            tx,
            epoch,
            stats,
            delivered: false,
            dropped: 0,
        }
    }

    /// Sends a revolution without blocking; false when the reader is gone. A full channel
    /// drops the revolution (the reader wants the newest, not a backlog).
    fn deliver(&mut self, scan: Scan) -> bool {
        match self.tx.try_send(scan) {
            Ok(()) => self.delivered = true,
            Err(TrySendError::Full(_)) => {
                self.dropped += 1;
                debug!(
                    dropped = self.dropped,
                    "lidar: reader is behind, revolution dropped"
                );
            }
            Err(TrySendError::Disconnected(_)) => return false,
        }
        true
    }
}

/// Rejected revolutions are logged at most once a second, with the session's counts.
#[derive(Default)]
struct Rejections {
    last: Option<Instant>,
    since: u64,
}

impl Rejections {
    fn report(&mut self, cfg: &SerialConfig, r: Rejection, asm: &RevolutionAssembler) {
        self.since += 1;
        if self
            .last
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        let s = &asm.stats;
        let why = match r {
            Rejection::TooFewPoints { points } => format!("only {points} measurements"),
            Rejection::Gap { gap_deg } => format!("a {gap_deg:.1}° gap"),
        };
        warn!(
            path = %cfg.path,
            rejected = self.since,
            delivered = s.revolutions,
            implausible_nodes = s.implausible_nodes,
            stray_start_flags = s.stray_start_flags,
            "lidar: revolution rejected ({why}): not planned on"
        );
        self.last = Some(Instant::now());
        self.since = 0;
    }
}

/// One session: open, ready, stream until stopped or the reader is gone, leave idle.
///
/// # Errors
/// Why the session ended early: the port, the device's answers, a stall.
pub(super) fn session<P: Protocol>(
    cfg: &SerialConfig,
    stop: &AtomicBool,
    out: &mut Outlet,
) -> Result<(), SerialError> {
    let mut port = Port::open(cfg)?;
    out.stats.note_session();
    let mut protocol = P::default();
    protocol.start(&mut port, cfg)?;
    let result = stream(&mut port, &mut protocol, cfg, stop, out);
    protocol.finish(&mut port);
    result
}

/// Reads, decodes and assembles; a revolution is stamped at the receipt of the bytes that
/// complete its first node.
fn stream<P: Protocol>(
    port: &mut Port,
    protocol: &mut P,
    cfg: &SerialConfig,
    stop: &AtomicBool,
    out: &mut Outlet,
) -> Result<(), SerialError> {
    let mut asm = RevolutionAssembler::with_limits(cfg.integrity);
    let mut nodes = Vec::new();
    let mut last_revolution = Instant::now();
    let mut warned = Rejections::default();
    while !stop.load(Ordering::Relaxed) {
        nodes.clear();
        protocol.feed(port.read()?, &mut nodes);
        if last_revolution.elapsed() > cfg.stall_timeout {
            return Err(SerialError::Stalled(cfg.stall_timeout));
        }
        let now_s = out.epoch.elapsed().as_secs_f64();
        for n in &nodes {
            let Some(scan) = asm.push(n, now_s) else {
                if let Some(r) = asm.take_rejection() {
                    out.stats.note_rejection();
                    warned.report(cfg, r, &asm);
                }
                continue;
            };
            out.stats.note_revolution(&asm.stats);
            last_revolution = Instant::now();
            if !out.deliver(scan) {
                return Ok(());
            }
        }
    }
    Ok(())
}
