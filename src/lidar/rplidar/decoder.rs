//! The device → host byte-stream decoder: descriptors, single responses and measurement
//! streams, resynchronizing after garbage, truncation or corruption.

use super::capsule::{
    self, Capsule, CapsuleFault, CapsulePairer, CAPSULE_SIZE, DENSE_SAMPLES, EXPRESS_SAMPLES,
};
use super::node::Node;
use super::response::{AnswerType, Descriptor, DeviceInfo, Health, LidarConf, SampleRate};
use super::{RplidarError, SYNC_5A, SYNC_A5};

/// Longest single response accepted, bytes; a longer descriptor is taken for garbage.
pub const MAX_SINGLE_RESPONSE: u32 = 1024;

/// What the device said.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A response descriptor: what follows.
    Descriptor(Descriptor),
    /// A GET_INFO answer.
    Info(DeviceInfo),
    /// A GET_HEALTH answer.
    Health(Health),
    /// A GET_SAMPLERATE answer.
    SampleRate(SampleRate),
    /// A GET_LIDAR_CONF answer.
    Conf(LidarConf),
    /// A single response (or a stream frame) of a type not decoded here, or too short for
    /// its type.
    Response {
        /// The descriptor's answer type.
        answer: AnswerType,
        /// The raw payload.
        payload: Vec<u8>,
    },
    /// One measurement (from a standard node or a capsule sample).
    Node(Node),
}

/// Counters of what was thrown away, for logs and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Bytes skipped while looking for a descriptor, a node or a capsule.
    pub skipped_bytes: u64,
    /// Capsules with good sync nibbles and a bad checksum.
    pub bad_checksums: u64,
    /// Single responses too short for their type.
    pub bad_responses: u64,
    /// Measurements lost to a corrupted frame where one was due (right after the descriptor
    /// or the previous frame): a standard node failing its check bits counts 1; a capsule
    /// failing its sync nibbles or checksum counts its own samples and those of the capsule
    /// before it, whose angles needed its start angle. Bytes skipped while out of step are
    /// in `skipped_bytes` only: what they held is unknown.
    pub dropped_nodes: u64,
}

#[derive(Debug, Clone, Copy)]
enum State {
    Descriptor,
    Single(Descriptor),
    Stream(Descriptor),
}

/// Incremental decoder: feed it bytes as they arrive, in any split.
#[derive(Debug)]
pub struct Decoder {
    buf: Vec<u8>,
    pos: usize,
    state: State,
    pairer: CapsulePairer,
    /// Samples of the capsule waiting in `pairer` for its successor.
    pending_samples: usize,
    /// A frame is due at `pos`: the last step in the stream consumed a frame or the
    /// descriptor, so a failed check there is a corrupted frame, not misalignment.
    in_step: bool,
    nodes: Vec<Node>,
    /// What was skipped, dropped or failed its checks so far.
    pub stats: DecoderStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

enum Step {
    /// Consumed this many bytes.
    Used(usize),
    /// Slide by one byte: not aligned.
    Skip,
    NeedMore,
}

impl Decoder {
    /// A decoder waiting for a descriptor.
    pub fn new() -> Self {
        Self {
            buf: Vec::with_capacity(4096),
            pos: 0,
            state: State::Descriptor,
            pairer: CapsulePairer::default(),
            pending_samples: 0,
            in_step: false,
            nodes: Vec::with_capacity(40),
            stats: DecoderStats::default(),
        }
    }

    /// Drops buffered bytes and waits for a descriptor: call after sending a request.
    pub fn reset(&mut self) {
        self.buf.clear();
        self.pos = 0;
        self.state = State::Descriptor;
        self.pairer.reset();
        self.pending_samples = 0;
        self.in_step = false;
    }

    /// The descriptor of the measurement stream being decoded, if any.
    pub fn stream(&self) -> Option<Descriptor> {
        match self.state {
            State::Stream(d) => Some(d),
            _ => None,
        }
    }

    /// Decodes `bytes`, appending every event they complete to `out`.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Event>) {
        self.buf.extend_from_slice(bytes);
        loop {
            let step = match self.state {
                State::Descriptor => self.descriptor(out),
                State::Single(d) => self.single(d, out),
                State::Stream(d) => self.frame(d, out),
            };
            match step {
                Step::Used(n) => self.pos += n,
                Step::Skip => {
                    self.stats.skipped_bytes += 1;
                    self.pos += 1;
                }
                Step::NeedMore => break,
            }
        }
        self.buf.drain(..self.pos);
        self.pos = 0;
    }

