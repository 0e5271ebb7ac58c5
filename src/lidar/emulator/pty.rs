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
    /// No pseudo-terminal pair could be opened.
    #[error("cannot open a pseudo-terminal pair: {0}")]
    Open(#[from] serialport::Error),
    /// The pty has no device path to hand to the host.
    #[error("the pseudo-terminal has no path")]
    NoPath,
    /// Reading or writing the pty failed.
    #[error("pseudo-terminal I/O failed: {0}")]
    Io(#[from] std::io::Error),
    /// The emulator thread panicked.
    #[error("the emulator thread panicked")]
    Panicked,
}

/// Where the emulator's revolutions come from when none is queued: called as the current
/// one nears its end, so each revolution is as fresh as the device would measure it (the
/// simulator ray-casts it from the vehicle's pose at that moment).
pub type RevolutionSource = Box<dyn FnMut() -> Scan + Send>;

/// Samples before the end of a revolution at which the source is asked for the next one.
const SOURCE_LEAD_SAMPLES: usize = 48;

/// A running emulator behind a pty; stop it with [`PtyEmulator::stop`] (dropping it also
/// stops and joins the thread).
pub struct PtyEmulator {
    path: String,
    stop: Arc<AtomicBool>,
    silent: Arc<AtomicBool>,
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
        Self::start(cfg, revolutions, time_scale, None)
    }

    /// Starts the device thread streaming in real time the revolutions `source` makes.
    ///
    /// # Errors
    /// [`PtyError`] when no pty can be opened.
    pub fn spawn_source(cfg: EmulatorConfig, source: RevolutionSource) -> Result<Self, PtyError> {
        Self::start(cfg, &[], 1.0, Some(source))
    }

    fn start(
        cfg: EmulatorConfig,
        revolutions: &[Scan],
        time_scale: f64,
        source: Option<RevolutionSource>,
    ) -> Result<Self, PtyError> {
        let (master, slave) = TTYPort::pair()?;
        let path = slave.name().ok_or(PtyError::NoPath)?;
        let mut emu = Emulator::new(cfg);
        for r in revolutions {
            emu.push_revolution(r);
        }
        let stop = Arc::new(AtomicBool::new(false));
        let silent = Arc::new(AtomicBool::new(false));
        let (scans, rx) = mpsc::channel();
        let device = Device {
            stop: stop.clone(),
            silent: silent.clone(),
            scans: rx,
            time_scale: time_scale.max(1e-3),
            source,
        };
        let thread = std::thread::Builder::new()
            .name("rplidar-emulator".into())
            .spawn(move || device.run(emu, master))?;
        Ok(Self {
            path,
            stop,
            silent,
            scans,
            thread: Some(thread),
            _slave: slave,
        })
    }

    /// A stalled device: while set, it neither answers nor streams (bytes sent to it are lost).
    pub fn set_silent(&self, silent: bool) {
        self.silent.store(silent, Ordering::Relaxed);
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

/// The device thread's inputs.
struct Device {
    stop: Arc<AtomicBool>,
    silent: Arc<AtomicBool>,
    scans: Receiver<Scan>,
    time_scale: f64,
    source: Option<RevolutionSource>,
}

impl Device {
    fn run(mut self, mut emu: Emulator, mut port: TTYPort) -> Result<Vec<Request>, PtyError> {
        port.set_timeout(Duration::from_millis(2))?;
        let mut buf = [0u8; 512];
        let mut last = Instant::now();
        let mut carry = 0.0;
        while !self.stop.load(Ordering::Relaxed) {
            while let Ok(s) = self.scans.try_recv() {
                emu.push_revolution(&s);
            }
            let silent = self.silent.load(Ordering::Relaxed);
            match port.read(&mut buf) {
                Ok(n) if !silent => emu.receive(&buf[..n]),
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => {}
                // EIO: no host has the other end open right now.
                Err(_) => std::thread::sleep(Duration::from_millis(5)),
            }
            let now = Instant::now();
            let elapsed_s = now.duration_since(last).as_secs_f64() * self.time_scale;
            last = now;
            if let Some(src) = self.source.as_mut() {
                let due = emu.queued() == 0 && emu.remaining() <= SOURCE_LEAD_SAMPLES;
                if due && emu.streaming().is_some() {
                    emu.push_revolution(&src());
                }
            }
            match emu.streaming() {
                Some(kind) if !silent => emu.stream(frames_due(&emu, kind, elapsed_s, &mut carry)),
                _ => carry = 0.0,
            }
            let out = emu.take_output();
            if !out.is_empty() && !silent {
                // Nobody reading: the bytes are lost, as on a real line.
                let _ = port.write_all(&out);
            }
        }
        Ok(std::mem::take(&mut emu.log))
    }
}
