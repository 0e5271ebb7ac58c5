//! What the daemon tells its operator: one line per link event, a status line about once a
//! second, and the run's totals.

use super::companion::LinkStage;
use crate::lidar::serial::LidarCounts;
use crate::link::codec::PX4_MAIN_MODE_OFFBOARD;
use crate::link::LinkEvent;
use crate::model::ix;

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
#[derive(Debug, Clone, Copy, Default)]
pub struct Extra {
    /// Setpoints sent over the last status period, per second.
    pub setpoint_rate_hz: f64,
    /// Planner cycles so far.
    pub cycles: u64,
    /// Solve time of the last cycle, ms.
    pub last_solve_ms: Option<f64>,
    /// The LiDAR session's counts (a live device only).
    pub lidar: Option<LidarCounts>,
}

/// The ~1 Hz status line at `t_s`.
pub fn status_line(link: &mut LinkStage, t_s: f64, x: &Extra) -> String {
    let age = |a: Option<f64>| a.map_or("-".to_string(), |a| format!("{a:.2} s"));
    let ob = link.offboard();
    let mode = match ob.autopilot_mode() {
        Some(m) if m.main_mode == PX4_MAIN_MODE_OFFBOARD => "OFFBOARD".to_string(),
        Some(m) => format!("main mode {}", m.main_mode),
        None => "no autopilot".into(),
    };
    let armed = ob.autopilot_mode().is_some_and(|m| m.armed);
    let landed = match ob.landed() {
        Some(true) => " landed",
        Some(false) => " in air",
        None => "",
    };
    let (hb, tel, scan) = (
        age(ob.heartbeat_age_s(t_s)),
        age(ob.telemetry_age_s(t_s)),
        age(ob.scan_age_s(t_s)),
    );
    let (phase, foreign_msgs) = (format!("{:?}", ob.phase()), ob.foreign_messages);
    let pose = link.state(t_s).map_or("no fresh state".to_string(), |s| {
        format!(
            "north {:6.2} east {:6.2} alt {:4.2} joint {:4.2} rad",
            s[ix::PN],
            s[ix::PE],
            -s[ix::PD],
            s[ix::ALPHA]
        )
    });
    let lidar = x.lidar.map_or(String::new(), |c| {
        format!(
            "  lidar {} ok / {} rejected / {} sessions",
            c.revolutions, c.rejected, c.sessions
        )
    });
    format!(
        "t {t_s:6.1} s  {phase}  {mode}{}{landed}  heartbeat {hb}  telemetry {tel}  scan {scan}  \
         {pose}  setpoints {:4.1} Hz  cycles {}  solve {}  peer {}  ignored: {} datagrams \
         from other addresses, {foreign_msgs} messages from other systems, {} without \
         MAVLink{lidar}",
        if armed { " armed" } else { "" },
        x.setpoint_rate_hz,
        x.cycles,
        x.last_solve_ms
            .map_or("-".to_string(), |m| format!("{m:.1} ms")),
        link.destination()
            .map_or("-".to_string(), |p| p.to_string()),
        link.peer().foreign_datagrams,
        link.garbage_datagrams,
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
    /// The link's phase at the end.
    pub final_phase: String,
    /// Why the run stopped early: a task failed (the exit is then non-zero).
    pub fault: Option<String>,
}
