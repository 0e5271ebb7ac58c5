//! `sitl SCENARIO --mavlink ENDPOINT --lidar-pty PATH`: the simulated vehicle served in real
//! time to a companion in another process, the way PX4 SITL serves one — MAVLink over UDP
//! from the simulated autopilot ([`crate::sim::autopilot`], starting landed on the ground,
//! disarmed, in POSCTL), and its ray-cast LiDAR as an RPLIDAR device on a pseudo-terminal
//! (the device emulator answering GET_INFO, GET_HEALTH and SCAN), linked at PATH. Each
//! revolution is ray-cast from the true pose just before the emulator streams it.
//!
//! A std loop on the wall clock: read datagrams, advance the plant to the present, send what
//! the autopilot publishes, sleep a millisecond. It records what a receiver of the companion's
//! stream can measure: setpoint arrival times (rate and jitter), the commands it got, when
//! it went to OFFBOARD, armed, took off, and — with a LiDAR outage injected — how long the
//! companion took to hold.

use crate::config::Config;
use crate::lidar::emulator::frames::StreamKind;
use crate::lidar::emulator::pty::{PtyEmulator, PtyError};
use crate::lidar::emulator::EmulatorConfig;
use crate::link::codec::{self, Framer, MavMessage};
use crate::link::udp::{UdpError, UdpLink};
use crate::link::Endpoint;
use crate::model::{ix, State};
use crate::perception::Scan;
use crate::sim::autopilot::{self, SimAutopilot};
use crate::sim::metrics::{self, check_expect, Metrics};
use crate::sim::runner;
use crate::sim::{LidarSim, World};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Why the served SITL could not run.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The MAVLink UDP endpoint could not be set up.
    #[error(transparent)]
    Udp(#[from] UdpError),
    /// The pseudo-terminal the LiDAR emulator serves could not be opened.
    #[error("the LiDAR pseudo-terminal: {0}")]
    Pty(#[from] PtyError),
    /// The path given for the LiDAR could not be made a link to the pty.
    #[error("{path}: cannot link the LiDAR there: {source}")]
    Link {
        /// The path.
        path: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A UDP socket error.
    #[error("UDP I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// How the vehicle is served.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// `udpout:` (to a companion on `udpin:`, as PX4 SITL does) or `udpin:`.
    pub mavlink: Endpoint,
    /// Where the LiDAR device appears (a symlink to the pty).
    pub lidar_pty: PathBuf,
    /// The LiDAR stalls (answers and streams nothing) between these times, s.
    pub lidar_outage_s: Option<(f64, f64)>,
    /// Stop after this long (default: the scenario's duration).
    pub duration_s: Option<f64>,
}

/// What the autopilot side measured.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Served {
    /// When the autopilot first entered OFFBOARD, s since the start.
    pub offboard_at_s: Option<f64>,
    /// When the vehicle was first armed, s.
    pub armed_at_s: Option<f64>,
    /// When the vehicle left the ground.
    pub airborne_at_s: Option<f64>,
    /// SET_POSITION_TARGET_LOCAL_NED messages received.
    pub setpoints_received: usize,
    /// … of which rejected (wrong frame, type mask or target, a non-finite value).
    pub setpoints_rejected: usize,
    /// Setpoints per second between the first and the last one received.
    pub setpoint_rate_hz: f64,
    /// Median interval between consecutive setpoints at the receiver, ms.
    pub setpoint_interval_ms_p50: f64,
    /// 99th percentile of those intervals, ms.
    pub setpoint_interval_ms_p99: f64,
    /// Longest interval, ms.
    pub setpoint_interval_ms_max: f64,
    /// Standard deviation of those intervals, ms.
    pub setpoint_jitter_ms: f64,
    /// DO_SET_MODE commands received.
    pub mode_requests: usize,
    /// ARM/DISARM commands received.
    pub arm_requests: usize,
    /// From the start of an injected LiDAR outage to the companion's HOLD (its STATUSTEXT
    /// comes with its first held setpoint), s.
    pub hold_after_lidar_outage_s: Option<f64>,
    /// The companion's STATUSTEXTs with their times.
    pub companion_texts: Vec<(f64, String)>,
    /// Why the run ended: the goal, the time limit, or a signal.
    pub ended_by: String,
}

/// A finished served run.
pub struct ServeResult {
    /// The flight, as `sim` reports it.
    pub metrics: Metrics,
    /// What the autopilot side measured of the link.
    pub link: Served,
}

/// The emulated device: a revolution of `lidar.beams_per_turn` samples every 1/`rate_hz` s.
fn emulator_config(cfg: &Config) -> EmulatorConfig {
    let us = 1e6 / (cfg.lidar.rate_hz * cfg.lidar.beams_per_turn as f64);
    EmulatorConfig {
        typical: StreamKind::Express,
        standard_us: us,
        express_us: us,
        dense_us: us,
        max_distance_m: cfg.lidar.range_max_m,
        ..EmulatorConfig::default()
    }
}

/// Ray-casts a revolution from the pose in `pose`, in the sensor frame (the inverse of the
/// mount yaw and flip the companion applies).
fn revolution_source(
    world: &World,
    cfg: &Config,
    pose: Arc<Mutex<State>>,
) -> Box<dyn FnMut() -> Scan + Send> {
    let mut lidar = LidarSim::new(&cfg.lidar, &cfg.sim);
    let world = world.clone();
    let (yaw, flip) = (cfg.lidar.mount_yaw_deg.to_radians(), cfg.lidar.flip);
    Box::new(move || {
        let x = pose.lock().map(|p| *p).unwrap_or([0.0; crate::model::NX]);
        let p = [x[ix::PN], x[ix::PE], x[ix::PD]];
        let mut s = lidar.scan(&world, p, [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]], 0.0);
        for a in &mut s.angles_rad {
            let b = *a - yaw;
            *a = (if flip { -b } else { b }).rem_euclid(std::f64::consts::TAU);
        }
        s
    })
}

