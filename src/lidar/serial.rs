//! The RPLIDAR serial transport: one std thread per device, revolutions over a channel.
//!
//! Each session opens the port, stops any running scan, asks GET_INFO and GET_HEALTH,
//! picks the scan mode (`lidar.scan_mode`; `auto` asks GET_LIDAR_CONF for the typical mode
//! on firmware ≥ 1.24), starts the motor (DTR low on A1; PWM through the accessory board on
//! A2/A3 when GET_ACC_BOARD_FLAG says so) and the scan, then decodes until told to stop.
//! When the device disappears, stalls or reports an error the session ends, is logged, and
//! a new one starts after a doubling backoff.

use super::rplidar::request::Request;
use super::rplidar::response::{conf, AnswerType, DeviceInfo, Health, HealthStatus};
use super::rplidar::{Decoder, Event, RevolutionAssembler};
use crate::config::ScanMode;
use crate::perception::Scan;
use serialport::{ClearBuffer, SerialPort};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

/// Why a session with the device ended.
#[derive(Debug, thiserror::Error)]
pub enum SerialError {
    #[error("cannot open {path}: {source}")]
    Open {
        path: String,
        #[source]
        source: serialport::Error,
    },
    #[error("serial I/O: {0}")]
    Io(#[from] std::io::Error),
    #[error("the device did not answer {0} in time")]
    NoAnswer(&'static str),
    #[error("the device reports health error code {0:#06x}")]
    Unhealthy(u16),
    #[error("no revolution for {0:?}")]
    Stalled(Duration),
}

/// How to reach and drive the device.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialConfig {
    pub path: String,
    /// Line rate, bit/s.
    pub baud: u32,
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
    pub backoff_max: Duration,
    /// Revolutions buffered for a slow reader; the oldest are not kept beyond this (newer
    /// revolutions are dropped and counted while it is full).
    pub channel_capacity: usize,
}

impl SerialConfig {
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
        }
    }
}

/// A running transport: revolutions arrive on [`SerialLidar::recv_timeout`]; stop it with
/// [`SerialLidar::stop`] (dropping it stops it too).
pub struct SerialLidar {
    rx: Receiver<Scan>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl SerialLidar {
    /// Starts the device thread. Revolution stamps are seconds since `epoch` at the
    /// receipt of each revolution's first node (monotonic).
    ///
    /// # Errors
    /// Only when the OS refuses a thread; device problems are retried, not returned.
    pub fn spawn(cfg: SerialConfig, epoch: Instant) -> std::io::Result<Self> {
        let c = cfg.clone();
        Self::spawn_sessions("rplidar-serial", &c, move |tx, stop, delivered| {
            session(&cfg, epoch, tx, stop, delivered)
        })
    }

    /// Runs `session` on a new thread until stopped, reconnecting with backoff (shared by
    /// the RPLIDAR and LD19 transports).
    pub(crate) fn spawn_sessions<F>(
        name: &str,
        cfg: &SerialConfig,
        session: F,
    ) -> std::io::Result<Self>
    where
        F: FnMut(&SyncSender<Scan>, &AtomicBool, &mut bool) -> Result<(), SerialError>
            + Send
            + 'static,
    {
        let (tx, rx) = mpsc::sync_channel(cfg.channel_capacity.max(1));
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let cfg = cfg.clone();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || supervise(&cfg, &tx, &flag, session))?;
        Ok(Self {
            rx,
            stop,
            thread: Some(thread),
        })
    }

