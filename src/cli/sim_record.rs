//! `sim --record OUT.mcap`: the flight record written from the simulator's observer.
//!
//! A write error does not abort the flight: it is reported on stderr at once, recording
//! stops (what was flushed stays readable as a cut-short file), the flight finishes, and the
//! command then fails (exit 2) because the record it was asked for is incomplete.

use anyhow::{Context, Result};
use morphoplan::config::Config;
use morphoplan::pipeline::Cycle;
use morphoplan::record::{RecordError, Recorder};
use morphoplan::sim::World;
use std::path::{Path, PathBuf};

/// The recorder of one flight, and the first error it met.
pub struct FlightRecorder {
    path: PathBuf,
    rec: Option<Recorder>,
    error: Option<RecordError>,
}

impl FlightRecorder {
    /// Creates `path` and writes the config and the scenario's reference path as metadata.
    ///
    /// # Errors
    /// When the file cannot be created or written (before anything is flown).
    pub fn create(path: &Path, cfg: &Config, world: &World) -> Result<Self> {
        Self::create_with_reference(path, cfg, Some(&world.reference.waypoints_m))
    }

    /// As [`Self::create`], with the reference waypoints (if known) instead of a scenario.
    ///
    /// # Errors
    /// When the file cannot be created or written.
    pub fn create_with_reference(
        path: &Path,
        cfg: &Config,
        waypoints: Option<&[[f64; 3]]>,
    ) -> Result<Self> {
        let what = || format!("{}: cannot write the flight record", path.display());
        let mut rec = Recorder::create(path, cfg).with_context(what)?;
        if let Some(w) = waypoints {
            rec.write_reference(w).with_context(what)?;
        }
        Ok(Self {
            path: path.to_path_buf(),
            rec: Some(rec),
            error: None,
        })
    }

    /// Records one planner cycle; on the first error, reports it and stops recording.
    pub fn cycle(&mut self, e: &Cycle) {
        let Some(rec) = self.rec.as_mut() else {
            return;
        };
        if let Err(err) = rec.write_cycle(e) {
            eprintln!(
                "error: {}: recording stopped at t {:.1} s: {err}",
                self.path.display(),
                e.t_s
            );
            self.rec = None;
            self.error = Some(err);
        }
    }

    /// Closes the file.
    ///
    /// # Errors
    /// When any write failed, during the flight or now.
    pub fn finish(mut self) -> Result<()> {
        let closed = self.rec.take().map(|r| r.finish().map(drop)).transpose();
        if let Some(e) = self.error.take().map(Err).unwrap_or(closed).err() {
            return Err(e).with_context(|| {
                format!("{}: the flight record is incomplete", self.path.display())
            });
        }
        eprintln!("wrote {}", self.path.display());
        Ok(())
    }
}
