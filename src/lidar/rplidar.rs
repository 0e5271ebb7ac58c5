//! The Slamtec RPLIDAR serial protocol, both ways, without I/O .
//!
//! Facts from Slamtec's protocol document (LR001) and its SDK's public headers:
//!
//! * Host → device: a **request** `A5 cmd` or, for `cmd ≥ 0x80`, `A5 cmd size payload… checksum`
//!   with `checksum = 0 ⊕ A5 ⊕ cmd ⊕ size ⊕ payload…` ([`request`]).
//! * Device → host: a **response descriptor** `A5 5A len(30 bit LE) | mode(2 bit) type`, then
//!   either one response of `len` bytes (single mode) or an endless stream of `len`-byte frames
//!   (multiple mode) ([`response`]).
//! * Measurement frames: standard 5-byte nodes (type 0x81), express legacy capsules (0x82) and
//!   dense capsules (0x85), 84 bytes each ([`node`], [`capsule`]).
//!
//! [`Decoder`] turns device bytes into [`Event`]s and resynchronizes after garbage;
//! [`RevolutionAssembler`] turns measurement nodes into one [`crate::perception::Scan`] per
//! whole revolution, split where the angles cover the turn. Angles stay as the device reports them: degrees
//! clockwise in the sensor frame, converted to radians only in the assembler.

pub mod assembler;
pub mod capsule;
pub mod decoder;
pub mod node;
pub mod request;
pub mod response;

pub use assembler::{AssemblyStats, Integrity, Rejection, RevolutionAssembler};
pub use decoder::{Decoder, DecoderStats, Event};
pub use node::Node;
pub use request::{Request, RequestDecoder};
pub use response::{
    AnswerType, Descriptor, DeviceInfo, Health, HealthStatus, LidarConf, SampleRate,
};

/// First byte of every request and of every response descriptor.
pub const SYNC_A5: u8 = 0xA5;
/// Second byte of a response descriptor.
pub const SYNC_5A: u8 = 0x5A;

/// What a single response's payload could not be decoded as.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RplidarError {
    /// A single response shorter than its type needs.
    #[error("{what} response needs {need} bytes, got {got}")]
    ShortPayload {
        /// The command answered.
        what: &'static str,
        /// Bytes its answer needs.
        need: usize,
        /// Bytes it had.
        got: usize,
    },
    /// A `GET_LIDAR_CONF` answer for another configuration entry than the one asked for.
    #[error("GET_LIDAR_CONF answered entry {got:#x}, asked for {asked:#x}")]
    ConfMismatch {
        /// The entry asked for.
        asked: u32,
        /// The entry answered.
        got: u32,
    },
}
