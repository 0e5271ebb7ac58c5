//! A flight record grouped into planner cycles, the input of [`super::replay`].
//!
//! A cycle starts at each scan: the exact `/morphoplan/scan` when the file has it, else the
//! first LaserScan channel (a `ros2 bag record` file, a Foxglove recording). Its state is the
//! latest recorded state at or before the scan's log time (the simulator writes both at the
//! same time; a daemon's state arrives on its own clock), and its recorded segments and plan
//! are the first ones logged at or after the scan and before the next scan. A file without
//! states (only a LiDAR) places every scan at a vehicle hovering at the origin, with a note.

use super::convert::{REFERENCE_METADATA, WAYPOINTS_KEY};
use super::reader::{ChannelInfo, Record, RecordReader};
use super::types::{PlanRecord, SegmentsRecord, StateRecord};
use super::{topic, RecordError};
use crate::perception::Scan;
use std::io::Read;

/// Log times closer than this are the same instant (the file stores integer nanoseconds).
const SAME_TIME_S: f64 = 1e-6;
/// Altitude of the assumed hover when a file has no states and no reference, m.
const DEFAULT_ALTITUDE_M: f64 = 1.0;

/// One recorded planner cycle.
#[derive(Debug, Clone)]
pub struct LoggedCycle {
    /// Log time of the scan (monotonic receive time), s.
    pub t_s: f64,
    /// The revolution (sensor frame, clockwise).
    pub scan: Scan,
    /// The state the cycle planned from (or the assumed hover).
    pub state: StateRecord,
    /// The segments recorded for the cycle.
    pub segments: Option<SegmentsRecord>,
    /// The plan recorded for the cycle.
    pub plan: Option<PlanRecord>,
}

/// Everything `replay` needs from one file.
#[derive(Debug, Clone, Default)]
pub struct FlightLog {
    /// The `config` metadata (TOML), when present.
    pub config_toml: Option<String>,
    /// The `reference` metadata's waypoints [north, east, altitude], m, when present.
    pub waypoints_m: Option<Vec<[f64; 3]>>,
    /// The cycles, in log-time order.
    pub cycles: Vec<LoggedCycle>,
    /// The file ended before its closing magic.
    pub truncated: bool,
    /// Records that did not decode, and scans with no state before them.
    pub skipped: usize,
    /// What was skipped and why (the first few), and where the scans came from.
    pub notes: Vec<String>,
}

/// Messages in file order, before grouping.
#[derive(Default)]
struct Streams {
    exact: Vec<(f64, Scan)>,
    /// LaserScans by topic, topics in order of first appearance.
    laser: Vec<(String, Vec<(f64, Scan)>)>,
    states: Vec<(f64, StateRecord)>,
    segments: Vec<(f64, SegmentsRecord)>,
    plans: Vec<(f64, PlanRecord)>,
}

impl Streams {
    fn take(&mut self, r: Record) -> Option<Record> {
        match r {
            Record::Scan { log_time_s, scan } => self.exact.push((log_time_s, scan)),
            Record::LaserScan {
                log_time_s,
                topic,
                scan,
            } => match self.laser.iter_mut().find(|(t, _)| *t == topic) {
                Some((_, v)) => v.push((log_time_s, scan)),
                None => self.laser.push((topic, vec![(log_time_s, scan)])),
            },
            Record::State { log_time_s, state } => self.states.push((log_time_s, state)),
            Record::Segments {
                log_time_s,
                segments,
            } => self.segments.push((log_time_s, segments)),
            Record::Plan { log_time_s, plan } => self.plans.push((log_time_s, plan)),
            other => return Some(other),
        }
        None
    }

    /// The scan stream to replay and a note on where it came from (None: our exact scans).
    fn scans(&mut self) -> (Vec<(f64, Scan)>, Option<String>) {
        if !self.exact.is_empty() || self.laser.is_empty() {
            return (std::mem::take(&mut self.exact), None);
        }
        let (topic, scans) = self.laser.remove(0);
        let mut note = format!("scans from the LaserScan channel {topic}");
        if !self.laser.is_empty() {
            let others: Vec<&str> = self.laser.iter().map(|(t, _)| t.as_str()).collect();
            note += &format!(" (ignored: {})", others.join(", "));
        }
        (scans, Some(note))
    }
}

/// Whether a channel carries scans this crate reads.
pub fn is_scan_channel(c: &ChannelInfo) -> bool {
    matches!(
        (
            c.topic.as_str(),
            c.schema_name.as_str(),
            c.message_encoding.as_str()
        ),
        (topic::SCAN, _, "cdr")
            | (_, "sensor_msgs/msg/LaserScan", "cdr")
            | (_, "foxglove.LaserScan", "json")
    )
}

