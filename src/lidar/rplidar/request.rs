//! Host → device requests: encoding for the transport, decoding for the device emulator.
//!
//! Layout: `A5 cmd` for commands below 0x80; `A5 cmd size payload[size] checksum` for commands
//! with bit 7 set, where `checksum = 0 ⊕ A5 ⊕ cmd ⊕ size ⊕ payload[0] ⊕ … ⊕ payload[size−1]`.

use super::SYNC_A5;

/// Command bytes (LR001 and the SDK's `sl_lidar_cmd.h`).
pub mod cmd {
    /// Stop scanning and go idle.
    pub const STOP: u8 = 0x25;
    /// Reboot the core.
    pub const RESET: u8 = 0x40;
    /// Standard scan: 5-byte nodes.
    pub const SCAN: u8 = 0x20;
    /// Scan without waiting for the motor to reach speed.
    pub const FORCE_SCAN: u8 = 0x21;
    /// Model, firmware, hardware and serial number.
    pub const GET_INFO: u8 = 0x50;
    /// Health status and error code.
    pub const GET_HEALTH: u8 = 0x52;
    /// Time per sample in the standard and express modes.
    pub const GET_SAMPLERATE: u8 = 0x59;
    /// Express or dense scan in a given working mode.
    pub const EXPRESS_SCAN: u8 = 0x82;
    /// One configuration entry (scan modes, rotation speeds).
    pub const GET_LIDAR_CONF: u8 = 0x84;
    /// Set the rotation speed in rpm (S-series, newer A-series).
    pub const MOTOR_SPEED_CTRL: u8 = 0xA8;
    /// Set the motor duty (A2/A3 accessory board).
    pub const SET_MOTOR_PWM: u8 = 0xF0;
    /// Ask whether an accessory board drives the motor.
    pub const GET_ACC_BOARD_FLAG: u8 = 0xFF;
}

/// One request. Unknown commands are kept as [`Request::Other`] so the emulator can ignore
/// them explicitly instead of losing sync.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Request {
    /// `STOP`: end a scan.
    Stop,
    /// `RESET`: reboot.
    Reset,
    /// `SCAN`: start a standard scan.
    Scan,
    /// `FORCE_SCAN`: start a standard scan at any motor speed.
    ForceScan,
    /// `GET_INFO`: device info.
    GetInfo,
    /// `GET_HEALTH`: health status.
    GetHealth,
    /// `GET_SAMPLERATE`: sample times.
    GetSampleRate,
    /// `EXPRESS_SCAN` payload `[working_mode, flags u16 LE, param u16 LE]`; `working_mode` 0
    /// is the legacy express mode, other values are scan-mode ids of GET_LIDAR_CONF.
    ExpressScan {
        /// 0: legacy express capsules; else a scan-mode id of GET_LIDAR_CONF.
        working_mode: u8,
        /// Reserved flags (0).
        flags: u16,
        /// Reserved parameter (0).
        param: u16,
    },
    /// `GET_LIDAR_CONF` payload `[entry u32 LE, extra…]` (extra: the scan-mode id as u16 LE
    /// for per-mode entries).
    GetLidarConf {
        /// The configuration entry ([`super::response::conf`]).
        entry: u32,
        /// Entry arguments: the scan-mode id (u16 LE) for per-mode entries, else empty.
        extra: Vec<u8>,
    },
    /// `MOTOR_SPEED_CTRL` (S-series and newer A-series): rotation speed, rpm.
    MotorSpeedCtrl {
        /// Rotation speed, rpm.
        rpm: u16,
    },
    /// `SET_MOTOR_PWM` (A2/A3 accessory board): duty 0..=1023.
    SetMotorPwm {
        /// Duty, 0..=1023.
        pwm: u16,
    },
    /// `GET_ACC_BOARD_FLAG`: payload u32 LE (0).
    GetAccBoardFlag {
        /// The flag word sent (0).
        flag: u32,
    },
    /// Any other command, with its payload if it carried one.
    Other {
        /// The command byte.
        cmd: u8,
        /// Its payload, empty for a command without one.
        payload: Vec<u8>,
    },
}

