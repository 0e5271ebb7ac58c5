//! One RPLIDAR session: the requests before the scan, then the measurement stream.

use super::{deliver, open_port, SerialConfig, SerialError};
use crate::config::ScanMode;
use crate::lidar::rplidar::request::Request;
use crate::lidar::rplidar::response::{conf, AnswerType, DeviceInfo, Health, HealthStatus};
use crate::lidar::rplidar::{Decoder, Event, RevolutionAssembler};
use crate::perception::Scan;
use serialport::{ClearBuffer, SerialPort};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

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

pub(super) fn session(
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
