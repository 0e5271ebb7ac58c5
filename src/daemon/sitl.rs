//! `sitl`: the companion against the simulated autopilot over loopback UDP, in lock step on
//! simulated time. Each plant step: the autopilot reads its socket, advances its plant and
//! follower and sends telemetry; the companion reads its socket, plans at 10 Hz on a ray-cast
//! scan taken from the autopilot's true pose (perception uses the pose the telemetry
//! reports), and sends heartbeat, setpoints and commands. The companion listens like on PX4's
//! port 14540 and the autopilot sends to it, so the companion learns its peer as with PX4.
//!
//! The simulated vehicle has no pilot, so the companion runs with `link.request_offboard` and
//! `link.arm` on: it asks for OFFBOARD and arms by itself, as a user who opted in would have it.
//!
//! The sockets are real; only the clock is simulated, so a run does not depend on machine
//! load except through the planner's budget (`sim.wall_clock_budget`, as in `sim`) and a
//! datagram that loopback delivers one plant step late.

use super::companion::{Companion, LinkStage};
use crate::config::Config;
use crate::link::codec::{self, Framer};
use crate::link::peer::PeerLock;
use crate::link::udp::{UdpError, UdpLink};
use crate::link::Endpoint;
use crate::link::Phase;
use crate::model::ix;
use crate::mpc::Clock;
use crate::pipeline::{Cycle, PLANNER_RATE_HZ};
use crate::sim::autopilot::{self, SimAutopilot};
use crate::sim::metrics::Metrics;
use crate::sim::runner;
use crate::sim::{LidarSim, World};

/// Link figures of a SITL run (simulated time).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LinkFigures {
    /// When the simulated autopilot first entered OFFBOARD, s.
    pub offboard_at_s: Option<f64>,
    /// When it was first armed, s.
    pub armed_at_s: Option<f64>,
    /// When the companion's link first flew plans (phase Active), s.
    pub active_at_s: Option<f64>,
    /// Setpoints the autopilot received per second of simulated time.
    pub setpoint_rate_hz: f64,
    /// SET_POSITION_TARGET_LOCAL_NED messages the autopilot received.
    pub setpoints_received: usize,
    /// … of which it rejected.
    pub setpoints_rejected: usize,
    /// Datagrams the companion sent.
    pub datagrams_to_autopilot: usize,
    /// Datagrams the autopilot sent.
    pub datagrams_to_companion: usize,
    /// The companion's link phase at the end.
    pub final_phase: String,
}

/// A finished SITL run.
pub struct SitlResult {
    /// The flight, as `sim` reports it.
    pub metrics: Metrics,
    /// The link's figures.
    pub link: LinkFigures,
}

/// The two loopback sockets.
struct Sockets {
    companion: UdpLink,
    autopilot: UdpLink,
}

fn sockets() -> Result<Sockets, UdpError> {
    let companion = UdpLink::open(&Endpoint::UdpIn(([127, 0, 0, 1], 0).into()))?;
    let to = companion.local_addr()?.to_string();
    let autopilot = UdpLink::open(&Endpoint::UdpOut(to))?;
    Ok(Sockets {
        companion,
        autopilot,
    })
}

/// Flies `world` with the companion and the simulated autopilot until the goal or the
/// scenario's duration; `observer` sees each planner cycle and the link after it.
///
/// # Errors
/// When the loopback sockets cannot be opened or used.
pub fn run(
    world: &World,
    cfg: &Config,
    clock: &dyn Clock,
    observer: &mut dyn FnMut(&Cycle, &mut LinkStage),
) -> Result<SitlResult, UdpError> {
    let mut cfg = cfg.clone();
    cfg.link.request_offboard = true;
    cfg.link.arm = true;
    let cfg = &cfg;
    let planner_cfg = runner::planner_config(cfg);
    let x0 = world.start_state();
    let wps = world.reference.waypoints_m.clone();
    let mut comp = Companion::new(cfg, &planner_cfg, Some(wps.clone()), PeerLock::learning());
    let mut ap = SimAutopilot::new(cfg, x0);
    let mut ap_framer = Framer::new(autopilot::SYSTEM_ID, codec::AUTOPILOT_COMPONENT_ID);
    let mut lidar = LidarSim::new(&cfg.lidar, &cfg.sim);
    let mut sk = sockets()?;
    let mut st = runner::Stats::new(world, cfg);
    let mut fig = LinkFigures::default();
    let dt = ap.plant_dt_s();
    let plan_every = (cfg.sim.plant_rate_hz / PLANNER_RATE_HZ).round() as usize;
    let steps = (world.duration_s / dt).ceil() as usize;
    for step in 0..=steps {
        let t = step as f64 * dt;
        let x = *ap.state();
        if st.plant_step(&x, t) {
            break;
        }
        while let Some((d, _)) = sk.autopilot.try_recv()? {
            for (h, m) in codec::decode_datagram(d) {
                ap.handle(&h, &m);
            }
        }
        ap.advance();
        for m in ap.drain_outbox() {
            fig.datagrams_to_companion += usize::from(sk.autopilot.send(&ap_framer.frame(&m))?);
        }
        while let Some((d, from)) = sk.companion.try_recv()? {
            comp.link.receive_datagram(d, from, t);
        }
        if step % plan_every == 0 {
            let scan = lidar.scan(
                world,
                [x[ix::PN], x[ix::PE], x[ix::PD]],
                [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]],
                t,
            );
            if let Some(c) = comp.plan_cycle(&scan, t, clock) {
                st.record_cycle(&c, [x[0], x[1]], &wps);
                observer(&c, &mut comp.link);
            }
        }
        let to = comp.link.destination();
        for f in comp.link.outgoing(t) {
            if let Some(to) = to {
                fig.datagrams_to_autopilot += usize::from(sk.companion.send_to(&f, to)?);
            }
        }
        note_phases(&mut fig, &ap, comp.link.offboard().phase(), t);
    }
    let t_end = ap.time_s().max(dt);
    fig.setpoints_received = ap.setpoints_received;
    fig.setpoints_rejected = ap.setpoints_rejected;
    fig.setpoint_rate_hz = ap.setpoints_received as f64 / t_end;
    fig.final_phase = format!("{:?}", comp.link.offboard().phase());
    let metrics = runner::summarize(world, cfg, &st);
    Ok(SitlResult { metrics, link: fig })
}

fn note_phases(fig: &mut LinkFigures, ap: &SimAutopilot, phase: Phase, t: f64) {
    if fig.offboard_at_s.is_none() && ap.main_mode() == codec::PX4_MAIN_MODE_OFFBOARD {
        fig.offboard_at_s = Some(t);
    }
    if fig.armed_at_s.is_none() && ap.armed() {
        fig.armed_at_s = Some(t);
    }
    if fig.active_at_s.is_none() && phase == Phase::Active {
        fig.active_at_s = Some(t);
    }
}
