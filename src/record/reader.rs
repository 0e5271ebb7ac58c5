//! Reads an MCAP file as typed records, in file order, streaming (the `mcap` crate's linear
//! reader fed from any `Read`): our flight records and any file with a LaserScan channel
//! (`sensor_msgs/msg/LaserScan` in CDR, as `ros2 bag record` writes it, or
//! `foxglove.LaserScan` in JSON). Reading stops at the first incomplete or damaged record or
//! chunk, so a file cut short by a crash yields everything before the cut
//! ([`RecordReader::truncated`] tells, once the iteration has ended).

use super::cdr;
use super::foxglove;
use super::types::{PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};
use super::{topic, RecordError};
use crate::perception::Scan;
use mcap::records::Record as McapRecord;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, Cursor, Read};
use std::path::Path;

/// Largest record the reader accepts, bytes: a corrupt length is not an allocation request.
const RECORD_LIMIT: usize = 256 << 20;
/// Largest single read, bytes.
const READ_MAX: usize = 1 << 20;

/// One record; `log_time_s` is the log time (monotonic receive time for our records).
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// The exact revolution (`/morphoplan/scan`, `morphoplan_msgs/msg/Scan`).
    Scan {
        /// Log time, s.
        log_time_s: f64,
        /// The revolution (sensor frame, clockwise).
        scan: Scan,
    },
    /// A LaserScan on `topic` (`sensor_msgs/msg/LaserScan` or `foxglove.LaserScan`) as a
    /// clockwise scan: evenly spread bearings, f32 precision for the ROS message.
    LaserScan {
        /// Log time, s.
        log_time_s: f64,
        /// The channel it came on.
        topic: String,
        /// The scan converted to the sensor frame, clockwise.
        scan: Scan,
    },
    /// The vehicle state a cycle planned from (`/morphoplan/state`).
    State {
        /// Log time, s.
        log_time_s: f64,
        /// The state.
        state: StateRecord,
    },
    /// The segments of a cycle (`/morphoplan/segments`).
    Segments {
        /// Log time, s.
        log_time_s: f64,
        /// The segments.
        segments: SegmentsRecord,
    },
    /// The plan of a cycle (`/morphoplan/plan`).
    Plan {
        /// Log time, s.
        log_time_s: f64,
        /// The plan.
        plan: PlanRecord,
    },
    /// The setpoint a cycle sent (`/morphoplan/setpoint`).
    Setpoint {
        /// Log time, s.
        log_time_s: f64,
        /// The setpoint.
        setpoint: SetpointRecord,
    },
    /// A Metadata record (`config`, `reference`).
    Metadata {
        /// Its name.
        name: String,
        /// Its key–value entries.
        entries: Vec<(String, String)>,
    },
    /// A message on a channel this reader does not decode.
    Other {
        /// Log time, s.
        log_time_s: f64,
        /// The channel it came on.
        topic: String,
    },
}

/// A channel as declared in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The topic.
    pub topic: String,
    /// Empty when the channel has no schema.
    pub schema_name: String,
    /// How messages are encoded (`cdr`, `json`).
    pub message_encoding: String,
}

impl std::fmt::Display for ChannelInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let schema = if self.schema_name.is_empty() {
            "no schema"
        } else {
            &self.schema_name
        };
        write!(f, "{} [{schema}, {}]", self.topic, self.message_encoding)
    }
}

/// Schemas and channels seen so far.
#[derive(Default)]
struct Tables {
    schemas: HashMap<u16, String>,
    channels: BTreeMap<u16, ChannelInfo>,
}

/// Iterates the records of one MCAP stream.
pub struct RecordReader<R: Read = BufReader<File>> {
    src: R,
    lr: LinearReader,
    tables: Tables,
    truncated: bool,
    stopped: Option<String>,
    done: bool,
}

impl RecordReader {
    /// Opens `path`.
    ///
    /// # Errors
    /// [`RecordError::Io`], or [`RecordError::NotMcap`] without the leading magic.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        Self::new(BufReader::new(File::open(path).map_err(RecordError::Io)?))
    }
}

impl RecordReader<Cursor<Vec<u8>>> {
    /// Reads a file held in memory.
    ///
    /// # Errors
    /// [`RecordError::NotMcap`] without the leading magic.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, RecordError> {
        Self::new(Cursor::new(bytes))
    }
}

impl<R: Read> RecordReader<R> {
    /// Checks the magic and starts reading.
    ///
    /// # Errors
    /// [`RecordError::Io`], or [`RecordError::NotMcap`] without the leading magic.
    pub fn new(mut src: R) -> Result<Self, RecordError> {
        let mut magic = [0u8; 8];
        let mut got = 0;
        while got < magic.len() {
            match src.read(&mut magic[got..]) {
                Ok(0) => return Err(RecordError::NotMcap),
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(RecordError::Io(e)),
            }
        }
        if magic != mcap::MAGIC {
            return Err(RecordError::NotMcap);
        }
        let opts = LinearReaderOptions::default()
            .with_skip_start_magic(true)
            // A chunk's records come out only once its CRC checks: a damaged chunk ends the
            // readable data instead of yielding damaged records.
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LIMIT);
        Ok(Self {
            src,
            lr: LinearReader::new_with_options(opts),
            tables: Tables::default(),
            truncated: false,
            stopped: None,
            done: false,
        })
    }

    /// The stream ended before the file's closing magic (a crash, a copy in progress, or
    /// damage: [`Self::stop_reason`]). Known once the iteration has returned `None`.
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// Why reading stopped before the end, when it was not a plain cut.
    pub fn stop_reason(&self) -> Option<&str> {
        self.stopped.as_deref()
    }

    /// The channels declared so far, by id.
    pub fn channels(&self) -> Vec<ChannelInfo> {
        self.tables.channels.values().cloned().collect()
    }

    fn stop(&mut self, e: &mcap::McapError) {
        self.done = true;
        self.truncated = true;
        if !matches!(e, mcap::McapError::UnexpectedEof) {
            self.stopped = Some(e.to_string());
        }
    }
}