impl Request {
    /// The command byte.
    pub fn command(&self) -> u8 {
        match self {
            Request::Stop => cmd::STOP,
            Request::Reset => cmd::RESET,
            Request::Scan => cmd::SCAN,
            Request::ForceScan => cmd::FORCE_SCAN,
            Request::GetInfo => cmd::GET_INFO,
            Request::GetHealth => cmd::GET_HEALTH,
            Request::GetSampleRate => cmd::GET_SAMPLERATE,
            Request::ExpressScan { .. } => cmd::EXPRESS_SCAN,
            Request::GetLidarConf { .. } => cmd::GET_LIDAR_CONF,
            Request::MotorSpeedCtrl { .. } => cmd::MOTOR_SPEED_CTRL,
            Request::SetMotorPwm { .. } => cmd::SET_MOTOR_PWM,
            Request::GetAccBoardFlag { .. } => cmd::GET_ACC_BOARD_FLAG,
            Request::Other { cmd, .. } => *cmd,
        }
    }

    fn payload(&self) -> Vec<u8> {
        match self {
            Request::ExpressScan {
                working_mode,
                flags,
                param,
            } => {
                let mut p = vec![*working_mode];
                p.extend_from_slice(&flags.to_le_bytes());
                p.extend_from_slice(&param.to_le_bytes());
                p
            }
            Request::GetLidarConf { entry, extra } => {
                let mut p = entry.to_le_bytes().to_vec();
                p.extend_from_slice(extra);
                p
            }
            Request::MotorSpeedCtrl { rpm } => rpm.to_le_bytes().to_vec(),
            Request::SetMotorPwm { pwm } => pwm.to_le_bytes().to_vec(),
            Request::GetAccBoardFlag { flag } => flag.to_le_bytes().to_vec(),
            Request::Other { payload, .. } => payload.clone(),
            _ => Vec::new(),
        }
    }

    /// Appends the request's bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let c = self.command();
        out.extend_from_slice(&[SYNC_A5, c]);
        if c & 0x80 == 0 {
            return;
        }
        let payload = self.payload();
        // Payloads are at most a few bytes; a longer one cannot be sent and is cut at 255.
        let size = payload.len().min(255);
        out.push(size as u8);
        out.extend_from_slice(&payload[..size]);
        out.push(checksum(c, &payload[..size]));
    }

    /// The request's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.encode(&mut out);
        out
    }

    fn from_parts(c: u8, p: &[u8]) -> Request {
        let u16_at = |i: usize| {
            p.get(i..i + 2)
                .map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
        };
        match c {
            cmd::STOP => Request::Stop,
            cmd::RESET => Request::Reset,
            cmd::SCAN => Request::Scan,
            cmd::FORCE_SCAN => Request::ForceScan,
            cmd::GET_INFO => Request::GetInfo,
            cmd::GET_HEALTH => Request::GetHealth,
            cmd::GET_SAMPLERATE => Request::GetSampleRate,
            cmd::EXPRESS_SCAN if p.len() >= 5 => Request::ExpressScan {
                working_mode: p[0],
                flags: u16_at(1),
                param: u16_at(3),
            },
            cmd::GET_LIDAR_CONF if p.len() >= 4 => Request::GetLidarConf {
                entry: u32::from_le_bytes([p[0], p[1], p[2], p[3]]),
                extra: p[4..].to_vec(),
            },
            cmd::MOTOR_SPEED_CTRL if p.len() >= 2 => Request::MotorSpeedCtrl { rpm: u16_at(0) },
            cmd::SET_MOTOR_PWM if p.len() >= 2 => Request::SetMotorPwm { pwm: u16_at(0) },
            cmd::GET_ACC_BOARD_FLAG if p.len() >= 4 => Request::GetAccBoardFlag {
                flag: u32::from_le_bytes([p[0], p[1], p[2], p[3]]),
            },
            _ => Request::Other {
                cmd: c,
                payload: p.to_vec(),
            },
        }
    }
}

/// XOR checksum of a payload request: `0 ⊕ A5 ⊕ cmd ⊕ size ⊕ payload…`.
pub fn checksum(cmd: u8, payload: &[u8]) -> u8 {
    payload
        .iter()
        .fold(SYNC_A5 ^ cmd ^ payload.len() as u8, |acc, b| acc ^ b)
}

/// Incremental request decoder for the device side; resynchronizes on the next `A5` after a
/// bad checksum or garbage.
#[derive(Debug, Default)]
pub struct RequestDecoder {
    buf: Vec<u8>,
    /// Bytes skipped while looking for a request (garbage, bad checksums).
    pub skipped_bytes: u64,
}

