//! What the daemon tells its operator: one line per link event, a status line about once a
//! second, and the run's totals.

use super::companion::LinkStage;
use crate::lidar::serial::LidarCounts;
use crate::link::codec::PX4_MAIN_MODE_OFFBOARD;
use crate::link::LinkEvent;
use crate::live::LinkStatus;
use crate::model::ix;
use crate::pipeline::Cycle;
use crate::record::status_name;

/// One line for a link event.
pub fn describe(e: &LinkEvent) -> String {
    match e {
        LinkEvent::AutopilotFound {
            system_id,
            component_id,
        } => format!("autopilot found: system {system_id}, component {component_id}"),
        LinkEvent::Following => {
            "streaming setpoints that follow the vehicle (engage OFFBOARD to fly plans)".into()
        }
        LinkEvent::TelemetryLost => "no fresh position and attitude: streaming stopped".into(),
        LinkEvent::OffboardRequested { attempt } => format!("OFFBOARD requested (try {attempt})"),
        LinkEvent::ArmRequested { attempt } => format!("arming (try {attempt})"),
        LinkEvent::CommandAck { command, result } => format!("COMMAND_ACK {command:?}: {result:?}"),
        LinkEvent::CommandGaveUp { command, attempts } => format!(
            "{command:?} not confirmed after {attempts} tries: not asking again (engage by hand)"
        ),
        LinkEvent::OffboardConfirmed => "OFFBOARD confirmed by HEARTBEAT".into(),
        LinkEvent::Engaged => "OFFBOARD and armed: flying plans from the measured state".into(),
        LinkEvent::TakingOff => "on the ground: taking off to link.takeoff_altitude_m first".into(),
        LinkEvent::Airborne => "at the take-off altitude: flying plans from here".into(),
        LinkEvent::Holding(r) => format!(
            "HOLD ({}): old plan stopped, braking to a hold at the current heading",
            r.describe()
        ),
        LinkEvent::Resumed => "inputs fresh again: planning from where the vehicle is".into(),
        LinkEvent::TakenOver { main_mode, armed } => format!(
            "the pilot or a failsafe has control (main mode {main_mode}{}): following the \
             vehicle, never asking for OFFBOARD again",
            if *armed { ", armed" } else { ", disarmed" }
        ),
        LinkEvent::AutopilotLost => "autopilot HEARTBEAT lost".into(),
        LinkEvent::AutopilotBack => "autopilot HEARTBEAT back".into(),
        LinkEvent::StatusText(t) => format!("autopilot says: {t}"),
    }
}

/// The status line's inputs beyond the link stage.
#[derive(Debug, Clone, Default)]
pub struct Extra {
    /// Setpoints sent over the last status period, per second.
    pub setpoint_rate_hz: f64,
    /// Planner cycles so far.
    pub cycles: u64,
    /// Solve time of the last cycle, ms.
    pub last_solve_ms: Option<f64>,
    /// The planner's status of the last cycle (`Converged`, `rejected: …`).
    pub last_plan_status: Option<String>,
    /// The LiDAR session's counts (a live device only).
    pub lidar: Option<LidarCounts>,
    /// Cycles the live view did not publish (its publisher was behind).
    pub live_dropped: u64,
}

impl Extra {
    /// Counts a finished cycle and keeps its solve time and the planner's status.
    pub fn note_cycle(&mut self, c: &Cycle) {
        self.cycles += 1;
        match &c.output {
            Ok(o) => {
                self.last_solve_ms = Some(o.timings.total_ms);
                self.last_plan_status = Some(status_name(&o.status));
            }
            Err(e) => self.last_plan_status = Some(format!("rejected: {e}")),
        }
    }
}

