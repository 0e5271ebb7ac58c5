//! The emulator on a pseudo-terminal, on its own thread: the other end's path behaves like
//! `/dev/ttyUSB0` with an RPLIDAR behind it.
//!
//! The thread reads host bytes with a short timeout, answers them, and streams frames paced
//! by the mode's sample time (a wall clock: this is the I/O shell around the sans-IO
//! [`Emulator`]). Bytes nobody reads are dropped after a write timeout, as a UART would.

use super::frames::StreamKind;
use super::{Emulator, EmulatorConfig};
use crate::lidar::rplidar::Request;
use crate::perception::Scan;
use serialport::{SerialPort, TTYPort};
use std::io::{ErrorKind, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Why the pty emulator could not run.
#[derive(Debug, thiserror::Error)]
pub enum PtyError {
    #[error("cannot open a pseudo-terminal pair: {0}")]
    Open(#[from] serialport::Error),
    #[error("the pseudo-terminal has no path")]
    NoPath,
    #[error("pseudo-terminal I/O failed: {0}")]
    Io(#[from] std::io::Error),
    #[error("the emulator thread panicked")]
    Panicked,
}

/// A running emulator behind a pty; stop it with [`PtyEmulator::stop`] (dropping it also
/// stops and joins the thread).
pub struct PtyEmulator {
    path: String,
    stop: Arc<AtomicBool>,
    scans: Sender<Scan>,
    thread: Option<JoinHandle<Result<Vec<Request>, PtyError>>>,
    // Held open so the master side never reads EIO between host connections.
    _slave: TTYPort,
}

impl PtyEmulator {
    /// Starts the device thread; `time_scale` > 1 streams faster than real time.
    ///
    /// # Errors
    /// [`PtyError`] when no pty can be opened.
    pub fn spawn(
        cfg: EmulatorConfig,
        revolutions: &[Scan],
        time_scale: f64,
    ) -> Result<Self, PtyError> {
        let (master, slave) = TTYPort::pair()?;
        let path = slave.name().ok_or(PtyError::NoPath)?;
        let mut emu = Emulator::new(cfg);
        for r in revolutions {
            emu.push_revolution(r);
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (scans, rx) = mpsc::channel();
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("rplidar-emulator".into())
            .spawn(move || run(emu, master, &flag, &rx, time_scale.max(1e-3)))?;
        Ok(Self {
            path,
            stop,
            scans,
            thread: Some(thread),
            _slave: slave,
        })
    }

    /// The device path to open (`/dev/pts/N`).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Queues a revolution to stream.
    pub fn push_revolution(&self, scan: Scan) {
        // The thread only ends on stop: a send error then is of no interest.
        let _ = self.scans.send(scan);
    }

    /// Stops the thread and returns every request the device received.
    ///
    /// # Errors
    /// The thread's I/O error, or [`PtyError::Panicked`].
    pub fn stop(mut self) -> Result<Vec<Request>, PtyError> {
        self.join()
    }

    fn join(&mut self) -> Result<Vec<Request>, PtyError> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| PtyError::Panicked)?,
            None => Ok(Vec::new()),
        }
    }
}

impl Drop for PtyEmulator {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// Frames due after `elapsed_s` in `kind`, with the fraction carried in `carry`.
fn frames_due(emu: &Emulator, kind: StreamKind, elapsed_s: f64, carry: &mut f64) -> usize {
    let frame_s = emu.sample_time_us(kind) * 1e-6 * kind.samples_per_frame() as f64;
    let due = *carry + elapsed_s / frame_s.max(1e-9);
    let whole = due.floor().min(10_000.0);
    *carry = (due - whole).min(1.0);
    whole as usize
}

fn run(
    mut emu: Emulator,
    mut port: TTYPort,
    stop: &AtomicBool,
    scans: &Receiver<Scan>,
    time_scale: f64,
) -> Result<Vec<Request>, PtyError> {
    port.set_timeout(Duration::from_millis(2))?;
    let mut buf = [0u8; 512];
    let mut last = Instant::now();
    let mut carry = 0.0;
    while !stop.load(Ordering::Relaxed) {
        while let Ok(s) = scans.try_recv() {
            emu.push_revolution(&s);
        }
        match port.read(&mut buf) {
            Ok(n) => emu.receive(&buf[..n]),
            Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => {}
            // EIO: no host has the other end open right now.
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
        let now = Instant::now();
        let elapsed_s = now.duration_since(last).as_secs_f64() * time_scale;
        last = now;
        match emu.streaming() {
            Some(kind) => emu.stream(frames_due(&emu, kind, elapsed_s, &mut carry)),
            None => carry = 0.0,
        }
        let out = emu.take_output();
        if !out.is_empty() {
            // Nobody reading: the bytes are lost, as on a real line.
            let _ = port.write_all(&out);
        }
    }
    Ok(std::mem::take(&mut emu.log))
}