impl RequestDecoder {
    /// A decoder with nothing buffered.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `bytes` and returns every complete request they finish.
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Request> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        let mut pos = 0;
        while pos < self.buf.len() {
            match self.try_at(pos) {
                Step::Request(r, used) => {
                    out.push(r);
                    pos += used;
                }
                Step::Skip => {
                    self.skipped_bytes += 1;
                    pos += 1;
                }
                Step::NeedMore => break,
            }
        }
        self.buf.drain(..pos);
        out
    }

    fn try_at(&self, pos: usize) -> Step {
        let b = &self.buf[pos..];
        if b[0] != SYNC_A5 {
            return Step::Skip;
        }
        let Some(&c) = b.get(1) else {
            return Step::NeedMore;
        };
        if c & 0x80 == 0 {
            return Step::Request(Request::from_parts(c, &[]), 2);
        }
        let Some(&size) = b.get(2) else {
            return Step::NeedMore;
        };
        if usize::from(size) > MAX_PAYLOAD {
            // No command carries that much: garbage, and waiting for it would stall the device.
            return Step::Skip;
        }
        let total = 3 + size as usize + 1;
        if b.len() < total {
            return Step::NeedMore;
        }
        let payload = &b[3..3 + size as usize];
        if checksum(c, payload) != b[total - 1] {
            return Step::Skip;
        }
        Step::Request(Request::from_parts(c, payload), total)
    }
}

/// Longest payload any known command carries, with room to spare, bytes.
const MAX_PAYLOAD: usize = 32;

enum Step {
    Request(Request, usize),
    Skip,
    NeedMore,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn express_scan_request_golden() {
        // A5 82 05 | mode 00 | flags 00 00 | param 00 00 | checksum A5^82^05 = 0x22.
        let bytes = Request::ExpressScan {
            working_mode: 0,
            flags: 0,
            param: 0,
        }
        .to_bytes();
        assert_eq!(bytes, [0xA5, 0x82, 0x05, 0, 0, 0, 0, 0, 0x22]);
    }

    #[test]
    fn plain_requests_are_two_bytes() {
        assert_eq!(Request::GetHealth.to_bytes(), [0xA5, 0x52]);
        assert_eq!(Request::Scan.to_bytes(), [0xA5, 0x20]);
        assert_eq!(Request::Stop.to_bytes(), [0xA5, 0x25]);
    }

    #[test]
    fn pwm_request_golden() {
        // A5 F0 02 | 0x0294 = 660 LE: 94 02 | checksum A5^F0^02^94^02 = 0xC1.
        let bytes = Request::SetMotorPwm { pwm: 660 }.to_bytes();
        assert_eq!(bytes, [0xA5, 0xF0, 0x02, 0x94, 0x02, 0xC1]);
    }

    #[test]
    fn decoder_skips_garbage_and_bad_checksums() {
        let mut stream = vec![0x00, 0xA5, 0x82, 0x05, 1, 2, 3, 4, 5, 0x00]; // bad checksum
        stream.extend(Request::GetInfo.to_bytes());
        let conf = Request::GetLidarConf {
            entry: 0x7C,
            extra: vec![],
        };
        stream.extend(conf.to_bytes());
        let mut d = RequestDecoder::new();
        let mut got = Vec::new();
        for b in &stream {
            got.extend(d.feed(std::slice::from_ref(b)));
        }
        assert_eq!(got, vec![Request::GetInfo, conf]);
        assert!(d.skipped_bytes > 0);
    }

    #[test]
    fn payload_requests_golden() {
        // A5 A8 02 | 600 rpm = 0x0258 LE: 58 02 | A5^A8^02^58^02 = 0x55.
        let rpm = Request::MotorSpeedCtrl { rpm: 600 }.to_bytes();
        assert_eq!(rpm, [0xA5, 0xA8, 0x02, 0x58, 0x02, 0x55]);
        // A5 FF 04 | flag 0 as u32 LE | A5^FF^04 = 0x5E.
        let acc = Request::GetAccBoardFlag { flag: 0 }.to_bytes();
        assert_eq!(acc, [0xA5, 0xFF, 0x04, 0, 0, 0, 0, 0x5E]);
        // A5 84 06 | entry 0x71 (µs per sample) as u32 LE | mode 1 as u16 LE | 0x57.
        let conf = Request::GetLidarConf {
            entry: 0x71,
            extra: vec![0x01, 0x00],
        }
        .to_bytes();
        assert_eq!(conf, [0xA5, 0x84, 0x06, 0x71, 0, 0, 0, 0x01, 0x00, 0x57]);
        // A5 82 05 | mode 3 | flags 0x1234 LE | param 0x5678 LE | 0x29.
        let dense = Request::ExpressScan {
            working_mode: 3,
            flags: 0x1234,
            param: 0x5678,
        }
        .to_bytes();
        assert_eq!(
            dense,
            [0xA5, 0x82, 0x05, 0x03, 0x34, 0x12, 0x78, 0x56, 0x29]
        );
        for (r, c) in [
            (Request::Reset, cmd::RESET),
            (Request::ForceScan, cmd::FORCE_SCAN),
            (Request::GetInfo, cmd::GET_INFO),
            (Request::GetSampleRate, cmd::GET_SAMPLERATE),
        ] {
            assert_eq!(r.to_bytes(), [0xA5, c]);
        }
    }

