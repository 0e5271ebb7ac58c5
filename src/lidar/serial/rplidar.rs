//! The RPLIDAR protocol on a serial session: the requests before the scan, the decoding of
//! the measurement stream, and the requests that stop the scan and the motor.

use super::session::{Port, Protocol};
use super::{SerialConfig, SerialError};
use crate::config::ScanMode;
use crate::lidar::rplidar::request::Request;
use crate::lidar::rplidar::response::{conf, AnswerType, DeviceInfo, Health, HealthStatus};
use crate::lidar::rplidar::{Decoder, Event, Node};
use serialport::ClearBuffer;
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

/// The device's decoder and the events it has decoded and not yet consumed.
#[derive(Default)]
pub(super) struct Rplidar {
    decoder: Decoder,
    events: Vec<Event>,
}

impl Protocol for Rplidar {
    const THREAD: &'static str = "rplidar-serial";

    /// Stops any running scan, asks GET_INFO and GET_HEALTH, starts the motor and the scan.
    fn start(&mut self, port: &mut Port, cfg: &SerialConfig) -> Result<(), SerialError> {
        send(port, &Request::Stop)?;
        std::thread::sleep(Duration::from_millis(2));
        let _ = port.device.clear(ClearBuffer::Input);
        let info = self.ask(
            port,
            &Request::GetInfo,
            "GET_INFO",
            cfg.answer_timeout,
            |e| match e {
                Event::Info(i) => Some(*i),
                _ => None,
            },
        )?;
        info!(path = %cfg.path, model = info.model, firmware = format!("{}.{:02}", info.firmware_major, info.firmware_minor), hardware = info.hardware, "rplidar: connected");
        self.check_health(port, cfg)?;
        self.start_motor(port, cfg);
        let scan = self.choose_scan(port, cfg, &info);
        info!(request = ?scan, "rplidar: starting scan");
        self.decoder.reset();
        self.events.clear();
        send(port, &scan)
    }

    fn feed(&mut self, bytes: &[u8], nodes: &mut Vec<Node>) {
        self.decoder.feed(bytes, &mut self.events);
        nodes.extend(self.events.drain(..).filter_map(|e| match e {
            Event::Node(n) => Some(n),
            _ => None,
        }));
    }

    fn finish(&mut self, port: &mut Port) {
        let _ = send(port, &Request::Stop);
        let _ = send(port, &Request::SetMotorPwm { pwm: 0 });
        let _ = port.device.write_data_terminal_ready(true);
    }
}

fn send(port: &mut Port, r: &Request) -> Result<(), SerialError> {
    port.device.write_all(&r.to_bytes())?;
    Ok(())
}

impl Rplidar {
    /// Sends `r` and waits for the first event `want` accepts.
    fn ask<T>(
        &mut self,
        port: &mut Port,
        r: &Request,
        what: &'static str,
        timeout: Duration,
        want: impl Fn(&Event) -> Option<T>,
    ) -> Result<T, SerialError> {
        self.decoder.reset();
        self.events.clear();
        send(port, r)?;
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            self.decoder.feed(port.read()?, &mut self.events);
            if let Some(t) = self.events.drain(..).find_map(|e| want(&e)) {
                return Ok(t);
            }
        }
        Err(SerialError::NoAnswer(what))
    }

    fn conf(
        &mut self,
        port: &mut Port,
        entry: u32,
        mode: Option<u16>,
        timeout: Duration,
    ) -> Result<Vec<u8>, SerialError> {
        let extra = mode.map(|m| m.to_le_bytes().to_vec()).unwrap_or_default();
        let r = Request::GetLidarConf { entry, extra };
        self.ask(port, &r, "GET_LIDAR_CONF", timeout, |e| match e {
            Event::Conf(c) if c.entry == entry => Some(c.value.clone()),
            _ => None,
        })
    }

    fn check_health(&mut self, port: &mut Port, cfg: &SerialConfig) -> Result<(), SerialError> {
        let h: Health = self.ask(
            port,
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
                let _ = send(port, &Request::Reset);
                Err(SerialError::Unhealthy(h.error_code))
            }
            status => {
                warn!(?status, code = h.error_code, "rplidar: health warning");
                Ok(())
            }
        }
    }

    /// A1: the motor runs while DTR is low. A2/A3: PWM through the accessory board, if it
    /// says it has one. Failures (a pty has no DTR) are not fatal.
    fn start_motor(&mut self, port: &mut Port, cfg: &SerialConfig) {
        if let Err(e) = port.device.write_data_terminal_ready(false) {
            debug!(error = %e, "rplidar: cannot clear DTR");
        }
        let flag = self.ask(
            port,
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
            let _ = send(port, &Request::SetMotorPwm { pwm: cfg.motor_pwm });
        }
    }

    /// The scan request for `lidar.scan_mode`. Express and dense need the device's mode id
    /// for that answer type (firmware ≥ 1.24 lists them); older devices get legacy express
    /// mode 0.
    fn choose_scan(&mut self, port: &mut Port, cfg: &SerialConfig, info: &DeviceInfo) -> Request {
        let express = |id: u16| Request::ExpressScan {
            working_mode: id as u8,
            flags: 0,
            param: 0,
        };
        let has_conf = info.firmware() >= 0x0118;
        let t = cfg.answer_timeout / 2;
        let answer_of = |rp: &mut Self, port: &mut Port, id: u16| {
            rp.conf(port, conf::SCAN_MODE_ANS_TYPE, Some(id), t)
                .ok()
                .and_then(|v| v.first().copied())
        };
        let want = match cfg.scan_mode {
            ScanMode::Standard => return Request::Scan,
            ScanMode::Express => AnswerType::Capsuled,
            ScanMode::Dense => AnswerType::DenseCapsuled,
            ScanMode::Auto if has_conf => {
                let typical = self.conf(port, conf::SCAN_MODE_TYPICAL, None, t).ok();
                let id =
                    typical.and_then(|v| Some(u16::from_le_bytes(v.get(..2)?.try_into().ok()?)));
                return match id.map(|id| (id, answer_of(self, port, id))) {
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
        let count = self
            .conf(port, conf::SCAN_MODE_COUNT, None, t)
            .ok()
            .and_then(|v| Some(u16::from_le_bytes(v.get(..2)?.try_into().ok()?)));
        (0..count.unwrap_or(0).min(16))
            .find(|&id| answer_of(self, port, id) == Some(want.to_byte()))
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
}
