//! The sections around the planner: `[lidar]`, `[link]`, `[sim]`, `[safety]`, `[log]`.
//! One line per key: doc, type, default, range (`keys.rs` reads the forms).

use serde::{Deserialize, Serialize};

section! {
    /// `[lidar]`: the 2D LiDAR and its mount (the authors' simulated sensor by default).
    pub struct LidarConfig in "lidar" {
        /// Beams per revolution.
        beams_per_turn: usize = 502, (8 <= x <= 20000);
        /// Revolutions per second, Hz.
        rate_hz: f64 = 10.0, (0 < x <= 100);
        /// Shortest valid range, m.
        range_min_m: f64 = 0.02, (x >= 0);
        /// Longest valid range, m; finite and above range_min_m.
        range_max_m: f64 = 12.0, (any);
        /// Sensor origin in the body frame (FRD: forward, right, down), m; the default is 0.13 m
        /// above the centre of mass.
        mount_offset_m: [f64; 3] = [0.0, 0.0, -0.13], (each -2 <= x <= 2);
        /// Sensor zero bearing relative to the body nose, clockwise seen from above, degrees.
        mount_yaw_deg: f64 = 0.0, (-360 <= x <= 360);
        /// Sensor mounted upside down (its clockwise is the body's counter-clockwise).
        flip: bool = false, (any);
        /// RPLIDAR measurement mode: `"standard"` (SCAN, 5-byte nodes), `"express"` (legacy
        /// capsules), `"dense"` (dense capsules) or `"auto"` (the device's typical mode where it
        /// reports one, else standard).
        scan_mode: ScanMode = ScanMode::Auto, (any);
        /// Serial line rate for `rplidar:` sources without an explicit `:baud`, bit/s (A1/A2:
        /// 115200, A3/S1: 256000, S2/S3: 1000000).
        baud: u32 = 115_200, (9600 <= x <= 4000000);

        // Revolution integrity: a live device's revolutions that fail these are rejected,
        // counted and logged, never planned on.
        /// Fewest measurements (returns or not) a revolution must hold.
        min_points_per_turn: usize = 100, (1 <= x <= 20000);
        /// Largest angular gap between consecutive measurements of a revolution, degrees: a hole
        /// in the scan reads as free space, and at 1.2 m, 10° is 0.21 m of wall. Also the largest
        /// step from one measurement to the next before a node is held as implausible until the
        /// next one confirms it.
        max_gap_deg: f64 = 10.0, (0 < x <= 360);
    }
    rules(s, c) {
        c.rule(
            s.range_max_m.is_finite() && s.range_max_m > s.range_min_m,
            "range_max_m",
            s.range_max_m,
            "must be finite and > lidar.range_min_m",
        );
    }
}

/// RPLIDAR measurement mode of `lidar.scan_mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScanMode {
    /// SCAN (0x20), 5-byte nodes (answer type 0x81).
    Standard,
    /// EXPRESS_SCAN legacy capsules (answer type 0x82).
    Express,
    /// EXPRESS_SCAN dense capsules (answer type 0x85).
    Dense,
    /// The device's typical scan mode (GET_LIDAR_CONF), standard when it cannot say.
    #[default]
    Auto,
}

