//! The companion's link side, shared by `run` (wall clock) and the in-process `sitl`
//! (simulated time): datagrams or serial bytes in → peer discipline → the offboard state
//! machine; finished planner cycles in; MAVLink frames out. No socket and no clock here.

use crate::config::Config;
use crate::link::codec::{self, Framer, MavHeader, MavMessage};
use crate::link::peer::PeerLock;
use crate::link::Offboard;
use crate::model::{ix, State};
use crate::mpc::{Clock, PlanStatus};
use crate::perception::Scan;
use crate::pipeline::{Cycle, PlanStage};
use std::net::SocketAddr;

/// The link side: peer lock, offboard state machine, framing, counters.
pub struct LinkStage {
    offboard: Offboard,
    framer: Framer,
    peer: PeerLock,
    /// Datagrams that held no MAVLink message.
    pub garbage_datagrams: u64,
    /// SET_POSITION_TARGET_LOCAL_NED messages sent.
    pub setpoints_sent: u64,
}

impl LinkStage {
    /// `peer`: [`PeerLock::learning`] for `udpin:` and serial, [`PeerLock::fixed`] for `udpout:`.
    pub fn new(cfg: &Config, peer: PeerLock) -> Self {
        let system_id = u8::try_from(cfg.link.system_id).unwrap_or(1);
        Self {
            offboard: Offboard::new(cfg),
            framer: Framer::new(system_id, codec::COMPANION_COMPONENT_ID),
            peer,
            garbage_datagrams: 0,
            setpoints_sent: 0,
        }
    }

    /// The offboard state machine.
    pub fn offboard(&self) -> &Offboard {
        &self.offboard
    }

    /// The offboard state machine, to feed it.
    pub fn offboard_mut(&mut self) -> &mut Offboard {
        &mut self.offboard
    }

    /// The peer lock and its counts.
    pub fn peer(&self) -> &PeerLock {
        &self.peer
    }

    /// Where frames go (None before the autopilot was heard on `udpin:`).
    pub fn destination(&self) -> Option<SocketAddr> {
        self.peer.destination()
    }

    /// One datagram from `from` at `t_s`. Before the lock any sender is read; the sender of
    /// the autopilot's first HEARTBEAT becomes the only address read and answered.
    pub fn receive_datagram(&mut self, bytes: &[u8], from: SocketAddr, t_s: f64) {
        if !self.peer.admits(from) {
            return;
        }
        let msgs = codec::decode_datagram(bytes);
        if msgs.is_empty() {
            self.garbage_datagrams += 1;
        }
        self.receive_messages(&msgs, t_s);
        if let Some(t) = self.offboard.target() {
            let from_autopilot = msgs.iter().any(|(h, m)| {
                matches!(m, MavMessage::HEARTBEAT(_))
                    && h.system_id == u32::from(t.system_id)
                    && h.component_id == t.component_id
            });
            if from_autopilot {
                self.peer.lock(from);
            }
        }
    }

    /// Decoded messages (a serial line's, or a datagram's) at `t_s`.
    pub fn receive_messages(&mut self, msgs: &[(MavHeader, MavMessage)], t_s: f64) {
        for (h, m) in msgs {
            self.offboard.handle(h, m, t_s);
        }
    }

    /// A LiDAR revolution arrived at `t_s`.
    pub fn note_scan(&mut self, t_s: f64) {
        self.offboard.note_scan(t_s);
    }

    /// The vehicle state when telemetry is fresh.
    pub fn state(&mut self, t_s: f64) -> Option<State> {
        self.offboard.vehicle_state(t_s)
    }

    /// Takes a finished cycle: its plan is offered to the link (flown only when it starts in
    /// the current OFFBOARD session), and the cycle's setpoint becomes the plan's at t + lead,
    /// or else the setpoint the link is sending. Returns whether the plan was taken.
    pub fn take_cycle(&mut self, c: &mut Cycle) -> bool {
        let flyable =
            matches!(&c.output, Ok(o) if !matches!(o.status, PlanStatus::Fallback { .. }));
        self.offboard.note_planner(flyable);
        self.offboard
            .offer_segments(&c.segments, [c.state[ix::PN], c.state[ix::PE]]);
        let taken = match &c.output {
            Ok(o) if flyable => self.offboard.offer_plan(&o.plan),
            _ => false,
        };
        let flown = if taken {
            self.offboard.plan_setpoint(c.t_s)
        } else {
            None
        };
        c.setpoint = flown.or(self.offboard.last_sent()).unwrap_or(c.setpoint);
        taken
    }

    /// The frames to send at `t_s` (one message per frame).
    pub fn outgoing(&mut self, t_s: f64) -> Vec<Vec<u8>> {
        let msgs = self.offboard.poll(t_s);
        self.frame_all(&msgs)
    }

    fn frame_all(&mut self, msgs: &[MavMessage]) -> Vec<Vec<u8>> {
        self.setpoints_sent += msgs
            .iter()
            .filter(|m| matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)))
            .count() as u64;
        msgs.iter().map(|m| self.framer.frame(m)).collect()
    }

    /// The frames to send on shutdown at `t_s` (a hold mode, only while in OFFBOARD).
    pub fn release(&mut self, t_s: f64) -> Vec<Vec<u8>> {
        let msgs = self.offboard.release(t_s);
        self.frame_all(&msgs)
    }
}

/// Both stages on one thread (the in-process `sitl`).
pub struct Companion {
    /// Scan → segments → plan.
    pub plan: PlanStage,
    /// Telemetry in, setpoints and commands out.
    pub link: LinkStage,
}

impl Companion {
    /// `planner_cfg` may differ from `cfg` in its time budget; without `waypoints` the vehicle
    /// holds where it is first seen.
    pub fn new(
        cfg: &Config,
        planner_cfg: &Config,
        waypoints: Option<Vec<[f64; 3]>>,
        peer: PeerLock,
    ) -> Self {
        Self {
            plan: PlanStage::new(cfg, planner_cfg, waypoints),
            link: LinkStage::new(cfg, peer),
        }
    }

    /// One planner cycle on `scan`, which arrived at `t_s`; None without a fresh state.
    pub fn plan_cycle(&mut self, scan: &Scan, t_s: f64, clock: &dyn Clock) -> Option<Cycle> {
        self.link.note_scan(t_s);
        let x = self.link.state(t_s)?;
        let mut c = self.plan.cycle(x, scan, t_s, clock);
        self.link.take_cycle(&mut c);
        Some(c)
    }
}
