//! An RPLIDAR device emulator, sans-IO: request bytes in, response bytes out.
//!
//! It answers what Slamtec's SDK asks a firmware ≥ 1.24 device before scanning — GET_INFO,
//! GET_HEALTH, GET_SAMPLERATE, GET_ACC_BOARD_FLAG and GET_LIDAR_CONF (scan-mode count,
//! typical mode, each mode's sample time, maximum distance, answer type and name, desired
//! rotation speed) — then streams the revolutions it is given as standard nodes, express
//! capsules or dense capsules. STOP ends a stream; RESET also prints a boot banner, as the
//! real device does. `morphoplan sitl` and the tests drive it through [`pty`].

pub mod frames;
pub mod pty;

use crate::lidar::rplidar::request::Request;
use crate::lidar::rplidar::response::{
    conf, AnswerType, Descriptor, DeviceInfo, Health, HealthStatus, LidarConf, SampleRate,
};
use crate::lidar::rplidar::RequestDecoder;
use crate::perception::Scan;
use frames::{FrameStream, StreamKind};

/// What the emulated device reports about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// The GET_INFO answer.
    pub info: DeviceInfo,
    /// The typical scan mode (what GET_LIDAR_CONF recommends).
    pub typical: StreamKind,
    /// Time per sample in the standard mode …
    pub standard_us: f64,
    /// … express …
    pub express_us: f64,
    /// … and dense, µs.
    pub dense_us: f64,
    /// Maximum distance reported per mode, m.
    pub max_distance_m: f64,
    /// Desired rotation speed, rpm (DESIRED_ROT_FREQ) …
    pub rpm: u16,
    /// … and its PWM duty.
    pub pwm: u16,
}

impl Default for EmulatorConfig {
    /// An A2-like device with firmware 1.29: 2 k samples/s standard, 4 k express, 8 k dense.
    fn default() -> Self {
        Self {
            info: DeviceInfo {
                model: 0x28,
                firmware_minor: 29,
                firmware_major: 1,
                hardware: 5,
                serial: *b"MORPHOPLAN-EMU01",
            },
            typical: StreamKind::Express,
            standard_us: 500.0,
            express_us: 250.0,
            dense_us: 125.0,
            max_distance_m: 12.0,
            rpm: 600,
            pwm: 660,
        }
    }
}

/// Scan-mode ids of GET_LIDAR_CONF, in the order `[Standard, Express, Dense]`.
const MODES: [(StreamKind, &str, AnswerType); 3] = [
    (StreamKind::Standard, "Standard", AnswerType::Measurement),
    (StreamKind::Express, "Express", AnswerType::Capsuled),
    (StreamKind::Dense, "DenseBoost", AnswerType::DenseCapsuled),
];

/// The boot banner a device prints after RESET (text, no protocol framing).
pub const BOOT_BANNER: &[u8] =
    b"RP LIDAR System.\r\nFirmware Ver 1.29 - emulated\r\nHardware Rev 5\r\n";

/// The emulated device.
#[derive(Debug)]
pub struct Emulator {
    cfg: EmulatorConfig,
    requests: RequestDecoder,
    frames: FrameStream,
    streaming: Option<StreamKind>,
    out: Vec<u8>,
    /// Last motor command: PWM duty or rpm, as received.
    pub motor: Option<Request>,
    /// Every request received, for tests and logs.
    pub log: Vec<Request>,
}

impl Emulator {
    /// A device with `cfg`, idle, its motor stopped.
    pub fn new(cfg: EmulatorConfig) -> Self {
        Self {
            cfg,
            requests: RequestDecoder::new(),
            frames: FrameStream::default(),
            streaming: None,
            out: Vec::new(),
            motor: None,
            log: Vec::new(),
        }
    }

    /// Queues a revolution (sensor frame, angles clockwise) to stream after the queued ones;
    /// the last one repeats while nothing new is queued.
    pub fn push_revolution(&mut self, scan: &Scan) {
        self.frames.push_revolution(scan);
    }

    /// Revolutions queued and not yet streamed.
    pub fn queued(&self) -> usize {
        self.frames.queued()
    }

    /// Samples of the revolution being streamed that are still to go.
    pub fn remaining(&self) -> usize {
        self.frames.remaining()
    }

    /// The mode being streamed, if a scan is running.
    pub fn streaming(&self) -> Option<StreamKind> {
        self.streaming
    }

    /// Time per sample of `kind`, µs.
    pub fn sample_time_us(&self, kind: StreamKind) -> f64 {
        match kind {
            StreamKind::Standard => self.cfg.standard_us,
            StreamKind::Express => self.cfg.express_us,
            StreamKind::Dense => self.cfg.dense_us,
        }
    }