section! {
    /// `[sim]`: the closed-loop simulator (docs/ARCHITECTURE.md §2).
    pub struct SimConfig in "sim" {
        /// Seed of every random draw in the simulator (noise, dropouts, gusts).
        seed: u64 = 1, (any);
        /// Standard deviation of the Gaussian LiDAR range noise, m.
        lidar_noise_std_m: f64 = 0.005, (0 <= x <= 0.5);
        /// Probability that a LiDAR return is dropped (reported as invalid).
        lidar_dropout_prob: f64 = 0.01, (0 <= x <= 1);
        /// Plant integration rate, Hz; a multiple of the planner rate, 10 Hz.
        plant_rate_hz: f64 = 500.0, (500 <= x <= 10000);
        /// Low-level follower rate, Hz (the paper's PID runs at 120).
        follower_rate_hz: f64 = 120.0, (10 <= x <= 1000);
        /// Follower position gains K_p (north, east, down), 1/s².
        follower_kp: [f64; 3] = [3.0, 3.0, 5.0], (each x > 0);
        /// Follower derivative times T_d (north, east, down), s.
        follower_td_s: [f64; 3] = [0.9, 0.9, 0.7], (each x > 0);
        /// Follower integral times T_i (north, east, down), s.
        follower_ti_s: [f64; 3] = [10.0, 10.0, 2.0], (each x > 0);
        /// Follower tilt limit, degrees.
        follower_tilt_max_deg: f64 = 30.0, (0 < x <= 60);
        /// Attitude loop natural frequency, rad/s.
        attitude_bandwidth_radps: f64 = 12.0, (x > 0);
        /// Time constant of the follower's hover-thrust estimator, s (PX4 runs one by default,
        /// `MPC_USE_HTE`): it learns the thrust that holds the vehicle up, so a heavier vehicle or
        /// weaker rotors do not leave a standing altitude error and a lag in every tilt. 0 turns
        /// it off.
        follower_hover_thrust_tau_s: f64 = 0.5, (0 <= x <= 10);
        /// Rotor thrust first-order lag, s.
        motor_time_constant_s: f64 = 0.02, (x >= 0);
        /// The hardware's joint stop, rad (the MPC allows π/2).
        servo_max_rad: f64 = 1.54, (0 < x <= pi/2);
        /// Plant mass / model mass.
        mass_scale: f64 = 1.0, (0.5 <= x <= 2);
        /// Plant inertia / model inertia.
        inertia_scale: f64 = 1.0, (0.5 <= x <= 2);
        /// Plant thrust / commanded thrust.
        thrust_scale: f64 = 1.0, (0.5 <= x <= 2);
        /// Standard deviation of the horizontal wind-gust acceleration, m/s².
        gust_std_mps2: f64 = 0.0, (0 <= x <= 5);
        /// Correlation time of the gusts, s.
        gust_time_constant_s: f64 = 1.0, (x > 0);
        /// Apply `mpc.time_budget_ms` on the wall clock inside the simulator. Off by default:
        /// the iteration cap alone stops the SQP, so a run is reproducible whatever the
        /// machine's load (solve times are still measured and reported).
        wall_clock_budget: bool = false, (any);
    }
    rules(s, c) {
        let cycles = s.plant_rate_hz / 10.0;
        c.rule(
            (cycles - cycles.round()).abs() < 1e-9,
            "plant_rate_hz",
            s.plant_rate_hz,
            "must be a multiple of the planner rate, 10 Hz",
        );
    }
}

section! {
    /// `[link]`: setpoints to the low-level follower (PX4 over MAVLink, or the simulator's), and
    /// the offboard link's timing (docs/ARCHITECTURE.md §5).
    pub struct LinkConfig in "link" {
        /// The setpoint streamed at time t is the plan at t + this lead, s. Each plan starts at
        /// the measured state, so its first tenth of a second is fixed by the current attitude;
        /// a setpoint without lead only continues the current motion and the follower never sees
        /// the change the plan intends before the next replan. Measured on open_field (mean
        /// deviation from the line): lead 0 → 2.9 m, 0.1 → 1.06, 0.2 → 0.32, 0.3 → 0.09, 0.4 →
        /// 0.03 m; 0.3 and 0.4 pass all six scenarios.
        setpoint_lead_s: f64 = 0.35, (0 <= x <= 1);
        /// Send the plan's yaw rate with each setpoint (`type_mask` 0), which PX4's attitude
        /// controller feeds forward; off, it is ignored (`type_mask` 2048). Measured in the
        /// simulator: 0.5 m/s² gusts on random forests 6 → 2 contacts in 36, but 3 cm range
        /// noise on the window and pillars 0 → 3 in 48 (the noisy plans' yaw jitter is fed
        /// forward too), so it is off.
        yaw_rate_feedforward: bool = false, (any);
        /// A setpoint never asks the vehicle to move deeper into the clearance margin of a seen
        /// segment it is already inside: the component towards it is removed from the
        /// position offset, velocity and acceleration sent (`link::guard`).
        setpoint_guard: bool = true, (any);
        /// SET_POSITION_TARGET_LOCAL_NED stream rate, Hz (fixed, from the latest plan).
        setpoint_rate_hz: f64 = 30.0, (20 <= x <= 50);
        /// Setpoints stream this long before OFFBOARD is requested (PX4 wants > 2 Hz for > 1 s),
        /// s.
        offboard_warmup_s: f64 = 1.5, (1 <= x <= 10);
        /// DO_SET_MODE and ARM are resent this often until the autopilot confirms, s.
        command_retry_s: f64 = 0.5, (0.1 <= x <= 5);
        /// No LOCAL_POSITION_NED for this long: the state is stale, new plans stop and the last
        /// position is held, s.
        telemetry_timeout_s: f64 = 0.5, (0.05 <= x <= 5);
        /// DO_SET_ACTUATOR (joint angle) rate, Hz.
        actuator_rate_hz: f64 = 10.0, (1 <= x <= 50);
        /// Our MAVLink system id (the vehicle's: PX4 SITL is 1); the component is 191
        /// (MAV_COMP_ID_ONBOARD_COMPUTER).
        system_id: u64 = 1, (1 <= x <= 255);

        // Autonomy is opt-in: by default the daemon never changes the autopilot's mode or arms.
        /// Request OFFBOARD after `offboard_warmup_s` of streaming (once per run: never again
        /// after the pilot or a failsafe left it). Without `arm`, only when the vehicle is armed
        /// and in the air. Off by default: the pilot engages OFFBOARD.
        request_offboard: bool = false, (any);
        /// Arm the vehicle once it is in OFFBOARD (also on the ground: it then takes off to the
        /// plan). Off by default: the daemon never arms.
        arm: bool = false, (any);
        /// No HEARTBEAT from the autopilot for this long: it is lost; hold and warn, s.
        heartbeat_timeout_s: f64 = 3.0, (1.5 <= x <= 30);
        /// DO_SET_MODE and ARM are each sent at most this many times, then the daemon reports
        /// that the autopilot refused and stops asking.
        command_retries: u64 = 5, (1 <= x <= 50);
        /// Engaged (OFFBOARD, armed) on the ground, the daemon first climbs this high where the
        /// vehicle stands, then flies plans, m.
        takeoff_altitude_m: f64 = 1.0, (0.3 <= x <= 10);
    }
}