    /// Every request the host sends, and commands it does not know, with and without a
    /// payload.
    fn every_request() -> Vec<Request> {
        vec![
            Request::Stop,
            Request::Reset,
            Request::Scan,
            Request::ForceScan,
            Request::GetInfo,
            Request::GetHealth,
            Request::GetSampleRate,
            Request::ExpressScan {
                working_mode: 2,
                flags: 0xA1B2,
                param: 0xC3D4,
            },
            Request::GetLidarConf {
                entry: 0x7C01_0203,
                extra: vec![],
            },
            Request::GetLidarConf {
                entry: 0x71,
                extra: vec![0x02, 0x01],
            },
            Request::MotorSpeedCtrl { rpm: 0x0102 },
            Request::SetMotorPwm { pwm: 1023 },
            Request::GetAccBoardFlag { flag: 0x0403_0201 },
            Request::Other {
                cmd: 0x30,
                payload: vec![],
            },
            Request::Other {
                cmd: 0x90,
                payload: vec![9; MAX_PAYLOAD],
            },
        ]
    }

    #[test]
    fn every_request_round_trips_whole_or_byte_by_byte() {
        let all = every_request();
        let stream: Vec<u8> = all.iter().flat_map(Request::to_bytes).collect();
        let mut whole = RequestDecoder::new();
        assert_eq!(whole.feed(&stream), all);
        let mut bytewise = RequestDecoder::new();
        let got: Vec<Request> = stream
            .iter()
            .flat_map(|b| bytewise.feed(std::slice::from_ref(b)))
            .collect();
        assert_eq!(got, all);
        assert_eq!((whole.skipped_bytes, bytewise.skipped_bytes), (0, 0));
    }

    #[test]
    fn a_payload_too_short_for_its_command_is_kept_as_other() {
        for c in [
            cmd::EXPRESS_SCAN,
            cmd::GET_LIDAR_CONF,
            cmd::MOTOR_SPEED_CTRL,
            cmd::SET_MOTOR_PWM,
            cmd::GET_ACC_BOARD_FLAG,
        ] {
            let short = match c {
                cmd::EXPRESS_SCAN => 4,
                cmd::GET_LIDAR_CONF | cmd::GET_ACC_BOARD_FLAG => 3,
                _ => 1,
            };
            let payload = vec![7; short];
            let bytes = Request::Other {
                cmd: c,
                payload: payload.clone(),
            }
            .to_bytes();
            let got = RequestDecoder::new().feed(&bytes);
            assert_eq!(got, [Request::Other { cmd: c, payload }], "{c:#04x}");
        }
    }

    #[test]
    fn a_size_past_any_command_s_payload_is_garbage_not_a_wait() {
        let mut d = RequestDecoder::new();
        // Sizes of 33 and 255: no request carries that much; the decoder does not wait for
        // them.
        let mut stream = vec![0xA5, 0x90, (MAX_PAYLOAD + 1) as u8];
        stream.extend(Request::GetHealth.to_bytes());
        stream.extend([0xA5, 0x90, 0xFF]);
        stream.extend(Request::GetHealth.to_bytes());
        assert_eq!(d.feed(&stream), [Request::GetHealth, Request::GetHealth]);
        assert_eq!(d.skipped_bytes, 6);
        // A payload one byte short of its size waits; the last byte completes it.
        let pwm = Request::SetMotorPwm { pwm: 5 }.to_bytes();
        assert!(d.feed(&pwm[..pwm.len() - 1]).is_empty());
        assert_eq!(
            d.feed(&pwm[pwm.len() - 1..]),
            [Request::SetMotorPwm { pwm: 5 }]
        );
        assert_eq!(d.skipped_bytes, 6);
    }
}