/// The link's status at `t_s`, as the live view publishes it; `source` names the command.
pub fn link_status(link: &mut LinkStage, t_s: f64, x: &Extra, source: &str) -> LinkStatus {
    let pose = link.state(t_s);
    let ob = link.offboard();
    let mode = ob.autopilot_mode();
    LinkStatus {
        t_s,
        source: source.into(),
        phase: format!("{:?}", ob.phase()),
        autopilot_mode: mode.map(|m| {
            if m.main_mode == PX4_MAIN_MODE_OFFBOARD {
                "OFFBOARD".to_string()
            } else {
                format!("main mode {}", m.main_mode)
            }
        }),
        armed: mode.map(|m| m.armed),
        landed: ob.landed(),
        heartbeat_age_s: ob.heartbeat_age_s(t_s),
        telemetry_age_s: ob.telemetry_age_s(t_s),
        scan_age_s: ob.scan_age_s(t_s),
        position_ned_m: pose.map(|s| [s[ix::PN], s[ix::PE], s[ix::PD]]),
        joint_rad: pose.map(|s| s[ix::ALPHA]),
        setpoint_rate_hz: Some(x.setpoint_rate_hz),
        cycles: x.cycles,
        last_solve_ms: x.last_solve_ms,
        plan_status: x.last_plan_status.clone(),
        peer: link.destination().map(|p| p.to_string()),
        foreign_datagrams: link.peer().foreign_datagrams,
        foreign_messages: ob.foreign_messages,
        garbage_datagrams: link.garbage_datagrams,
        live_dropped: x.live_dropped,
    }
}

/// The ~1 Hz status line at `t_s`.
pub fn status_line(link: &mut LinkStage, t_s: f64, x: &Extra) -> String {
    let s = link_status(link, t_s, x, "run");
    let age = |a: Option<f64>| a.map_or("-".to_string(), |a| format!("{a:.2} s"));
    let mode = s.autopilot_mode.as_deref().unwrap_or("no autopilot");
    let landed = match s.landed {
        Some(true) => " landed",
        Some(false) => " in air",
        None => "",
    };
    let pose = match (s.position_ned_m, s.joint_rad) {
        (Some(p), Some(a)) => format!(
            "north {:6.2} east {:6.2} alt {:4.2} joint {a:4.2} rad",
            p[0], p[1], -p[2]
        ),
        _ => "no fresh state".to_string(),
    };
    let lidar = x.lidar.map_or(String::new(), |c| {
        format!(
            "  lidar {} ok / {} rejected / {} sessions",
            c.revolutions, c.rejected, c.sessions
        )
    });
    format!(
        "t {t_s:6.1} s  {}  {mode}{}{landed}  heartbeat {}  telemetry {}  scan {}  \
         {pose}  setpoints {:4.1} Hz  cycles {}  solve {}  peer {}  ignored: {} datagrams \
         from other addresses, {} messages from other systems, {} without \
         MAVLink{lidar}",
        s.phase,
        if s.armed == Some(true) { " armed" } else { "" },
        age(s.heartbeat_age_s),
        age(s.telemetry_age_s),
        age(s.scan_age_s),
        x.setpoint_rate_hz,
        s.cycles,
        s.last_solve_ms
            .map_or("-".to_string(), |m| format!("{m:.1} ms")),
        s.peer.as_deref().unwrap_or("-"),
        s.foreign_datagrams,
        s.foreign_messages,
        s.garbage_datagrams,
    )
}

/// The run's totals.
#[derive(Debug, Clone, Default)]
pub struct Totals {
    /// Wall-clock length of the run, s.
    pub duration_s: f64,
    /// Planner cycles.
    pub cycles: u64,
    /// SET_POSITION_TARGET_LOCAL_NED messages sent.
    pub setpoints_sent: u64,
    /// Solve time of every cycle, ms.
    pub solve_ms: Vec<f64>,
    /// From a revolution's arrival to the first setpoint sent from the plan made on it, ms.
    pub scan_to_setpoint_ms: Vec<f64>,
    /// Datagrams that held no MAVLink message.
    pub garbage_datagrams: u64,
    /// Datagrams from another address than the autopilot's.
    pub foreign_datagrams: u64,
    /// MAVLink messages from other systems or components than the autopilot.
    pub foreign_messages: u64,
    /// Cycles the recorder could not keep up with (dropped, not written).
    pub record_dropped: u64,
    /// Cycles the live view did not publish (its publisher was behind).
    pub live_dropped: u64,
    /// The link's phase at the end.
    pub final_phase: String,
    /// Why the run stopped early: a task failed (the exit is then non-zero).
    pub fault: Option<String>,
}
