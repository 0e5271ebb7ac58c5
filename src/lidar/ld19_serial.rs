//! The LD19 / LD06 serial transport: the device streams unasked, so its protocol on the
//! shared serial session ([`super::serial`]) only decodes.

use super::ld19::Ld19Decoder;
use super::rplidar::Node;
use super::serial::{Port, Protocol, SerialConfig, SerialError, SerialLidar};
use std::time::Instant;
use tracing::info;

impl Protocol for Ld19Decoder {
    const THREAD: &'static str = "ld19-serial";

    fn start(&mut self, _port: &mut Port, cfg: &SerialConfig) -> Result<(), SerialError> {
        info!(path = %cfg.path, baud = cfg.baud, "ld19: connected");
        Ok(())
    }

    fn feed(&mut self, bytes: &[u8], nodes: &mut Vec<Node>) {
        // The decoder's own method: LD19 points are nodes already.
        Ld19Decoder::feed(self, bytes, nodes);
    }
}

/// Starts an LD19 transport on `cfg.path` (`cfg.scan_mode` is ignored).
///
/// # Errors
/// As [`SerialLidar::spawn`]: the device cannot be opened now, or no thread.
pub fn spawn(cfg: SerialConfig, epoch: Instant) -> Result<SerialLidar, SerialError> {
    SerialLidar::spawn_protocol::<Ld19Decoder>(cfg, epoch)
}
