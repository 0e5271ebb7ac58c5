//! A scripted PX4 for the offboard state machine on a fake clock: it sends HEARTBEAT (2 Hz),
//! LOCAL_POSITION_NED and ATTITUDE (33 Hz), EXTENDED_SYS_STATE (2 Hz) as its fields say,
//! delivers a LiDAR revolution every 0.1 s while `scans` is on, and keeps what the link sent.
#![allow(dead_code)] // each test binary uses a different part

use mavlink::dialects::common::{
    MavCmd, MavLandedState, MavMessage, MavVtolState, EXTENDED_SYS_STATE_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use morphoplan::config::Config;
use morphoplan::link::codec::{self, MavHeader};
use morphoplan::link::{Offboard, Phase};
use morphoplan::model::{hover_state, ix};
use morphoplan::mpc::Plan;

pub const DT: f64 = 0.01;

pub struct Script {
    pub main_mode: u8,
    pub armed: bool,
    pub landed: bool,
    pub heartbeat: bool,
    pub telemetry: bool,
    pub attitude: bool,
    pub scans: bool,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    /// The autopilot's yaw (its frame: ψ + α/2), rad.
    pub yaw_ap: f64,
    pub sent: Vec<(f64, MavMessage)>,
    pub t: f64,
}

pub fn ap_header() -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    }
}

impl Script {
    /// A vehicle in POSCTL, disarmed, landed, sending everything.
    pub fn new() -> Self {
        Self {
            main_mode: codec::PX4_MAIN_MODE_POSCTL,
            armed: false,
            landed: true,
            heartbeat: true,
            telemetry: true,
            attitude: true,
            scans: true,
            position: [1.0, 2.0, -1.5],
            velocity: [0.0; 3],
            yaw_ap: 0.2,
            sent: Vec::new(),
            t: 0.0,
        }
    }

    /// The pilot flying in POSCTL, armed, in the air.
    pub fn flying() -> Self {
        Self {
            armed: true,
            landed: false,
            ..Self::new()
        }
    }

    fn feed(&mut self, link: &mut Offboard, k: i64) {
        let t = self.t;
        if self.heartbeat && k % 50 == 0 {
            let hb =
                codec::autopilot_heartbeat(codec::px4_custom_mode(self.main_mode, 0), self.armed);
            link.handle(&ap_header(), &hb, t);
            let landed_state = if self.landed {
                MavLandedState::MAV_LANDED_STATE_ON_GROUND
            } else {
                MavLandedState::MAV_LANDED_STATE_IN_AIR
            };
            let es = MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
                landed_state,
            });
            link.handle(&ap_header(), &es, t);
        }
        if self.telemetry && k % 3 == 0 {
            let lp = codec::local_position(0, self.position, self.velocity);
            link.handle(&ap_header(), &lp, t);
            if self.attitude {
                let at = codec::attitude(0, [0.0, 0.0, self.yaw_ap], [0.0; 3]);
                link.handle(&ap_header(), &at, t);
            }
        }
        if self.scans && k % 10 == 0 {
            link.note_scan(t);
        }
    }

    /// Runs the link for `secs` on the fake clock.
    pub fn run(&mut self, link: &mut Offboard, secs: f64) {
        let steps = (secs / DT).round() as usize;
        for _ in 0..steps {
            let k = (self.t / DT).round() as i64;
            self.feed(link, k);
            for m in link.poll(self.t) {
                self.sent.push((self.t, m));
            }
            self.t = ((k + 1) as f64) * DT;
        }
    }

    /// Runs until `pred` holds of the link, at most `secs`; the time it took.
    pub fn run_until(
        &mut self,
        link: &mut Offboard,
        secs: f64,
        pred: impl Fn(&Offboard) -> bool,
    ) -> Option<f64> {
        let t0 = self.t;
        while self.t - t0 < secs {
            self.run(link, DT);
            if pred(link) {
                return Some(self.t - t0);
            }
        }
        None
    }

    pub fn times(&self, pred: impl Fn(&MavMessage) -> bool) -> Vec<f64> {
        self.sent
            .iter()
            .filter(|(_, m)| pred(m))
            .map(|(t, _)| *t)
            .collect()
    }

    pub fn setpoints_since(&self, t0: f64) -> Vec<(f64, SET_POSITION_TARGET_LOCAL_NED_DATA)> {
        self.sent
            .iter()
            .filter(|(t, _)| *t >= t0)
            .filter_map(|(t, m)| match m {
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) => Some((*t, p.clone())),
                _ => None,
            })
            .collect()
    }

    pub fn last_setpoint(&self) -> SET_POSITION_TARGET_LOCAL_NED_DATA {
        self.setpoints_since(0.0).pop().expect("a setpoint").1
    }

    pub fn count(&self, pred: impl Fn(&MavMessage) -> bool) -> usize {
        self.sent.iter().filter(|(_, m)| pred(m)).count()
    }
}

pub fn is_cmd(m: &MavMessage, cmd: MavCmd) -> bool {
    matches!(m, MavMessage::COMMAND_LONG(c) if c.command == cmd)
}

pub fn is_mode_request(m: &MavMessage) -> bool {
    is_cmd(m, MavCmd::MAV_CMD_DO_SET_MODE)
}

pub fn is_arm(m: &MavMessage) -> bool {
    is_cmd(m, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM)
}

pub fn statustexts(s: &Script) -> Vec<String> {
    s.sent
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("?").to_string()),
            _ => None,
        })
        .collect()
}

/// A config with the given autonomy.
pub fn cfg(request_offboard: bool, arm: bool) -> Config {
    let mut c = Config::default();
    c.link.request_offboard = request_offboard;
    c.link.arm = arm;
    c
}

/// A straight plan from `from` (NED) at 1 m/s north, starting at `t0`.
pub fn plan_from(t0: f64, from: [f64; 3]) -> Plan {
    let x = (0..=25)
        .map(|k| {
            let mut x = hover_state([from[0] + 0.1 * k as f64, from[1], from[2]], 0.0);
            x[ix::VN] = 1.0;
            x
        })
        .collect();
    Plan {
        t_s: (0..=25).map(|k| t0 + 0.1 * k as f64).collect(),
        x,
        u: vec![[0.0; 5]; 25],
        feedforward_ned_mps2: [0.0; 3],
    }
}

/// Armed in OFFBOARD on the ground: the link climbs straight up first; the scripted vehicle
/// follows, and the link reaches Active.
pub fn take_off(link: &mut Offboard, s: &mut Script) {
    s.run_until(link, 2.0, |l| l.phase() == Phase::TakingOff)
        .expect("never TakingOff");
    let sp = s.last_setpoint();
    assert!(
        (f64::from(sp.z) - (s.position[2] - 1.0)).abs() < 1e-5,
        "climbs 1 m: {sp:?}"
    );
    assert!((f64::from(sp.x), f64::from(sp.y)) == (s.position[0], s.position[1]));
    s.position[2] -= 1.0;
    s.landed = false;
    s.run_until(link, 2.0, |l| l.phase() == Phase::Active)
        .expect("never Active after the take-off");
}

/// Drives a pilot-engaged session: the pilot arms and flies in POSCTL, engages OFFBOARD.
pub fn engaged(link: &mut Offboard, s: &mut Script) {
    s.run(link, 1.0);
    s.main_mode = codec::PX4_MAIN_MODE_OFFBOARD;
    s.run_until(link, 2.0, |l| l.phase() == Phase::Active)
        .expect("never Active");
}
