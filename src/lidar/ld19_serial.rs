//! The LD19 / LD06 serial transport: the device streams unasked, so a session is open, read,
//! decode, assemble; the thread, channel and reconnect backoff are the RPLIDAR transport's.

use super::ld19::Ld19Decoder;
use super::rplidar::RevolutionAssembler;
use super::serial::{deliver, open_port, SerialConfig, SerialError, SerialLidar};
use crate::perception::Scan;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;
use std::time::Instant;
use tracing::info;

/// Starts an LD19 transport on `cfg.path` (`cfg.scan_mode` is ignored).
///
/// # Errors
/// Only when the OS refuses a thread.
pub fn spawn(cfg: SerialConfig, epoch: Instant) -> std::io::Result<SerialLidar> {
    let c = cfg.clone();
    SerialLidar::spawn_sessions("ld19-serial", &c, move |tx, stop, delivered| {
        session(&cfg, epoch, tx, stop, delivered)
    })
}

fn session(
    cfg: &SerialConfig,
    epoch: Instant,
    tx: &SyncSender<Scan>,
    stop: &AtomicBool,
    delivered: &mut bool,
) -> Result<(), SerialError> {
    let mut port = open_port(cfg)?;
    info!(path = %cfg.path, baud = cfg.baud, "ld19: connected");
    let mut decoder = Ld19Decoder::new();
    let mut asm = RevolutionAssembler::new();
    let (mut buf, mut nodes) = (vec![0u8; 4096], Vec::new());
    let (mut last_revolution, mut dropped) = (Instant::now(), 0u64);
    while !stop.load(Ordering::Relaxed) {
        if last_revolution.elapsed() > cfg.stall_timeout {
            return Err(SerialError::Stalled(cfg.stall_timeout));
        }
        nodes.clear();
        match port.read(&mut buf) {
            Ok(0) => return Err(SerialError::Io(std::io::ErrorKind::UnexpectedEof.into())),
            Ok(n) => decoder.feed(&buf[..n], &mut nodes),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => continue,
            Err(e) => return Err(e.into()),
        }
        let now_s = epoch.elapsed().as_secs_f64();
        for n in &nodes {
            let Some(scan) = asm.push(n, now_s) else {
                continue;
            };
            last_revolution = Instant::now();
            if !deliver(tx, scan, delivered, &mut dropped) {
                return Ok(());
            }
        }
    }
    Ok(())
}
