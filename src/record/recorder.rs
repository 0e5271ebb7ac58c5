//! Writes a flight record incrementally: every record goes to the file's buffer as it comes,
//! and the buffer is flushed whenever log time has advanced by the flush interval, so a run
//! cut short by a crash reads back up to the last flush.

use super::cdr::{self, LaserScanInfo};
use super::mcap::{frame, op, Content, MAGIC};
use super::types::{schema, PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};
use super::{topic, RecordError};
use crate::config::Config;
use crate::perception::Scan;
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Channel ids, one schema each with the same id.
#[derive(Debug, Clone, Copy)]
#[repr(u16)]
enum Ch {
    LaserScan = 1,
    Scan = 2,
    State = 3,
    Segments = 4,
    Plan = 5,
    Setpoint = 6,
}

/// (schema name, schema encoding, message encoding) of a JSON channel.
#[allow(non_snake_case)]
const fn JSON(name: &'static str) -> (&'static str, &'static str, &'static str) {
    (name, "jsonschema", "json")
}

/// The flight-record writer. Log times are monotonic receive times, s.
pub struct Recorder<W: Write = BufWriter<File>> {
    out: W,
    buf: Vec<u8>,
    seq: u32,
    scan_info: LaserScanInfo,
    flush_interval_s: f64,
    last_flush_s: Option<f64>,
    finished: bool,
}

impl Recorder {
    /// Creates `path` and writes the header, schemas, channels and `config` as metadata.
    ///
    /// # Errors
    /// [`RecordError::Io`] when the file cannot be created or written.
    pub fn create(path: &Path, config: &Config) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(RecordError::Io)?;
        Self::new(BufWriter::new(file), config)
    }
}

impl<W: Write> Recorder<W> {
    /// Starts a record on any writer (see [`Recorder::create`]).
    ///
    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn new(out: W, config: &Config) -> Result<Self, RecordError> {
        let l = &config.lidar;
        let mut r = Self {
            out,
            buf: Vec::with_capacity(64 * 1024),
            seq: 0,
            scan_info: LaserScanInfo {
                range_min_m: l.range_min_m,
                range_max_m: l.range_max_m,
                scan_time_s: 1.0 / l.rate_hz,
            },
            flush_interval_s: 0.5,
            last_flush_s: None,
            finished: false,
        };
        r.buf.extend(MAGIC);
        let lib = format!("morphoplan {}", env!("CARGO_PKG_VERSION"));
        frame(
            &mut r.buf,
            op::HEADER,
            &Content::default().str("ros2").str(&lib),
        );
        let defs = [
            (
                Ch::LaserScan,
                topic::LASER_SCAN,
                ("sensor_msgs/msg/LaserScan", "ros2msg", "cdr"),
                cdr::LASER_SCAN_SCHEMA.to_string(),
            ),
            (
                Ch::Scan,
                topic::SCAN,
                ("morphoplan_msgs/msg/Scan", "ros2msg", "cdr"),
                cdr::SCAN_SCHEMA.to_string(),
            ),
            (
                Ch::State,
                topic::STATE,
                JSON("morphoplan.StateRecord"),
                schema::state(),
            ),
            (
                Ch::Segments,
                topic::SEGMENTS,
                JSON("morphoplan.SegmentsRecord"),
                schema::segments(),
            ),
            (
                Ch::Plan,
                topic::PLAN,
                JSON("morphoplan.PlanRecord"),
                schema::plan(),
            ),
            (
                Ch::Setpoint,
                topic::SETPOINT,
                JSON("morphoplan.SetpointRecord"),
                schema::setpoint(),
            ),
        ];
        for (ch, topic, (name, enc, msg_enc), text) in defs {
            let id = ch as u16;
            frame(
                &mut r.buf,
                op::SCHEMA,
                &Content::default()
                    .u16(id)
                    .str(name)
                    .str(enc)
                    .blob(text.as_bytes()),
            );
            frame(
                &mut r.buf,
                op::CHANNEL,
                &Content::default()
                    .u16(id)
                    .u16(id)
                    .str(topic)
                    .str(msg_enc)
                    .map(&[]),
            );
        }
        let toml = toml::to_string(config).map_err(|e| RecordError::Malformed {
            offset: 0,
            what: format!("config does not serialize: {e}"),
        })?;
        r.write_metadata("config", &[("toml".into(), toml)])?;
        r.flush()?;
        Ok(r)
    }