    fn descriptor(&mut self, out: &mut Vec<Event>) -> Step {
        let b = &self.buf[self.pos..];
        let Some(start) = b.windows(2).position(|w| w == [SYNC_A5, SYNC_5A]) else {
            // Keep a trailing A5: it may start a descriptor.
            let keep = usize::from(b.last() == Some(&SYNC_A5));
            let skip = b.len() - keep;
            self.stats.skipped_bytes += skip as u64;
            self.pos += skip;
            return Step::NeedMore;
        };
        if start > 0 {
            self.stats.skipped_bytes += start as u64;
            return Step::Used(start);
        }
        let Some(raw) = b.get(..Descriptor::SIZE) else {
            return Step::NeedMore;
        };
        let raw: [u8; 7] = raw.try_into().unwrap_or([0; 7]);
        let Some(d) = Descriptor::decode(&raw).filter(plausible) else {
            return Step::Skip;
        };
        out.push(Event::Descriptor(d));
        self.pairer.reset();
        self.pending_samples = 0;
        self.in_step = true;
        self.state = if d.multiple {
            State::Stream(d)
        } else {
            State::Single(d)
        };
        Step::Used(Descriptor::SIZE)
    }

    fn single(&mut self, d: Descriptor, out: &mut Vec<Event>) -> Step {
        let len = d.length as usize;
        let Some(p) = self.buf.get(self.pos..self.pos + len) else {
            return Step::NeedMore;
        };
        match decode_single(d.answer, p) {
            Ok(e) => out.push(e),
            Err(_) => {
                self.stats.bad_responses += 1;
                out.push(Event::Response {
                    answer: d.answer,
                    payload: p.to_vec(),
                });
            }
        }
        self.state = State::Descriptor;
        Step::Used(len)
    }

    fn frame(&mut self, d: Descriptor, out: &mut Vec<Event>) -> Step {
        let step = self.frame_step(d, out);
        self.in_step =
            matches!(step, Step::Used(_)) || (self.in_step && matches!(step, Step::NeedMore));
        step
    }

    fn frame_step(&mut self, d: Descriptor, out: &mut Vec<Event>) -> Step {
        let len = d.length as usize;
        let Some(b) = self.buf.get(self.pos..self.pos + len) else {
            return Step::NeedMore;
        };
        match d.answer {
            AnswerType::Measurement => {
                let raw: [u8; 5] = b.try_into().unwrap_or([0; 5]);
                match Node::decode_standard(&raw) {
                    Some(n) => out.push(Event::Node(n)),
                    None => {
                        self.stats.dropped_nodes += u64::from(self.in_step);
                        return Step::Skip;
                    }
                }
            }
            AnswerType::Capsuled | AnswerType::DenseCapsuled => {
                let raw: &[u8; CAPSULE_SIZE] = match b.try_into() {
                    Ok(r) => r,
                    Err(_) => return Step::Skip,
                };
                let express = d.answer == AnswerType::Capsuled;
                let samples = if express {
                    EXPRESS_SAMPLES
                } else {
                    DENSE_SAMPLES
                };
                if let Err(f) = capsule::check(raw) {
                    if f == CapsuleFault::Checksum {
                        self.stats.bad_checksums += 1;
                    }
                    if self.in_step {
                        self.stats.dropped_nodes += (samples + self.pending_samples) as u64;
                    }
                    self.pairer.reset();
                    self.pending_samples = 0;
                    return Step::Skip;
                }
                let c = if express {
                    Capsule::parse_express(raw)
                } else {
                    Capsule::parse_dense(raw)
                };
                self.nodes.clear();
                self.pairer.push(c, &mut self.nodes);
                self.pending_samples = samples;
                out.extend(self.nodes.iter().map(|&n| Event::Node(n)));
            }
            answer => out.push(Event::Response {
                answer,
                payload: b.to_vec(),
            }),
        }
        Step::Used(len)
    }
}

/// A descriptor garbage is unlikely to fake: bounded single responses, and measurement
/// streams with their type's frame size.
fn plausible(d: &Descriptor) -> bool {
    if !d.multiple {
        return d.length <= MAX_SINGLE_RESPONSE;
    }
    match d.answer {
        AnswerType::Measurement => d.length == 5,
        AnswerType::Capsuled | AnswerType::DenseCapsuled => d.length == CAPSULE_SIZE as u32,
        AnswerType::UltraCapsuled => d.length == 132,
        _ => d.length > 0 && d.length <= MAX_SINGLE_RESPONSE,
    }
}

fn decode_single(answer: AnswerType, p: &[u8]) -> Result<Event, RplidarError> {
    Ok(match answer {
        AnswerType::DevInfo => Event::Info(DeviceInfo::decode(p)?),
        AnswerType::DevHealth => Event::Health(Health::decode(p)?),
        AnswerType::SampleRate => Event::SampleRate(SampleRate::decode(p)?),
        AnswerType::LidarConf => Event::Conf(LidarConf::decode(p)?),
        answer => Event::Response {
            answer,
            payload: p.to_vec(),
        },
    })
}