    /// The next revolution, waiting at most `timeout`.
    ///
    /// # Errors
    /// `Timeout` when none came, `Disconnected` after the thread ended.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Scan, RecvTimeoutError> {
        self.rx.recv_timeout(timeout)
    }

    /// Stops the scan and the motor and joins the thread.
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
fn supervise<F>(cfg: &SerialConfig, tx: &SyncSender<Scan>, stop: &AtomicBool, mut session: F)
where
    F: FnMut(&SyncSender<Scan>, &AtomicBool, &mut bool) -> Result<(), SerialError>,
{
    let mut backoff = cfg.backoff_min;
    while !stop.load(Ordering::Relaxed) {
        let mut delivered = false;
        match session(tx, stop, &mut delivered) {
            Ok(()) => return,
            Err(e) => {
                if delivered {
                    backoff = cfg.backoff_min;
                }
                warn!(path = %cfg.path, error = %e, ?backoff, "lidar: session ended, reconnecting");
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

struct Link {
    port: Box<dyn SerialPort>,
    decoder: Decoder,
    events: Vec<Event>,
    buf: Vec<u8>,
}

impl Link {
    fn send(&mut self, r: &Request) -> Result<(), SerialError> {
        self.port.write_all(&r.to_bytes())?;
        Ok(())
    }

    /// Reads once (up to the port timeout) and decodes; `Ok(0)` on timeout.
    fn pump(&mut self) -> Result<usize, SerialError> {
        match self.port.read(&mut self.buf) {
            Ok(0) => Err(SerialError::Io(std::io::ErrorKind::UnexpectedEof.into())),
            Ok(n) => {
                self.decoder.feed(&self.buf[..n], &mut self.events);
                Ok(n)
            }
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e.into()),
        }
    }

    /// Sends `r` and waits for the first event `want` accepts.
    fn ask<T>(
        &mut self,
        r: &Request,
        what: &'static str,
        timeout: Duration,
        want: impl Fn(&Event) -> Option<T>,
    ) -> Result<T, SerialError> {
        self.decoder.reset();
        self.events.clear();
        self.send(r)?;
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            self.pump()?;
            if let Some(t) = self.events.drain(..).find_map(|e| want(&e)) {
                return Ok(t);
            }
        }
        Err(SerialError::NoAnswer(what))
    }

    fn conf(
        &mut self,
        entry: u32,
        mode: Option<u16>,
        timeout: Duration,
    ) -> Result<Vec<u8>, SerialError> {
        let extra = mode.map(|m| m.to_le_bytes().to_vec()).unwrap_or_default();
        let r = Request::GetLidarConf { entry, extra };
        self.ask(&r, "GET_LIDAR_CONF", timeout, |e| match e {
            Event::Conf(c) if c.entry == entry => Some(c.value.clone()),
            _ => None,
        })
    }
}

fn open(cfg: &SerialConfig) -> Result<Link, SerialError> {
    let port = open_port(cfg)?;
    Ok(Link {
        port,
        decoder: Decoder::new(),
        events: Vec::new(),
        buf: vec![0; 4096],
    })
}

/// Opens the port with a short read timeout.
pub(crate) fn open_port(cfg: &SerialConfig) -> Result<Box<dyn SerialPort>, SerialError> {
    serialport::new(&cfg.path, cfg.baud)
        .timeout(Duration::from_millis(20))
        .open()
        .map_err(|source| SerialError::Open {
            path: cfg.path.clone(),
            source,
        })
}

fn session(
    cfg: &SerialConfig,
    epoch: Instant,
    tx: &SyncSender<Scan>,
    stop: &AtomicBool,
    delivered: &mut bool,
) -> Result<(), SerialError> {
    let mut link = open(cfg)?;
    link.send(&Request::Stop)?;
    std::thread::sleep(Duration::from_millis(2));
    let _ = link.port.clear(ClearBuffer::Input);
    let info = link.ask(
        &Request::GetInfo,
        "GET_INFO",
        cfg.answer_timeout,
        |e| match e {
            Event::Info(i) => Some(*i),
            _ => None,
        },
    )?;
    info!(path = %cfg.path, model = info.model, firmware = format!("{}.{:02}", info.firmware_major, info.firmware_minor), hardware = info.hardware, "rplidar: connected");
    check_health(&mut link, cfg)?;
    start_motor(&mut link, cfg);
    let scan = choose_scan(&mut link, cfg, &info);
    info!(request = ?scan, "rplidar: starting scan");
    link.decoder.reset();
    link.events.clear();
    link.send(&scan)?;
    let result = stream(&mut link, cfg, epoch, tx, stop, delivered);
    // Best effort: the port may be gone already.
    let _ = link.send(&Request::Stop);
    let _ = link.send(&Request::SetMotorPwm { pwm: 0 });
    let _ = link.port.write_data_terminal_ready(true);
    result
}

fn check_health(link: &mut Link, cfg: &SerialConfig) -> Result<(), SerialError> {
    let h: Health = link.ask(
        &Request::GetHealth,
        "GET_HEALTH",
        cfg.answer_timeout,
        |e| match e {
            Event::Health(h) => Some(*h),
            _ => None,
        },
    )?;
    match h.status {
        HealthStatus::Good => Ok(()),
        HealthStatus::Error => {
            // A reset clears a latched error; the next session asks again.
            let _ = link.send(&Request::Reset);
            Err(SerialError::Unhealthy(h.error_code))
        }
        status => {
            warn!(?status, code = h.error_code, "rplidar: health warning");
            Ok(())
        }
    }
}

/// A1: the motor runs while DTR is low. A2/A3: PWM through the accessory board, if it says
/// it has one. Failures (a pty has no DTR) are not fatal.
fn start_motor(link: &mut Link, cfg: &SerialConfig) {
    if let Err(e) = link.port.write_data_terminal_ready(false) {
        debug!(error = %e, "rplidar: cannot clear DTR");
    }
    let flag = link.ask(
        &Request::GetAccBoardFlag { flag: 0 },
        "GET_ACC_BOARD_FLAG",
        cfg.answer_timeout / 4,
        |e| match e {
            Event::Response {
                answer: AnswerType::Other(0xFF),
                payload,
            } if payload.len() >= 4 => Some(payload[0] & 1 == 1),
            _ => None,
        },
    );
    if flag.unwrap_or(false) {
        let _ = link.send(&Request::SetMotorPwm { pwm: cfg.motor_pwm });
    }
}

/// The scan request for `lidar.scan_mode`. Express and dense need the device's mode id for
/// that answer type (firmware ≥ 1.24 lists them); older devices get legacy express mode 0.
fn choose_scan(link: &mut Link, cfg: &SerialConfig, info: &DeviceInfo) -> Request {
    let express = |id: u16| Request::ExpressScan {
        working_mode: id as u8,
        flags: 0,
        param: 0,
    };
    let has_conf = info.firmware() >= 0x0118;
    let t = cfg.answer_timeout / 2;
    let answer_of = |link: &mut Link, id: u16| {
        link.conf(conf::SCAN_MODE_ANS_TYPE, Some(id), t)
            .ok()
            .and_then(|v| v.first().copied())
    };
    let want = match cfg.scan_mode {
        ScanMode::Standard => return Request::Scan,
        ScanMode::Express => AnswerType::Capsuled,
        ScanMode::Dense => AnswerType::DenseCapsuled,
        ScanMode::Auto if has_conf => {
            let typical = link.conf(conf::SCAN_MODE_TYPICAL, None, t).ok();
            let id = typical.and_then(|v| Some(u16::from_le_bytes(v.get(..2)?.try_into().ok()?)));
            return match id.map(|id| (id, answer_of(link, id))) {
                Some((id, Some(0x82 | 0x85))) => express(id),
                _ => Request::Scan,
            };
        }
        ScanMode::Auto => return Request::Scan,
    };
    if !has_conf {
        return if want == AnswerType::Capsuled {
            express(0)
        } else {
            Request::Scan
        };
    }
    let count = link
        .conf(conf::SCAN_MODE_COUNT, None, t)
        .ok()
        .and_then(|v| Some(u16::from_le_bytes(v.get(..2)?.try_into().ok()?)));
    (0..count.unwrap_or(0).min(16))
        .find(|&id| answer_of(link, id) == Some(want.to_byte()))
        .map_or_else(
            || {
                warn!(
                    ?want,
                    "rplidar: device lists no such scan mode, using standard"
                );
                Request::Scan
            },
            express,
        )
}

fn stream(
    link: &mut Link,
    cfg: &SerialConfig,
    epoch: Instant,
    tx: &SyncSender<Scan>,
    stop: &AtomicBool,
    delivered: &mut bool,
) -> Result<(), SerialError> {
    let mut asm = RevolutionAssembler::new();
    let mut last_revolution = Instant::now();
    let mut dropped = 0u64;
    while !stop.load(Ordering::Relaxed) {
        link.pump()?;
        if last_revolution.elapsed() > cfg.stall_timeout {
            return Err(SerialError::Stalled(cfg.stall_timeout));
        }
        let now_s = epoch.elapsed().as_secs_f64();
        for e in link.events.drain(..) {
            let Event::Node(n) = e else { continue };
            let Some(scan) = asm.push(&n, now_s) else {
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

/// Sends a revolution without blocking; false when the reader is gone. A full channel drops
/// the revolution (the reader wants the newest, not a backlog).
pub(crate) fn deliver(
    tx: &SyncSender<Scan>,
    scan: Scan,
    delivered: &mut bool,
    dropped: &mut u64,
) -> bool {
    match tx.try_send(scan) {
        Ok(()) => *delivered = true,
        Err(TrySendError::Full(_)) => {
            *dropped += 1;
            debug!(
                dropped = *dropped,
                "lidar: reader is behind, revolution dropped"
            );
        }
        Err(TrySendError::Disconnected(_)) => return false,
    }
    true
}