/// A complete file, or a cut one that declared channels, must have a scan channel (a file
/// cut before its first channel is a cut file with nothing in it, not a wrong file).
fn require_scan_channel(channels: &[ChannelInfo], truncated: bool) -> Result<(), RecordError> {
    if channels.iter().any(is_scan_channel) || (truncated && channels.is_empty()) {
        return Ok(());
    }
    let found: Vec<String> = channels.iter().map(ToString::to_string).collect();
    Err(RecordError::NoLaserScan {
        found: if found.is_empty() {
            "none".into()
        } else {
            found.join(", ")
        },
    })
}

/// Every scan of a file, in order (the stream [`FlightLog`] would replay).
///
/// # Errors
/// [`RecordError::NoLaserScan`] naming the channels found when none carries scans.
pub fn read_scans<R: Read>(mut reader: RecordReader<R>) -> Result<Vec<Scan>, RecordError> {
    let mut s = Streams::default();
    for r in reader.by_ref().flatten() {
        s.take(r);
    }
    require_scan_channel(&reader.channels(), reader.truncated())?;
    Ok(s.scans().0.into_iter().map(|(_, scan)| scan).collect())
}

impl FlightLog {
    /// Reads a whole file and groups it into cycles.
    ///
    /// # Errors
    /// [`RecordError::NoLaserScan`] naming the channels found when none carries scans.
    pub fn read<R: Read>(mut reader: RecordReader<R>) -> Result<Self, RecordError> {
        let records: Vec<_> = reader.by_ref().collect();
        require_scan_channel(&reader.channels(), reader.truncated())?;
        let mut log = Self::from_records(records, reader.truncated());
        if let Some(why) = reader.stop_reason() {
            log.notes.insert(0, format!("reading stopped early: {why}"));
        }
        Ok(log)
    }

    /// Groups records (as [`RecordReader`] yields them) into cycles.
    /// `truncated`: the file had no footer.
    pub fn from_records<I>(records: I, truncated: bool) -> Self
    where
        I: IntoIterator<Item = Result<Record, RecordError>>,
    {
        let mut log = Self {
            truncated,
            ..Self::default()
        };
        let mut s = Streams::default();
        for r in records {
            match r.map(|r| s.take(r)) {
                Ok(Some(Record::Metadata { name, entries })) => log.metadata(&name, &entries),
                Ok(_) => {}
                Err(e) => log.skip(format!("record skipped: {e}")),
            }
        }
        log.group(s);
        log
    }

    /// A cut file's last cycle may have lost its state or segments to the cut: drop it
    /// rather than replay it with a stale state (when the file records segments at all).
    fn drop_cut_cycle(&mut self) {
        if self.truncated && self.cycles.last().is_some_and(|c| c.segments.is_none()) {
            if let Some(c) = self.cycles.pop() {
                self.skip(format!("scan at {:.3} s skipped: cut short", c.t_s));
            }
        }
    }

    fn skip(&mut self, note: String) {
        self.skipped += 1;
        if self.notes.len() < 10 {
            self.notes.push(note);
        }
    }

    fn metadata(&mut self, name: &str, entries: &[(String, String)]) {
        let get = |k: &str| entries.iter().find(|(key, _)| key == k).map(|(_, v)| v);
        match name {
            "config" => self.config_toml = get("toml").cloned(),
            REFERENCE_METADATA => match get(WAYPOINTS_KEY).map(|v| serde_json::from_str(v)) {
                Some(Ok(w)) => self.waypoints_m = Some(w),
                Some(Err(e)) => self.skip(format!("reference metadata skipped: {e}")),
                None => {}
            },
            _ => {}
        }
    }

    fn group(&mut self, mut s: Streams) {
        let (scans, from) = s.scans();
        self.notes.extend(from);
        let hover = (s.states.is_empty() && !scans.is_empty()).then(|| self.assumed_hover());
        let next: Vec<f64> = scans
            .iter()
            .skip(1)
            .map(|(t, _)| *t)
            .chain([f64::INFINITY])
            .collect();
        for ((t, scan), next_t) in scans.into_iter().zip(next) {
            let state = match &hover {
                Some(x) => StateRecord::from_state(t, x),
                None => match latest_at(&s.states, t) {
                    Some(st) => st.clone(),
                    None => {
                        self.skip(format!(
                            "scan at {t:.3} s skipped: no state at or before it"
                        ));
                        continue;
                    }
                },
            };
            self.cycles.push(LoggedCycle {
                t_s: t,
                scan,
                state,
                segments: first_in(&s.segments, t, next_t).cloned(),
                plan: first_in(&s.plans, t, next_t).cloned(),
            });
        }
        if hover.is_none() {
            self.drop_cut_cycle();
        }
    }