section! {
    /// `[safety]`: fallbacks when planning fails.
    pub struct SafetyConfig in "safety" {
        /// After this many consecutive failed cycles the planner flies a braking/hold plan
        /// instead of the previous plan shifted.
        fallback_after_failures: usize = 3, (1 <= x <= 100);
        /// Deceleration of the planner's braking plan and of the link's braking to a hold
        /// (`link::brake`, fed forward to the autopilot), m/s².
        brake_decel_mps2: f64 = 1.0, (x > 0);
        /// Both brake harder, up to this, when braking at `brake_decel_mps2` would run into
        /// the clearance margin of a seen obstacle, m/s² (the follower's 30° tilt limit gives
        /// 5.7).
        brake_decel_max_mps2: f64 = 4.0, (x > 0);
        /// The braking plan assumes the acceleration the vehicle's tilt gives when braking
        /// starts fades out linearly over this long (the autopilot turning the vehicle), so it
        /// stops where the vehicle will, not short of it; 0: braking at once, s.
        brake_reaction_s: f64 = 0.3, (0 <= x <= 2);
        /// Distance each prop disc of a plan keeps from the seen obstacle segments beyond the
        /// prop radius (`mpc.clearance_constraints`), m. Under 0.5 m/s² gusts the flown
        /// footprint strays 2–3 cm from its plan: with 0.03 five of ten flights through
        /// narrow_window and cluttered_pillars touched (−0.006 m), with 0.05 none did.
        clearance_margin_m: f64 = 0.05, (0 <= x <= 0.5);

        /// The daemon's newest complete LiDAR revolution older than this: flying on it would be
        /// flying blind, so the old plan stops at once and the vehicle brakes to a hold, s.
        scan_timeout_s: f64 = 0.3, (0.05 <= x <= 5);
    }
    rules(s, c) {
        c.rule(
            s.brake_decel_max_mps2 >= s.brake_decel_mps2,
            "brake_decel_max_mps2",
            s.brake_decel_max_mps2,
            "must be >= safety.brake_decel_mps2",
        );
    }
}

section! {
    /// `[log]`: diagnostics.
    pub struct LogConfig in "log" {
        /// Log filter for `tracing` (`error`, `warn`, `info`, `debug`, `trace`, or a directive
        /// list like `morphoplan=debug`). `RUST_LOG` overrides it.
        level: String = "info", (not empty);
    }
}
