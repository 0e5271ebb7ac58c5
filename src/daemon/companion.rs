//! The companion's one cycle, shared by `run` (wall clock) and `sitl` (simulated time):
//! datagrams in → offboard state machine; at 10 Hz scan → `SegmentExtractor::extract` →
//! `Planner::step` (as [`crate::sim::runner`] does); every poll the latest plan sampled at
//! t + `link.setpoint_lead_s` → offboard → MAVLink frames out. No socket and no clock here.

use crate::config::Config;
use crate::link::codec::{self, Framer};
use crate::link::{setpoint, Offboard};
use crate::model::State;
use crate::mpc::{Clock, Plan};
use crate::perception::Scan;
use crate::pipeline::{Cycle, PlanStage};

/// The link side: offboard state machine, framing, the latest plan sampled at t + lead.
pub struct LinkStage {
    offboard: Offboard,
    framer: Framer,
    plan: Option<Plan>,
    lead_s: f64,
    /// Datagrams that held no MAVLink message.
    pub garbage_datagrams: usize,
    /// SET_POSITION_TARGET_LOCAL_NED messages sent.
    pub setpoints_sent: usize,
}

impl LinkStage {
    pub fn new(cfg: &Config) -> Self {
        let system_id = u8::try_from(cfg.link.system_id).unwrap_or(1);
        Self {
            offboard: Offboard::new(cfg),
            framer: Framer::new(system_id, codec::COMPANION_COMPONENT_ID),
            plan: None,
            lead_s: cfg.link.setpoint_lead_s,
            garbage_datagrams: 0,
            setpoints_sent: 0,
        }
    }

    pub fn offboard(&self) -> &Offboard {
        &self.offboard
    }

    pub fn offboard_mut(&mut self) -> &mut Offboard {
        &mut self.offboard
    }

    /// One received datagram at `t_s`.
    pub fn receive(&mut self, bytes: &[u8], t_s: f64) {
        let msgs = codec::decode_datagram(bytes);
        if msgs.is_empty() {
            self.garbage_datagrams += 1;
        }
        for (h, m) in &msgs {
            self.offboard.handle(h, m, t_s);
        }
    }

    /// The vehicle state when telemetry is fresh.
    pub fn state(&mut self, t_s: f64) -> Option<State> {
        self.offboard.vehicle_state(t_s)
    }

    /// Takes a finished cycle: its plan becomes the latest (when the planner accepted the
    /// input), and the cycle's setpoint is filled in.
    pub fn take_cycle(&mut self, c: &mut Cycle) {
        if let Ok(o) = &c.output {
            self.plan = Some(o.plan.clone());
        }
        c.setpoint = match &self.plan {
            Some(p) => setpoint::sample(p, c.t_s + self.lead_s),
            None => self.offboard.last_sent().unwrap_or_default(),
        };
    }

    /// The frames to send at `t_s` (one message per datagram).
    pub fn outgoing(&mut self, t_s: f64) -> Vec<Vec<u8>> {
        if let Some(p) = &self.plan {
            self.offboard
                .set_setpoint(setpoint::sample(p, t_s + self.lead_s));
        }
        let msgs = self.offboard.poll(t_s);
        self.setpoints_sent += msgs
            .iter()
            .filter(|m| matches!(m, codec::MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)))
            .count();
        msgs.iter().map(|m| self.framer.frame(m)).collect()
    }

    /// The frames to send on shutdown (ask the autopilot to hold).
    pub fn release(&mut self) -> Vec<Vec<u8>> {
        let msgs = self.offboard.release();
        msgs.iter().map(|m| self.framer.frame(m)).collect()
    }
}

/// Both stages on one thread (`sitl`).
pub struct Companion {
    pub plan: PlanStage,
    pub link: LinkStage,
}

impl Companion {
    pub fn new(cfg: &Config, planner_cfg: &Config, waypoints: Option<Vec<[f64; 3]>>) -> Self {
        Self {
            plan: PlanStage::new(cfg, planner_cfg, waypoints),
            link: LinkStage::new(cfg),
        }
    }

    /// One planner cycle on `scan` at `t_s`; None without a fresh vehicle state.
    pub fn plan_cycle(&mut self, scan: &Scan, t_s: f64, clock: &dyn Clock) -> Option<Cycle> {
        let x = self.link.state(t_s)?;
        let mut c = self.plan.cycle(x, scan, t_s, clock);
        self.link.take_cycle(&mut c);
        Some(c)
    }
}
