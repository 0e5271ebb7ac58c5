//! Device → host response descriptors and single-response payloads.
//!
//! Descriptor (7 bytes): `A5 5A L0 L1 L2 L3 T` where `u32::from_le_bytes(L0..L3)` holds the
//! response length in bits 0..30 and the send mode in bits 30..32 (0 = single response,
//! 1 = multiple: an endless stream of `length`-byte frames), and `T` is the answer type.

use super::{RplidarError, SYNC_5A, SYNC_A5};

/// Answer (data) types of the descriptor's last byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerType {
    /// 0x04: GET_INFO, 20 bytes.
    DevInfo,
    /// 0x06: GET_HEALTH, 3 bytes.
    DevHealth,
    /// 0x15: GET_SAMPLERATE, 4 bytes.
    SampleRate,
    /// 0x20: GET_LIDAR_CONF, 4-byte entry + value.
    LidarConf,
    /// 0x81: standard SCAN nodes, 5 bytes each.
    Measurement,
    /// 0x82: express legacy capsules, 84 bytes each.
    Capsuled,
    /// 0x84: ultra capsules (A2/A3 boost), 132 bytes each: recognized, not decoded.
    UltraCapsuled,
    /// 0x85: dense capsules, 84 bytes each.
    DenseCapsuled,
    /// Any other answer type byte.
    Other(u8),
}

impl AnswerType {
    /// The answer type of a descriptor's last byte.
    pub fn from_byte(b: u8) -> Self {
        match b {
            0x04 => Self::DevInfo,
            0x06 => Self::DevHealth,
            0x15 => Self::SampleRate,
            0x20 => Self::LidarConf,
            0x81 => Self::Measurement,
            0x82 => Self::Capsuled,
            0x84 => Self::UltraCapsuled,
            0x85 => Self::DenseCapsuled,
            other => Self::Other(other),
        }
    }

    /// The descriptor byte of this answer type.
    pub fn to_byte(self) -> u8 {
        match self {
            Self::DevInfo => 0x04,
            Self::DevHealth => 0x06,
            Self::SampleRate => 0x15,
            Self::LidarConf => 0x20,
            Self::Measurement => 0x81,
            Self::Capsuled => 0x82,
            Self::UltraCapsuled => 0x84,
            Self::DenseCapsuled => 0x85,
            Self::Other(b) => b,
        }
    }
}

/// A response descriptor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Descriptor {
    /// Response (or frame, in multiple mode) length, bytes (30 bits).
    pub length: u32,
    /// Multiple-response mode: a stream of frames follows until STOP.
    pub multiple: bool,
    /// What the response holds.
    pub answer: AnswerType,
}

impl Descriptor {
    /// Encoded size, bytes.
    pub const SIZE: usize = 7;

    /// A descriptor for one response of `length` bytes.
    pub fn single(length: u32, answer: AnswerType) -> Self {
        Self {
            length,
            multiple: false,
            answer,
        }
    }

    /// A descriptor for a stream of `length`-byte frames.
    pub fn multiple(length: u32, answer: AnswerType) -> Self {
        Self {
            length,
            multiple: true,
            answer,
        }
    }

    /// The descriptor's 7 bytes.
    pub fn encode(&self) -> [u8; 7] {
        let word = (self.length & 0x3FFF_FFFF) | (u32::from(self.multiple) << 30);
        let l = word.to_le_bytes();
        [
            SYNC_A5,
            SYNC_5A,
            l[0],
            l[1],
            l[2],
            l[3],
            self.answer.to_byte(),
        ]
    }

    /// Decodes 7 bytes starting with `A5 5A`; `None` if the sync bytes are wrong.
    pub fn decode(b: &[u8; 7]) -> Option<Self> {
        if b[0] != SYNC_A5 || b[1] != SYNC_5A {
            return None;
        }
        let word = u32::from_le_bytes([b[2], b[3], b[4], b[5]]);
        Some(Self {
            length: word & 0x3FFF_FFFF,
            multiple: (word >> 30) == 1,
            answer: AnswerType::from_byte(b[6]),
        })
    }
}

fn need(what: &'static str, p: &[u8], n: usize) -> Result<(), RplidarError> {
    if p.len() < n {
        return Err(RplidarError::ShortPayload {
            what,
            need: n,
            got: p.len(),
        });
    }
    Ok(())
}

/// GET_INFO answer (20 bytes): `model u8, firmware_minor u8, firmware_major u8,
/// hardware u8, serial [u8; 16]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Model id.
    pub model: u8,
    /// Firmware version, minor part.
    pub firmware_minor: u8,
    /// Firmware version, major part.
    pub firmware_major: u8,
    /// Hardware revision.
    pub hardware: u8,
    /// Serial number, 16 raw bytes.
    pub serial: [u8; 16],
}