    /// The state assumed for a file without states: hovering at the origin at the
    /// reference's first altitude (or 1 m), with a note.
    fn assumed_hover(&mut self) -> crate::model::State {
        let alt = self
            .waypoints_m
            .as_ref()
            .and_then(|w| w.first())
            .map_or(DEFAULT_ALTITUDE_M, |w| w[2]);
        self.notes.push(format!(
            "no vehicle states in the file: every scan is placed at a vehicle hovering at \
             north 0, east 0, altitude {alt} m, yaw 0"
        ));
        crate::model::hover_state([0.0, 0.0, -alt], 0.0)
    }
}

/// The last entry logged at or before `t_s`.
fn latest_at<T>(v: &[(f64, T)], t_s: f64) -> Option<&T> {
    let k = v.partition_point(|(t, _)| *t <= t_s + SAME_TIME_S);
    k.checked_sub(1).map(|k| &v[k].1)
}

/// The first entry logged in [from_s, before_s).
fn first_in<T>(v: &[(f64, T)], from_s: f64, before_s: f64) -> Option<&T> {
    let k = v.partition_point(|(t, _)| *t < from_s - SAME_TIME_S);
    v.get(k)
        .filter(|(t, _)| *t < before_s - SAME_TIME_S)
        .map(|(_, x)| x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(t_s: f64) -> Record {
        Record::State {
            log_time_s: t_s,
            state: StateRecord::from_state(t_s, &[t_s; crate::model::NX]),
        }
    }

    fn scan(t_s: f64) -> Record {
        Record::Scan {
            log_time_s: t_s,
            scan: Scan::default(),
        }
    }

    #[test]
    fn cycles_take_the_latest_state_and_the_next_outputs() {
        // GIVEN a daemon-like log: a scan before any state, states on their own clock, and
        // segments logged after their scan
        let segs = |t: f64| Record::Segments {
            log_time_s: t,
            segments: SegmentsRecord {
                t_s: t,
                segments: Vec::new(),
            },
        };
        let recs = [
            scan(0.0),
            state(0.05),
            scan(0.1),
            segs(0.12),
            state(0.15),
            scan(0.2),
        ];
        // WHEN grouped
        let log = FlightLog::from_records(recs.into_iter().map(Ok), false);
        // THEN the first scan is skipped, the others use the state before them, and the
        // segments belong to the scan before them only
        assert_eq!(log.skipped, 1);
        let got: Vec<_> = log
            .cycles
            .iter()
            .map(|c| (c.t_s, c.state.t_s, c.segments.is_some()))
            .collect();
        assert_eq!(got, vec![(0.1, 0.05, true), (0.2, 0.15, false)]);
    }

    #[test]
    fn a_cut_drops_the_incomplete_last_cycle_and_bad_metadata_is_a_note() {
        let bad = Record::Metadata {
            name: REFERENCE_METADATA.into(),
            entries: vec![(WAYPOINTS_KEY.into(), "[[1, 2]".into())],
        };
        let recs = [bad, state(0.0), scan(0.0)];
        let log = FlightLog::from_records(recs.into_iter().map(Ok), true);
        assert!(log.cycles.is_empty() && log.waypoints_m.is_none());
        assert_eq!(log.skipped, 2, "{:?}", log.notes);
    }

    #[test]
    fn a_lidar_only_file_replays_from_an_assumed_hover() {
        // GIVEN a ros2-style file: LaserScans on one topic, no states, no segments, cut short
        let ls = |t: f64| Record::LaserScan {
            log_time_s: t,
            topic: "/ros_scan".into(),
            scan: Scan::default(),
        };
        let recs = [ls(5.0), ls(5.1), ls(5.2)];
        let log = FlightLog::from_records(recs.into_iter().map(Ok), true);
        // THEN every scan is a cycle at a hover at the origin, 1 m up, and the notes say so
        assert_eq!(log.cycles.len(), 3, "{:?}", log.notes);
        let c = &log.cycles[1];
        assert_eq!(
            (c.state.t_s, c.state.position_ned_m),
            (5.1, [0.0, 0.0, -1.0])
        );
        assert!(
            log.notes.iter().any(|n| n.contains("/ros_scan")),
            "{:?}",
            log.notes
        );
        assert!(
            log.notes.iter().any(|n| n.contains("hovering")),
            "{:?}",
            log.notes
        );
    }
}