/// Links `path` to the pty (replacing an old link, never a file that is not one).
fn link_device(path: &Path, target: &str) -> Result<(), ServeError> {
    let err = |source| ServeError::Link {
        path: path.to_path_buf(),
        source,
    };
    if let Ok(m) = std::fs::symlink_metadata(path) {
        if !m.file_type().is_symlink() {
            return Err(err(std::io::ErrorKind::AlreadyExists.into()));
        }
        std::fs::remove_file(path).map_err(err)?;
    }
    std::os::unix::fs::symlink(target, path).map_err(err)
}

/// Serves `world` until the goal, the time limit, or `stop`.
///
/// # Errors
/// The socket, the pty or its link cannot be made.
pub fn serve(
    world: &World,
    cfg: &Config,
    opts: &ServeOptions,
    stop: &AtomicBool,
) -> Result<ServeResult, ServeError> {
    let mut ap = SimAutopilot::on_ground(cfg, world.start_state());
    let pose = Arc::new(Mutex::new(*ap.state()));
    let emu = PtyEmulator::spawn_source(
        emulator_config(cfg),
        revolution_source(world, cfg, pose.clone()),
    )?;
    link_device(&opts.lidar_pty, emu.path())?;
    let mut link = UdpLink::open(&opts.mavlink)?;
    tracing::info!(
        "sitl {}: serving the vehicle (landed, disarmed, POSCTL) on UDP {} ({:?}), its LiDAR at {}",
        world.name,
        link.local_addr()?,
        opts.mavlink,
        opts.lidar_pty.display()
    );
    let mut framer = Framer::new(autopilot::SYSTEM_ID, codec::AUTOPILOT_COMPONENT_ID);
    let mut flight = Flight::new(world, cfg);
    let limit_s = opts.duration_s.unwrap_or(world.duration_s);
    let epoch = Instant::now();
    let ended_by = loop {
        let t = epoch.elapsed().as_secs_f64();
        if stop.load(Ordering::Relaxed) {
            break "a signal";
        }
        if t > limit_s {
            break "the time limit";
        }
        while let Some((d, _)) = link.try_recv()? {
            for (h, m) in codec::decode_datagram(d) {
                if matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)) {
                    flight.arrivals_s.push(t);
                }
                ap.handle(&h, &m);
            }
        }
        if flight.advance(&mut ap, t) {
            break "the goal";
        }
        if let Ok(mut p) = pose.lock() {
            *p = *ap.state();
        }
        for m in ap.drain_outbox() {
            link.send(&framer.frame(&m))?;
        }
        if let Some((a, b)) = opts.lidar_outage_s {
            emu.set_silent(t >= a && t < b);
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let _ = std::fs::remove_file(&opts.lidar_pty);
    drop(emu);
    Ok(flight.finish(world, cfg, &ap, ended_by, opts.lidar_outage_s))
}

/// The flight's account on the autopilot's side.
struct Flight<'w> {
    stats: runner::Stats<'w>,
    wps: Vec<[f64; 3]>,
    dev: Vec<f64>,
    next_dev_s: f64,
    arrivals_s: Vec<f64>,
    fig: Served,
}

impl<'w> Flight<'w> {
    fn new(world: &'w World, cfg: &Config) -> Self {
        Self {
            stats: runner::Stats::new(world, cfg),
            wps: world.reference.waypoints_m.clone(),
            dev: Vec::new(),
            next_dev_s: 0.0,
            arrivals_s: Vec::new(),
            fig: Served::default(),
        }
    }