impl DeviceInfo {
    /// Encoded size, bytes.
    pub const SIZE: usize = 20;

    /// Firmware version as `major << 8 | minor` (the SDK's convention: 1.24 = 0x0118).
    pub fn firmware(&self) -> u16 {
        u16::from(self.firmware_major) << 8 | u16::from(self.firmware_minor)
    }

    /// # Errors
    /// [`RplidarError::ShortPayload`] below 20 bytes.
    pub fn decode(p: &[u8]) -> Result<Self, RplidarError> {
        need("GET_INFO", p, Self::SIZE)?;
        let mut serial = [0; 16];
        serial.copy_from_slice(&p[4..20]);
        Ok(Self {
            model: p[0],
            firmware_minor: p[1],
            firmware_major: p[2],
            hardware: p[3],
            serial,
        })
    }

    /// The answer's 20 bytes.
    pub fn encode(&self) -> [u8; 20] {
        let mut b = [0; 20];
        b[..4].copy_from_slice(&[
            self.model,
            self.firmware_minor,
            self.firmware_major,
            self.hardware,
        ]);
        b[4..].copy_from_slice(&self.serial);
        b
    }
}

/// Device health status byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HealthStatus {
    /// Status 0: working.
    Good,
    /// Status 1: working, with a warning.
    Warning,
    /// Status 2: a hardware fault (a RESET may clear it).
    Error,
    /// Any other status byte.
    Unknown(u8),
}

/// GET_HEALTH answer (3 bytes): `status u8 (0 good, 1 warning, 2 error), error_code u16 LE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Health {
    /// The reported status.
    pub status: HealthStatus,
    /// The device's error code (0 when good).
    pub error_code: u16,
}

impl Health {
    /// Encoded size, bytes.
    pub const SIZE: usize = 3;

    /// # Errors
    /// [`RplidarError::ShortPayload`] below 3 bytes.
    pub fn decode(p: &[u8]) -> Result<Self, RplidarError> {
        need("GET_HEALTH", p, Self::SIZE)?;
        let status = match p[0] {
            0 => HealthStatus::Good,
            1 => HealthStatus::Warning,
            2 => HealthStatus::Error,
            other => HealthStatus::Unknown(other),
        };
        Ok(Self {
            status,
            error_code: u16::from_le_bytes([p[1], p[2]]),
        })
    }

    /// The answer's 3 bytes.
    pub fn encode(&self) -> [u8; 3] {
        let s = match self.status {
            HealthStatus::Good => 0,
            HealthStatus::Warning => 1,
            HealthStatus::Error => 2,
            HealthStatus::Unknown(b) => b,
        };
        let e = self.error_code.to_le_bytes();
        [s, e[0], e[1]]
    }
}

/// GET_SAMPLERATE answer (4 bytes): `t_standard_us u16 LE, t_express_us u16 LE`, the time
/// per sample in each mode, µs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleRate {
    /// Time per sample of a standard scan, µs.
    pub standard_us: u16,
    /// Time per sample of an express scan, µs.
    pub express_us: u16,
}

impl SampleRate {
    /// # Errors
    /// [`RplidarError::ShortPayload`] below 4 bytes.
    pub fn decode(p: &[u8]) -> Result<Self, RplidarError> {
        need("GET_SAMPLERATE", p, 4)?;
        Ok(Self {
            standard_us: u16::from_le_bytes([p[0], p[1]]),
            express_us: u16::from_le_bytes([p[2], p[3]]),
        })
    }

    /// The answer's 4 bytes.
    pub fn encode(&self) -> [u8; 4] {
        let a = self.standard_us.to_le_bytes();
        let b = self.express_us.to_le_bytes();
        [a[0], a[1], b[0], b[1]]
    }
}

/// GET_LIDAR_CONF entries (SDK `sl_lidar_cmd.h`).
pub mod conf {
    /// u16 rpm, u16 PWM: the desired rotation speed.
    pub const DESIRED_ROT_FREQ: u32 = 0x01;
    /// u16 rpm, u16 PWM: the slowest rotation speed.
    pub const MIN_ROT_FREQ: u32 = 0x04;
    /// u16 rpm, u16 PWM: the fastest rotation speed.
    pub const MAX_ROT_FREQ: u32 = 0x05;
    /// u16: number of scan modes.
    pub const SCAN_MODE_COUNT: u32 = 0x70;
    /// per mode (u16 id): u32, µs per sample in Q8.
    pub const SCAN_MODE_US_PER_SAMPLE: u32 = 0x71;
    /// per mode: u32, maximum distance in Q8 metres.
    pub const SCAN_MODE_MAX_DISTANCE: u32 = 0x74;
    /// per mode: u8, the answer type the mode streams (0x81, 0x82, 0x84, 0x85).
    pub const SCAN_MODE_ANS_TYPE: u32 = 0x75;
    /// u16: the typical (recommended) scan-mode id.
    pub const SCAN_MODE_TYPICAL: u32 = 0x7C;
    /// per mode: NUL-terminated ASCII name.
    pub const SCAN_MODE_NAME: u32 = 0x7F;
}