    /// Takes host bytes; responses go to the output buffer.
    pub fn receive(&mut self, bytes: &[u8]) {
        for r in self.requests.feed(bytes) {
            self.handle(&r);
            self.log.push(r);
        }
    }

    /// Appends up to `frames` measurement frames (nodes or capsules) when scanning.
    pub fn stream(&mut self, frames: usize) {
        let Some(kind) = self.streaming else { return };
        for _ in 0..frames {
            if !self.frames.next_frame(kind, &mut self.out) {
                break;
            }
        }
    }

    /// Everything produced so far, emptying the buffer.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    fn answer(&mut self, answer: AnswerType, payload: &[u8]) {
        let d = Descriptor::single(payload.len() as u32, answer);
        self.out.extend(d.encode());
        self.out.extend_from_slice(payload);
    }

    fn start(&mut self, kind: StreamKind) {
        let (len, answer) = match kind {
            StreamKind::Standard => (5, AnswerType::Measurement),
            StreamKind::Express => (84, AnswerType::Capsuled),
            StreamKind::Dense => (84, AnswerType::DenseCapsuled),
        };
        self.out.extend(Descriptor::multiple(len, answer).encode());
        self.frames.restart();
        self.streaming = Some(kind);
    }

    fn handle(&mut self, r: &Request) {
        match r {
            Request::Stop => self.streaming = None,
            Request::Reset => {
                self.streaming = None;
                self.out.extend_from_slice(BOOT_BANNER);
            }
            Request::Scan | Request::ForceScan => self.start(StreamKind::Standard),
            Request::ExpressScan { working_mode, .. } => self.start(match working_mode {
                2 => StreamKind::Dense,
                _ => StreamKind::Express,
            }),
            Request::MotorSpeedCtrl { .. } | Request::SetMotorPwm { .. } => {
                self.motor = Some(r.clone())
            }
            // A scanning device ignores queries until STOP.
            _ if self.streaming.is_some() => {}
            Request::GetInfo => self.answer(AnswerType::DevInfo, &self.cfg.info.encode()),
            Request::GetHealth => {
                let h = Health {
                    status: HealthStatus::Good,
                    error_code: 0,
                };
                self.answer(AnswerType::DevHealth, &h.encode());
            }
            Request::GetSampleRate => {
                let s = SampleRate {
                    standard_us: self.cfg.standard_us.round() as u16,
                    express_us: self.cfg.express_us.round() as u16,
                };
                self.answer(AnswerType::SampleRate, &s.encode());
            }
            // Bit 0: the accessory board drives the motor by PWM (A2/A3).
            Request::GetAccBoardFlag { .. } => {
                self.answer(AnswerType::Other(0xFF), &1u32.to_le_bytes())
            }
            Request::GetLidarConf { entry, extra } => {
                let value = self.conf_value(*entry, extra);
                let c = LidarConf {
                    entry: *entry,
                    value,
                };
                self.answer(AnswerType::LidarConf, &c.encode());
            }
            Request::Other { .. } => {}
        }
    }

    /// The value bytes of a GET_LIDAR_CONF entry; per-mode entries take the mode id as u16.
    fn conf_value(&self, entry: u32, extra: &[u8]) -> Vec<u8> {
        let id = extra
            .get(..2)
            .map_or(0, |b| usize::from(u16::from_le_bytes([b[0], b[1]])));
        let mode = MODES.get(id).copied().unwrap_or(MODES[0]);
        let q8 = |v: f64| ((v * 256.0).round() as u32).to_le_bytes().to_vec();
        match entry {
            conf::SCAN_MODE_COUNT => (MODES.len() as u16).to_le_bytes().to_vec(),
            conf::SCAN_MODE_TYPICAL => {
                let id = MODES
                    .iter()
                    .position(|m| m.0 == self.cfg.typical)
                    .unwrap_or(0);
                (id as u16).to_le_bytes().to_vec()
            }
            conf::SCAN_MODE_US_PER_SAMPLE => q8(self.sample_time_us(mode.0)),
            conf::SCAN_MODE_MAX_DISTANCE => q8(self.cfg.max_distance_m),
            conf::SCAN_MODE_ANS_TYPE => vec![mode.2.to_byte()],
            conf::SCAN_MODE_NAME => {
                let mut name = mode.1.as_bytes().to_vec();
                name.push(0);
                name
            }
            conf::DESIRED_ROT_FREQ | conf::MIN_ROT_FREQ | conf::MAX_ROT_FREQ => {
                let mut v = self.cfg.rpm.to_le_bytes().to_vec();
                v.extend(self.cfg.pwm.to_le_bytes());
                v
            }
            // Unknown entries: a zero u32 rather than nothing, so no reader trips on an
            // empty answer.
            _ => vec![0; 4],
        }
    }
}

#[cfg(test)]
mod tests;