    /// Advances the plant to `t_s`; true at the goal.
    fn advance(&mut self, ap: &mut SimAutopilot, t_s: f64) -> bool {
        while ap.time_s() < t_s {
            let (x, now) = (*ap.state(), ap.time_s());
            if self.fig.airborne_at_s.is_none() && ap.armed() && !ap.landed() {
                self.fig.airborne_at_s = Some(now);
            }
            if self.fig.offboard_at_s.is_none() && ap.main_mode() == codec::PX4_MAIN_MODE_OFFBOARD {
                self.fig.offboard_at_s = Some(now);
            }
            if self.fig.armed_at_s.is_none() && ap.armed() {
                self.fig.armed_at_s = Some(now);
            }
            if self.fig.airborne_at_s.is_some() {
                // Clearance, fold and goal count in the air (the ground is not a collision).
                if self.stats.plant_step(&x, now) {
                    return true;
                }
                if now >= self.next_dev_s {
                    self.next_dev_s = now + 0.1;
                    self.dev
                        .push(metrics::distance_to_polyline_m([x[0], x[1]], &self.wps));
                }
            }
            ap.advance();
        }
        false
    }
}

impl Flight<'_> {
    /// The metrics (as `sim`'s, deviation sampled at 10 Hz in the air) and the link figures.
    fn finish(
        mut self,
        world: &World,
        cfg: &Config,
        ap: &SimAutopilot,
        ended_by: &str,
        outage: Option<(f64, f64)>,
    ) -> ServeResult {
        let mut m = runner::summarize(world, cfg, &self.stats);
        if !self.dev.is_empty() {
            m.mean_deviation_m = self.dev.iter().sum::<f64>() / self.dev.len() as f64;
            m.max_deviation_m = self.dev.iter().copied().fold(0.0, f64::max);
        }
        m.expect_failures = check_expect(&world.expect, &m);
        m.expect_met = m.expect_failures.is_empty();
        let f = &mut self.fig;
        f.setpoints_received = ap.setpoints_received;
        f.setpoints_rejected = ap.setpoints_rejected;
        f.mode_requests = ap.mode_requests;
        f.arm_requests = ap.arm_requests;
        f.companion_texts = ap.texts.clone();
        f.ended_by = ended_by.to_string();
        let gaps_ms: Vec<f64> = self
            .arrivals_s
            .windows(2)
            .map(|w| (w[1] - w[0]) * 1e3)
            .collect();
        if let (Some(a), Some(b)) = (self.arrivals_s.first(), self.arrivals_s.last()) {
            f.setpoint_rate_hz = (self.arrivals_s.len() - 1) as f64 / (b - a).max(1e-9);
        }
        if !gaps_ms.is_empty() {
            let mean = gaps_ms.iter().sum::<f64>() / gaps_ms.len() as f64;
            let var =
                gaps_ms.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gaps_ms.len() as f64;
            f.setpoint_jitter_ms = var.sqrt();
            f.setpoint_interval_ms_p50 = metrics::percentile(&gaps_ms, 50.0);
            f.setpoint_interval_ms_p99 = metrics::percentile(&gaps_ms, 99.0);
            f.setpoint_interval_ms_max = metrics::percentile(&gaps_ms, 100.0);
        }
        f.hold_after_lidar_outage_s = outage.and_then(|(a, _)| {
            ap.texts
                .iter()
                .find(|(t, text)| *t >= a && text.contains("HOLD"))
                .map(|(t, _)| t - a)
        });
        ServeResult {
            metrics: m,
            link: self.fig,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_emulated_lidar_turns_at_the_configured_rate_and_range_in_every_mode() {
        // A configuration unlike the emulator's A2-like defaults: 7 revolutions of 360
        // samples per second, 8 m range.
        let mut cfg = Config::default();
        (
            cfg.lidar.rate_hz,
            cfg.lidar.beams_per_turn,
            cfg.lidar.range_max_m,
        ) = (7.0, 360, 8.0);
        let e = emulator_config(&cfg);
        let turn_s = |us: f64| us * 360.0 / 1e6;
        for (mode, us) in [
            ("standard", e.standard_us),
            ("express", e.express_us),
            ("dense", e.dense_us),
        ] {
            assert!(
                (turn_s(us) - 1.0 / 7.0).abs() < 1e-12,
                "{mode}: {us} µs a sample"
            );
        }
        assert_eq!(e.max_distance_m, 8.0);
        assert_eq!(e.typical, StreamKind::Express);
    }
}