/// A GET_LIDAR_CONF answer: `entry u32 LE` echoed, then the value bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LidarConf {
    /// The entry the answer is for ([`conf`]).
    pub entry: u32,
    /// The entry's value bytes (little-endian fields).
    pub value: Vec<u8>,
}

impl LidarConf {
    /// # Errors
    /// [`RplidarError::ShortPayload`] below 4 bytes.
    pub fn decode(p: &[u8]) -> Result<Self, RplidarError> {
        need("GET_LIDAR_CONF", p, 4)?;
        Ok(Self {
            entry: u32::from_le_bytes([p[0], p[1], p[2], p[3]]),
            value: p[4..].to_vec(),
        })
    }

    /// The answer's bytes: the entry, then the value.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = self.entry.to_le_bytes().to_vec();
        b.extend_from_slice(&self.value);
        b
    }

    /// The value as a little-endian u16 (mode count, typical mode).
    pub fn as_u16(&self) -> Option<u16> {
        Some(u16::from_le_bytes(self.value.get(..2)?.try_into().ok()?))
    }

    /// The value as a little-endian u32 (Q8 sample time, Q8 distance).
    pub fn as_u32(&self) -> Option<u32> {
        Some(u32::from_le_bytes(self.value.get(..4)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptors_golden() {
        // Standard SCAN: 5-byte frames, multiple (bit 30 → byte 5 = 0x40), type 0x81.
        let d = Descriptor::multiple(5, AnswerType::Measurement);
        assert_eq!(d.encode(), [0xA5, 0x5A, 0x05, 0x00, 0x00, 0x40, 0x81]);
        // GET_INFO: 20 bytes (0x14), single, type 0x04.
        let d = Descriptor::single(20, AnswerType::DevInfo);
        assert_eq!(d.encode(), [0xA5, 0x5A, 0x14, 0x00, 0x00, 0x00, 0x04]);
        assert_eq!(Descriptor::decode(&d.encode()), Some(d));
        assert_eq!(Descriptor::decode(&[0xA5, 0x00, 0, 0, 0, 0, 0]), None);
    }

    #[test]
    fn sample_rate_and_conf_values_have_their_byte_layout() {
        // GET_SAMPLERATE: t_standard then t_express, µs, little-endian
        let r = SampleRate {
            standard_us: 0x01F4,
            express_us: 0x0083,
        };
        assert_eq!(r.encode(), [0xF4, 0x01, 0x83, 0x00]);
        assert_eq!(SampleRate::decode(&r.encode()), Ok(r));
        // GET_LIDAR_CONF: the entry echoed, then its value
        let c = LidarConf::decode(&[0x7C, 0, 0, 0, 0x02, 0x01, 0x40, 0x00]).expect("conf");
        assert_eq!(c.entry, conf::SCAN_MODE_TYPICAL);
        assert_eq!(c.as_u16(), Some(0x0102));
        assert_eq!(c.as_u32(), Some(0x0040_0102));
        assert_eq!(c.encode(), [0x7C, 0, 0, 0, 0x02, 0x01, 0x40, 0x00]);
        // a value too short for the field is no value
        let short = LidarConf::decode(&[0x70, 0, 0, 0, 0x03]).expect("conf");
        assert_eq!((short.as_u16(), short.as_u32()), (None, None));
    }

    #[test]
    fn info_health_roundtrip_and_short() {
        let info = DeviceInfo {
            model: 0x18,
            firmware_minor: 24,
            firmware_major: 1,
            hardware: 5,
            serial: [7; 16],
        };
        assert_eq!(DeviceInfo::decode(&info.encode()), Ok(info));
        assert_eq!(info.firmware(), 0x0118);
        let h = Health {
            status: HealthStatus::Warning,
            error_code: 0x1234,
        };
        assert_eq!(h.encode(), [1, 0x34, 0x12]);
        assert_eq!(Health::decode(&h.encode()), Ok(h));
        assert!(matches!(
            DeviceInfo::decode(&[0; 5]),
            Err(RplidarError::ShortPayload {
                need: 20,
                got: 5,
                ..
            })
        ));
    }
}