impl<R: Read> Iterator for RecordReader<R> {
    type Item = Result<Record, RecordError>;

    /// The next record; a message that does not decode is an `Err` item and iteration goes
    /// on after it. The end of the readable data ends the iteration.
    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let need = match self.lr.next_event() {
                None => {
                    self.done = true;
                    return None;
                }
                Some(Err(e)) => {
                    self.stop(&e);
                    return None;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => {
                    match decode(&mut self.tables, opcode, data) {
                        Ok(None) => continue,
                        Ok(Some(r)) => return Some(Ok(r)),
                        Err(e) => return Some(Err(e)),
                    }
                }
                Some(Ok(LinearReadEvent::ReadRequest(n))) => n.clamp(1, READ_MAX),
            };
            let buf = self.lr.insert(need);
            let read = loop {
                match self.src.read(buf) {
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    r => break r,
                }
            };
            match read {
                Ok(n) => self.lr.notify_read(n),
                Err(e) => {
                    self.done = true;
                    self.truncated = true;
                    return Some(Err(RecordError::Io(e)));
                }
            }
        }
        None
    }
}

/// Schema and channel records fill the tables; messages and metadata become records.
fn decode(t: &mut Tables, opcode: u8, data: &[u8]) -> Result<Option<Record>, RecordError> {
    let bad = |what: String| RecordError::Malformed { opcode, what };
    match mcap::parse_record(opcode, data).map_err(|e| bad(e.to_string()))? {
        McapRecord::Schema { header, .. } => {
            t.schemas.insert(header.id, header.name);
        }
        McapRecord::Channel(c) => {
            let schema_name = t.schemas.get(&c.schema_id).cloned().unwrap_or_default();
            t.channels.insert(
                c.id,
                ChannelInfo {
                    topic: c.topic,
                    schema_name,
                    message_encoding: c.message_encoding,
                },
            );
        }
        McapRecord::Metadata(m) => {
            return Ok(Some(Record::Metadata {
                name: m.name,
                entries: m.metadata.into_iter().collect(),
            }))
        }
        McapRecord::Message { header, data } => {
            let ch = t.channels.get(&header.channel_id).ok_or_else(|| {
                bad(format!(
                    "message on undeclared channel {}",
                    header.channel_id
                ))
            })?;
            let log_time_s = header.log_time as f64 * 1e-9;
            return message(ch, log_time_s, &data)
                .map(Some)
                .map_err(|what| RecordError::Message {
                    topic: ch.topic.clone(),
                    log_time_s,
                    what,
                });
        }
        _ => {}
    }
    Ok(None)
}

fn message(ch: &ChannelInfo, log_time_s: f64, data: &[u8]) -> Result<Record, String> {
    fn json<T: serde::de::DeserializeOwned>(d: &[u8]) -> Result<T, String> {
        serde_json::from_slice(d).map_err(|e| e.to_string())
    }
    let topic = ch.topic.clone();
    let (name, enc) = (ch.schema_name.as_str(), ch.message_encoding.as_str());
    Ok(match (ch.topic.as_str(), name, enc) {
        (topic::SCAN, _, "cdr") => Record::Scan {
            log_time_s,
            scan: cdr::decode_scan(data).ok_or("malformed morphoplan_msgs/msg/Scan")?,
        },
        (_, "sensor_msgs/msg/LaserScan", "cdr") => Record::LaserScan {
            log_time_s,
            topic,
            scan: cdr::decode_laser_scan(data).ok_or("malformed sensor_msgs/msg/LaserScan")?,
        },
        (_, "foxglove.LaserScan", "json") => Record::LaserScan {
            log_time_s,
            topic,
            scan: from_foxglove(&json(data)?),
        },
        (topic::STATE, _, "json") => Record::State {
            log_time_s,
            state: json(data)?,
        },
        (topic::SEGMENTS, _, "json") => Record::Segments {
            log_time_s,
            segments: json(data)?,
        },
        (topic::PLAN, _, "json") => Record::Plan {
            log_time_s,
            plan: json(data)?,
        },
        (topic::SETPOINT, _, "json") => Record::Setpoint {
            log_time_s,
            setpoint: json(data)?,
        },
        _ => Record::Other { log_time_s, topic },
    })
}

/// A `foxglove.LaserScan` (counter-clockwise about an up z, as ours and ROS's) back into a
/// clockwise scan; `null` ranges are invalid returns (0).
fn from_foxglove(ls: &foxglove::LaserScan) -> Scan {
    let n = ls.ranges.len();
    let step = if n > 1 {
        (ls.end_angle - ls.start_angle) / (n - 1) as f64
    } else {
        0.0
    };
    let quality = (ls.intensities.len() == n && n > 0).then(|| {
        ls.intensities
            .iter()
            .rev()
            .map(|v| v.clamp(0.0, 255.0) as u8)
            .collect()
    });
    Scan {
        stamp_s: ls.timestamp.to_s(),
        angles_rad: (0..n)
            .rev()
            .map(|i| -(ls.start_angle + i as f64 * step))
            .collect(),
        ranges_m: ls.ranges.iter().rev().map(|r| r.unwrap_or(0.0)).collect(),
        quality,
    }
}
