//! A flight record grouped into planner cycles, the input of [`super::replay`].
//!
//! A cycle starts at each exact scan (`/morphoplan/scan`). Its state is the latest recorded
//! state at or before the scan's log time (the simulator writes both at the same time; a
//! daemon's state arrives on its own clock), and its recorded segments and plan are the
//! first ones logged at or after the scan and before the next scan.

use super::convert::{REFERENCE_METADATA, WAYPOINTS_KEY};
use super::types::{PlanRecord, SegmentsRecord, StateRecord};
use super::{Record, RecordError};
use crate::perception::Scan;

/// Log times closer than this are the same instant (the file stores integer nanoseconds).
const SAME_TIME_S: f64 = 1e-6;

/// One recorded planner cycle.
#[derive(Debug, Clone)]
pub struct LoggedCycle {
    /// Log time of the scan (monotonic receive time), s.
    pub t_s: f64,
    pub scan: Scan,
    pub state: StateRecord,
    pub segments: Option<SegmentsRecord>,
    pub plan: Option<PlanRecord>,
}

/// Everything `replay` needs from one file.
#[derive(Debug, Clone, Default)]
pub struct FlightLog {
    /// The `config` metadata (TOML), when present.
    pub config_toml: Option<String>,
    /// The `reference` metadata's waypoints [north, east, altitude], m, when present.
    pub waypoints_m: Option<Vec<[f64; 3]>>,
    pub cycles: Vec<LoggedCycle>,
    /// The file ended before its footer.
    pub truncated: bool,
    /// Records that did not decode, and scans with no state before them.
    pub skipped: usize,
    /// What was skipped and why (the first few).
    pub notes: Vec<String>,
}

/// Messages in file order, before grouping.
#[derive(Default)]
struct Streams {
    scans: Vec<(f64, Scan)>,
    states: Vec<(f64, StateRecord)>,
    segments: Vec<(f64, SegmentsRecord)>,
    plans: Vec<(f64, PlanRecord)>,
}

impl FlightLog {
    /// Groups the records of a file (as [`super::RecordReader`] yields them) into cycles.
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
            match r {
                Ok(r) => log.take(r, &mut s),
                Err(e) => log.skip(format!("record skipped: {e}")),
            }
        }
        log.group(s);
        log.drop_cut_cycle();
        log
    }

    /// A cut file's last cycle may have lost its state or segments to the cut: drop it
    /// rather than replay it with a stale state.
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

    fn take(&mut self, r: Record, s: &mut Streams) {
        match r {
            Record::Scan { log_time_s, scan } => s.scans.push((log_time_s, scan)),
            Record::State { log_time_s, state } => s.states.push((log_time_s, state)),
            Record::Segments {
                log_time_s,
                segments,
            } => s.segments.push((log_time_s, segments)),
            Record::Plan { log_time_s, plan } => s.plans.push((log_time_s, plan)),
            Record::Metadata { name, entries } => self.metadata(&name, &entries),
            _ => {}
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

    fn group(&mut self, s: Streams) {
        let next: Vec<f64> = s
            .scans
            .iter()
            .skip(1)
            .map(|(t, _)| *t)
            .chain([f64::INFINITY])
            .collect();
        for ((t, scan), next_t) in s.scans.into_iter().zip(next) {
            let Some(state) = latest_at(&s.states, t) else {
                self.skip(format!(
                    "scan at {t:.3} s skipped: no state at or before it"
                ));
                continue;
            };
            self.cycles.push(LoggedCycle {
                t_s: t,
                scan,
                state: state.clone(),
                segments: first_in(&s.segments, t, next_t).cloned(),
                plan: first_in(&s.plans, t, next_t).cloned(),
            });
        }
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
}