    fn message(&mut self, ch: Ch, log_time_s: f64, data: &[u8]) -> Result<(), RecordError> {
        let ns = (log_time_s.max(0.0) * 1e9).round() as u64;
        self.seq = self.seq.wrapping_add(1);
        let c = Content::default()
            .u16(ch as u16)
            .u32(self.seq)
            .u64(ns)
            .u64(ns)
            .raw(data);
        frame(&mut self.buf, op::MESSAGE, &c);
        let due = self
            .last_flush_s
            .is_none_or(|t| log_time_s - t >= self.flush_interval_s);
        if due || self.buf.len() > 1 << 20 {
            self.last_flush_s = Some(log_time_s);
            self.flush()?;
        }
        Ok(())
    }

    fn json<T: Serialize>(&mut self, ch: Ch, log_time_s: f64, v: &T) -> Result<(), RecordError> {
        let data = serde_json::to_vec(v).map_err(|e| RecordError::Malformed {
            offset: 0,
            what: e.to_string(),
        })?;
        self.message(ch, log_time_s, &data)
    }

    /// A revolution, both as `sensor_msgs/msg/LaserScan` (viewers) and exactly.
    ///
    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_scan(&mut self, log_time_s: f64, scan: &Scan) -> Result<(), RecordError> {
        let ls = cdr::encode_laser_scan(scan, &self.scan_info);
        self.message(Ch::LaserScan, log_time_s, &ls)?;
        self.message(Ch::Scan, log_time_s, &cdr::encode_scan(scan))
    }

    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_state(&mut self, log_time_s: f64, s: &StateRecord) -> Result<(), RecordError> {
        self.json(Ch::State, log_time_s, s)
    }

    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_segments(
        &mut self,
        log_time_s: f64,
        s: &SegmentsRecord,
    ) -> Result<(), RecordError> {
        self.json(Ch::Segments, log_time_s, s)
    }

    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_plan(&mut self, log_time_s: f64, p: &PlanRecord) -> Result<(), RecordError> {
        self.json(Ch::Plan, log_time_s, p)
    }

    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_setpoint(
        &mut self,
        log_time_s: f64,
        s: &SetpointRecord,
    ) -> Result<(), RecordError> {
        self.json(Ch::Setpoint, log_time_s, s)
    }

    /// A Metadata record (`name`, string pairs); written in place, so it survives a cut.
    ///
    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: &[(String, String)],
    ) -> Result<(), RecordError> {
        frame(
            &mut self.buf,
            op::METADATA,
            &Content::default().str(name).map(entries),
        );
        Ok(())
    }

    /// Pushes everything buffered to the OS.
    ///
    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.out.write_all(&self.buf).map_err(RecordError::Io)?;
        self.buf.clear();
        self.out.flush().map_err(RecordError::Io)
    }

    /// Closes the data section (DataEnd, Footer, magic) and flushes.
    ///
    /// # Errors
    /// [`RecordError::Io`] on write failure.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.close()
    }

    fn close(&mut self) -> Result<(), RecordError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        frame(&mut self.buf, op::DATA_END, &Content::default().u32(0));
        frame(
            &mut self.buf,
            op::FOOTER,
            &Content::default().u64(0).u64(0).u32(0),
        );
        self.buf.extend(MAGIC);
        self.flush()
    }
}

impl<W: Write> Drop for Recorder<W> {
    /// Closes the file properly when the owner forgets to; errors have nowhere to go here.
    fn drop(&mut self) {
        let _ = self.close();
    }
}
