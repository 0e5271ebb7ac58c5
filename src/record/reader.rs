//! Reads a flight record back as typed records, in file order. Reads sequentially and
//! stops at the first incomplete record, so a file cut short by a crash yields everything
//! before the cut ([`RecordReader::truncated`] tells).

use super::cdr;
use super::mcap::{op, records, Fields, MAGIC};
use super::types::{PlanRecord, SegmentsRecord, SetpointRecord, StateRecord};
use super::{topic, RecordError};
use crate::perception::Scan;
use std::collections::HashMap;
use std::path::Path;

/// One record of a flight record; `log_time_s` is the monotonic receive time.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// The exact revolution (`morphoplan_msgs/msg/Scan`).
    Scan {
        log_time_s: f64,
        scan: Scan,
    },
    /// The viewer copy (`sensor_msgs/msg/LaserScan`), f32 and evenly spread.
    LaserScan {
        log_time_s: f64,
        scan: Scan,
    },
    State {
        log_time_s: f64,
        state: StateRecord,
    },
    Segments {
        log_time_s: f64,
        segments: SegmentsRecord,
    },
    Plan {
        log_time_s: f64,
        plan: PlanRecord,
    },
    Setpoint {
        log_time_s: f64,
        setpoint: SetpointRecord,
    },
    Metadata {
        name: String,
        entries: Vec<(String, String)>,
    },
    /// A message on a topic this reader does not know.
    Other {
        log_time_s: f64,
        topic: String,
    },
}

/// Iterates the records of one file, held in memory.
pub struct RecordReader {
    bytes: Vec<u8>,
    /// (opcode, content range) of every complete record.
    index: Vec<(u8, std::ops::Range<usize>)>,
    next: usize,
    topics: HashMap<u16, String>,
    truncated: bool,
}

impl RecordReader {
    /// Reads `path`.
    ///
    /// # Errors
    /// [`RecordError::Io`], or [`RecordError::NotMcap`] without the leading magic.
    pub fn open(path: &Path) -> Result<Self, RecordError> {
        Self::from_bytes(std::fs::read(path).map_err(RecordError::Io)?)
    }

    /// # Errors
    /// [`RecordError::NotMcap`] without the leading magic.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, RecordError> {
        if bytes.get(..8) != Some(&MAGIC[..]) {
            return Err(RecordError::NotMcap);
        }
        let body = &bytes[8..];
        let base = body.as_ptr() as usize;
        let mut index = Vec::new();
        let mut footer = false;
        for (opcode, content) in records(body) {
            let start = content.as_ptr() as usize - base + 8;
            footer |= opcode == op::FOOTER;
            index.push((opcode, start..start + content.len()));
        }
        let closed = footer && bytes.ends_with(&MAGIC) && bytes.len() >= 16;
        Ok(Self {
            bytes,
            index,
            next: 0,
            topics: HashMap::new(),
            truncated: !closed,
        })
    }

    /// The file ended before its Footer (a crash or a copy in progress).
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    fn decode(
        &mut self,
        opcode: u8,
        at: usize,
        content: &[u8],
    ) -> Result<Option<Record>, RecordError> {
        let bad = |what: &str| RecordError::Malformed {
            offset: at,
            what: what.to_string(),
        };
        let mut f = Fields::new(content);
        match opcode {
            op::CHANNEL => {
                let id = f.u16().ok_or_else(|| bad("channel id"))?;
                let _schema = f.u16().ok_or_else(|| bad("channel schema"))?;
                let topic = f.str().ok_or_else(|| bad("channel topic"))?;
                self.topics.insert(id, topic);
                Ok(None)
            }
            op::METADATA => {
                let name = f.str().ok_or_else(|| bad("metadata name"))?;
                let entries = f.map().ok_or_else(|| bad("metadata map"))?;
                Ok(Some(Record::Metadata { name, entries }))
            }
            op::MESSAGE => {
                let (ch, _seq, log_ns) = (f.u16(), f.u32(), f.u64());
                let (Some(ch), Some(_), Some(log_ns), Some(_)) = (ch, _seq, log_ns, f.u64()) else {
                    return Err(bad("message header"));
                };
                let topic = self
                    .topics
                    .get(&ch)
                    .cloned()
                    .ok_or_else(|| bad("message on an undeclared channel"))?;
                message(&topic, log_ns as f64 * 1e-9, f.rest())
                    .map(Some)
                    .map_err(|what| bad(&what))
            }
            _ => Ok(None),
        }
    }
}

fn message(topic: &str, log_time_s: f64, data: &[u8]) -> Result<Record, String> {
    fn json<T: serde::de::DeserializeOwned>(topic: &str, d: &[u8]) -> Result<T, String> {
        serde_json::from_slice(d).map_err(|e| format!("{topic}: {e}"))
    }
    Ok(match topic {
        topic::SCAN => Record::Scan {
            log_time_s,
            scan: cdr::decode_scan(data).ok_or("malformed morphoplan_msgs/msg/Scan")?,
        },
        topic::LASER_SCAN => Record::LaserScan {
            log_time_s,
            scan: cdr::decode_laser_scan(data).ok_or("malformed LaserScan")?,
        },
        topic::STATE => Record::State {
            log_time_s,
            state: json(topic, data)?,
        },
        topic::SEGMENTS => Record::Segments {
            log_time_s,
            segments: json(topic, data)?,
        },
        topic::PLAN => Record::Plan {
            log_time_s,
            plan: json(topic, data)?,
        },
        topic::SETPOINT => Record::Setpoint {
            log_time_s,
            setpoint: json(topic, data)?,
        },
        other => Record::Other {
            log_time_s,
            topic: other.to_string(),
        },
    })
}

impl Iterator for RecordReader {
    type Item = Result<Record, RecordError>;

    /// The next record; a malformed one is an `Err` item and iteration goes on after it.
    fn next(&mut self) -> Option<Self::Item> {
        while let Some((opcode, range)) = self.index.get(self.next).cloned() {
            self.next += 1;
            let content = self.bytes[range.clone()].to_vec();
            match self.decode(opcode, range.start, &content) {
                Ok(Some(r)) => return Some(Ok(r)),
                Ok(None) => {}
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}
