//! Writes a flight record on the `mcap` crate: chunked, zstd-compressed, indexed, with a
//! summary (so `mcap info` and Foxglove seek), and crash-safe: a chunk is assembled in
//! memory and written whole, and the open chunk is closed and flushed whenever log time has
//! advanced by the flush interval, so a run cut short by a power loss reads back up to the
//! last flush ([`super::RecordReader`] stops at the first incomplete chunk).

use super::channels::{Channel, CycleEncoder, Message};
use super::types::{PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};
use super::RecordError;
use crate::config::Config;
use crate::perception::Scan;
use crate::pipeline::Cycle;
use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{Compression, WriteOptions, Writer};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// How a record is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecorderOptions {
    /// zstd-compress the chunks (about a fifth of the size for a simulated flight).
    pub compress: bool,
    /// Close the open chunk and flush after this much log time, s: what a crash can lose.
    pub flush_interval_s: f64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            compress: true,
            flush_interval_s: 1.0,
        }
    }
}

/// The flight-record writer. Log times are monotonic receive times, s.
pub struct Recorder<W: Write = BufWriter<File>> {
    mcap: Option<Writer<NoSeek<W>>>,
    ids: HashMap<Channel, u16>,
    enc: CycleEncoder,
    seq: u32,
    flush_interval_s: f64,
    last_flush_s: Option<f64>,
    /// NED down of the last state, m: the altitude segments are drawn at.
    last_z_m: f64,
}

impl Recorder {
    /// Creates `path` and writes the header, schemas, channels and `config` as metadata.
    ///
    /// # Errors
    /// [`RecordError::Io`] when the file cannot be created or written.
    pub fn create(path: &Path, config: &Config) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(RecordError::Io)?;
        Self::new(BufWriter::new(file), config, RecorderOptions::default())
    }
}

impl<W: Write> Recorder<W> {
    /// Starts a record on any writer (see [`Recorder::create`]).
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn new(out: W, config: &Config, opts: RecorderOptions) -> Result<Self, RecordError> {
        let wo = WriteOptions::new()
            .profile("ros2")
            .library(format!("morphoplan {}", env!("CARGO_PKG_VERSION")))
            .compression(opts.compress.then_some(Compression::Zstd))
            .compression_level(3)
            .compression_threads(0)
            .disable_seeking(true);
        let mut mcap = wo.create(NoSeek::new(out))?;
        let mut ids = HashMap::new();
        for c in Channel::ALL {
            let d = c.def();
            let schema =
                mcap.add_schema(d.schema_name, d.schema_encoding, c.schema().as_bytes())?;
            let id = mcap.add_channel(schema, d.topic, d.message_encoding, &BTreeMap::new())?;
            ids.insert(c, id);
        }
        let toml = toml::to_string(config).map_err(|e| RecordError::Encode(e.to_string()))?;
        let mut r = Self {
            mcap: Some(mcap),
            ids,
            enc: CycleEncoder::new(config),
            seq: 0,
            flush_interval_s: opts.flush_interval_s,
            last_flush_s: None,
            last_z_m: 0.0,
        };
        r.write_metadata("config", &[("toml".into(), toml)])?;
        r.flush()?;
        Ok(r)
    }

    fn writer(&mut self) -> Result<&mut Writer<NoSeek<W>>, RecordError> {
        self.mcap.as_mut().ok_or(RecordError::Finished)
    }

    fn write(&mut self, log_time_s: f64, msgs: &[Message]) -> Result<(), RecordError> {
        let ns = (log_time_s.max(0.0) * 1e9).round() as u64;
        for m in msgs {
            self.seq = self.seq.wrapping_add(1);
            let header = MessageHeader {
                channel_id: self.ids[&m.channel],
                sequence: self.seq,
                log_time: ns,
                publish_time: ns,
            };
            self.writer()?.write_to_known_channel(&header, &m.data)?;
        }
        let due = self
            .last_flush_s
            .is_none_or(|t| log_time_s - t >= self.flush_interval_s);
        if due {
            self.last_flush_s = Some(log_time_s);
            self.flush()?;
        }
        Ok(())
    }

    /// A revolution: exact, as `sensor_msgs/msg/LaserScan` and as `foxglove.LaserScan`.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_scan(&mut self, log_time_s: f64, scan: &Scan) -> Result<(), RecordError> {
        let m = self.enc.scan(scan);
        self.write(log_time_s, &m)
    }

    /// The state, the frames it places and the footprint at it.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_state(&mut self, log_time_s: f64, s: &StateRecord) -> Result<(), RecordError> {
        self.last_z_m = s.position_ned_m[2];
        let m = self.enc.state(s);
        self.write(log_time_s, &m)
    }

    /// The segments, drawn at the last state's altitude.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_segments(
        &mut self,
        log_time_s: f64,
        s: &SegmentsRecord,
    ) -> Result<(), RecordError> {
        let m = self.enc.segments(s, self.last_z_m);
        self.write(log_time_s, &m)
    }

    /// The plan, its poses and footprints.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_plan(&mut self, log_time_s: f64, p: &PlanRecord) -> Result<(), RecordError> {
        let m = self.enc.plan(p);
        self.write(log_time_s, &m)
    }

    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_setpoint(
        &mut self,
        log_time_s: f64,
        s: &SetpointRecord,
    ) -> Result<(), RecordError> {
        let m = [self.enc.setpoint(s)];
        self.write(log_time_s, &m)
    }

    /// Writes one planner cycle, all at log time `e.t_s` ([`CycleEncoder::cycle`]).
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_cycle(&mut self, e: &Cycle) -> Result<(), RecordError> {
        self.last_z_m = e.state[crate::model::ix::PD];
        let m = self.enc.cycle(e);
        self.write(e.t_s, &m)
    }

    /// A Metadata record (`name`, string pairs), outside the chunks, so it survives a cut.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: &[(String, String)],
    ) -> Result<(), RecordError> {
        let metadata = Metadata {
            name: name.into(),
            metadata: entries.iter().cloned().collect(),
        };
        Ok(self.writer()?.write_metadata(&metadata)?)
    }

    /// Closes the open chunk and pushes everything to the OS.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        Ok(self.writer()?.flush()?)
    }

    /// Writes the summary (schemas, channels, statistics, chunk and metadata indexes), the
    /// footer and the closing magic, and flushes.
    ///
    /// Returns the writer.
    ///
    /// # Errors
    /// [`RecordError::Io`] / [`RecordError::Mcap`] on write failure.
    pub fn finish(mut self) -> Result<W, RecordError> {
        let mut w = self.mcap.take().ok_or(RecordError::Finished)?;
        w.finish()?;
        let mut out = w.into_inner().into_inner();
        out.flush().map_err(RecordError::Io)?;
        Ok(out)
    }
}
