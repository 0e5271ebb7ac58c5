//! The closed loop, through the daemon's own planning stage ([`PlanStage`]): at 10 Hz a
//! ray-cast scan → segment extraction → `Planner::step` → setpoint shaping; between cycles the
//! follower and the plant at their rates. Simulated time; the planner sees only its LiDAR,
//! never the scenario geometry. Pure: the wall clock for solve times is passed in, and
//! progress, pacing and recording happen in the caller's observer.

use super::follower::Follower;
use super::lidar::LidarSim;
use super::metrics::{
    self, check_expect, footprint_clearance, footprint_clearance_m, Clearance, Contact, Metrics,
    PlannerStats,
};
use super::plant::Plant;
use super::rng::Rng;
use super::world::World;
use crate::config::Config;
use crate::link::setpoint::{self, Setpoint};
use crate::link::{Brake, SetpointGuard};
use crate::model::footprint::Footprint;
use crate::model::{ix, State, VehicleParams};
use crate::mpc::clearance::ClearanceParams;
use crate::mpc::{Clock, PlanStatus};
use crate::pipeline::{Cycle, PlanStage};

pub use crate::pipeline::PLANNER_RATE_HZ;

/// The flown trajectory, for pictures.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Horizontal positions at 20 Hz.
    pub path_ne_m: Vec<[f64; 2]>,
    /// Footprints every 0.25 s with their joint angle.
    pub footprints: Vec<(Footprint, f64)>,
}

/// A finished run.
pub struct SimResult {
    /// What the flight achieved.
    pub metrics: Metrics,
    /// What it looked like, for the figure.
    pub trace: Trace,
}

/// A horizontal gust: an Ornstein–Uhlenbeck acceleration per axis with the configured
/// standard deviation and correlation time.
struct Gust {
    a: [f64; 2],
    std: f64,
    tau: f64,
}

impl Gust {
    fn step(&mut self, rng: &mut Rng, dt: f64) -> [f64; 2] {
        if self.std > 0.0 {
            let k = (-dt / self.tau).exp();
            let s = self.std * (1.0 - k * k).sqrt();
            self.a = [
                k * self.a[0] + s * rng.normal(),
                k * self.a[1] + s * rng.normal(),
            ];
        }
        self.a
    }
}

/// Planner, deviation and plant-step statistics of a run (shared with the SITL loop).
pub(crate) struct Stats<'w> {
    world: &'w World,
    prm: VehicleParams,
    solve_ms: Vec<f64>,
    iterations: usize,
    qp_iterations: u64,
    qp_iterations_max: u32,
    failures: usize,
    misses: usize,
    dev_sum: f64,
    dev_max: f64,
    dev_n: usize,
    min_clear: f64,
    min_planned: Option<f64>,
    /// The planner's clearance rows, to measure its plans against what it had seen.
    seen: crate::mpc::clearance::Clearance,
    min_planned_seen: Option<f64>,
    contact: Option<Contact>,
    in_contact: bool,
    max_alpha: f64,
    reached: Option<f64>,
    /// Time the setpoint guard changed the setpoint, s.
    pub(crate) guard_s: f64,
}

impl<'w> Stats<'w> {
    pub(crate) fn new(world: &'w World, cfg: &Config) -> Self {
        let prm = VehicleParams::from(&cfg.vehicle);
        let seen = crate::mpc::clearance::Clearance::new(
            ClearanceParams::new(&cfg.mpc, cfg.safety.clearance_margin_m),
            &prm,
        );
        Self {
            world,
            prm,
            solve_ms: Vec::new(),
            iterations: 0,
            qp_iterations: 0,
            qp_iterations_max: 0,
            failures: 0,
            guard_s: 0.0,
            misses: 0,
            dev_sum: 0.0,
            dev_max: 0.0,
            dev_n: 0,
            min_clear: f64::INFINITY,
            min_planned: None,
            seen,
            min_planned_seen: None,
            contact: None,
            in_contact: false,
            max_alpha: 0.0,
            reached: None,
        }
    }

    /// One plant step of the vehicle at `x`: footprint clearance, first contact and joint
    /// angle; true (and the time kept) once it is within the goal's tolerance.
    pub(crate) fn plant_step(&mut self, x: &State, t_s: f64) -> bool {
        let c = footprint_clearance(self.world, &self.prm, x);
        self.min_clear = self.min_clear.min(c.min_m);
        self.track_contact(&c, x, t_s);
        self.max_alpha = self.max_alpha.max(x[ix::ALPHA]);
        let goal = self.world.goal.position_m;
        let at_goal = (x[0] - goal[0]).hypot(x[1] - goal[1]) < self.world.goal.tolerance_m;
        if at_goal {
            self.reached = Some(t_s);
        }
        at_goal
    }

    /// Keeps the first contact, and its deepest penetration until the footprint is clear.
    fn track_contact(&mut self, c: &Clearance, x: &State, t_s: f64) {
        let touching = c.min_m <= 0.0;
        match (&mut self.contact, c.nearest) {
            (None, Some((obstacle, part))) if touching => {
                self.contact = Some(Contact {
                    t_s,
                    p_ne_m: [x[ix::PN], x[ix::PE]],
                    yaw_rad: x[ix::YAW],
                    joint_rad: x[ix::ALPHA],
                    obstacle,
                    part: part.to_string(),
                    depth_m: -c.min_m,
                });
                self.in_contact = true;
            }
            (Some(first), _) if touching && self.in_contact => {
                first.depth_m = first.depth_m.max(-c.min_m);
            }
            _ => self.in_contact &= touching,
        }
    }

    /// One planner cycle, with the vehicle truly at `p` (north, east) and the reference
    /// `wps`: solve statistics, deviation, and the clearance of the plan handed out, against
    /// the true world and against the segments the cycle planned with.
    pub(crate) fn record_cycle(&mut self, c: &Cycle, p: [f64; 2], wps: &[[f64; 3]]) {
        match &c.output {
            Ok(o) => {
                self.solve_ms.push(o.timings.total_ms);
                self.iterations += o.iterations;
                self.qp_iterations += u64::from(o.qp_iterations);
                self.qp_iterations_max = self.qp_iterations_max.max(o.qp_iterations);
                if !o.status.is_success() {
                    self.failures += 1;
                }
                if o.timings.total_ms > 1000.0 / PLANNER_RATE_HZ {
                    self.misses += 1;
                }
                self.plan_clearance(&o.plan.x);
                // A failed cycle that flies the previous plan again made no plan: that one was
                // measured when it was made, and the planner checks the part of it still to
                // be flown against the new segments (`Planner::fail`); its tail, made before
                // they were seen, is replaced before it could be flown.
                if !matches!(o.status, PlanStatus::QpFailed { .. }) {
                    self.seen_clearance(c, &o.plan.x);
                }
            }
            Err(_) => self.failures += 1,
        }
        let d = metrics::distance_to_polyline_m(p, wps);
        self.dev_sum += d;
        self.dev_max = self.dev_max.max(d);
        self.dev_n += 1;
    }

    /// The footprint clearance of nodes 1 … N of a plan against the true world (node 0 is
    /// the measured state, which the plant account already covers).
    fn plan_clearance(&mut self, x: &[State]) {
        for xk in x.iter().skip(1) {
            let c = footprint_clearance_m(self.world, &self.prm, xk);
            if c.is_finite() {
                self.min_planned = Some(self.min_planned.map_or(c, |m| m.min(c)));
            }
        }
    }

    /// The prop-disc clearance of nodes 1 … N of a plan made this cycle against the segments
    /// it was made with, their slabs placed as the planner places them (seen from the cycle's
    /// state). A plan below zero here runs into what the planner knew; one below zero only
    /// against the true world runs into what its LiDAR had not seen (yet).
    fn seen_clearance(&mut self, c: &Cycle, x: &[State]) {
        let at = [c.state[ix::PN], c.state[ix::PE]];
        self.seen.set_segments(&c.segments, at);
        let m = self.seen.plan_clearance_m(x);
        if m.is_finite() {
            self.min_planned_seen = Some(self.min_planned_seen.map_or(m, |s| s.min(m)));
        }
    }
}

/// The planner's config in the simulator: without a wall-clock budget unless
/// `sim.wall_clock_budget` (the iteration cap alone then stops the SQP, so runs reproduce).
pub fn planner_config(cfg: &Config) -> Config {
    let mut planner_cfg = cfg.clone();
    if !cfg.sim.wall_clock_budget {
        planner_cfg.mpc.time_budget_ms = f64::INFINITY;
    }
    planner_cfg
}

/// Runs `world` under `cfg` until the goal is reached or `duration_s` runs out.
pub fn run(
    world: &World,
    cfg: &Config,
    clock: &dyn Clock,
    observer: &mut dyn FnMut(&Cycle),
) -> SimResult {
    let prm = VehicleParams::from(&cfg.vehicle);
    let x0 = world.start_state();
    let mut plant = Plant::new(&prm, &cfg.sim, x0);
    let mut follower = Follower::new(&prm, &cfg.sim);
    let planner_cfg = planner_config(cfg);
    let mut stage = PlanStage::new(cfg, &planner_cfg, Some(world.reference.waypoints_m.clone()));
    let mut lidar = LidarSim::new(&cfg.lidar, &cfg.sim);
    let mut rng = Rng::new(cfg.sim.seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut gust = Gust {
        a: [0.0; 2],
        std: cfg.sim.gust_std_mps2,
        tau: cfg.sim.gust_time_constant_s,
    };
    let dt = 1.0 / cfg.sim.plant_rate_hz;
    let plan_every = (cfg.sim.plant_rate_hz / PLANNER_RATE_HZ).round() as usize;
    let fol_dt = 1.0 / cfg.sim.follower_rate_hz;
    let wps = &world.reference.waypoints_m;
    let lead = cfg.link.setpoint_lead_s;
    // The link's view of the seen segments: setpoints are shaped against them
    // (`link.setpoint_guard`), a hold brakes short of them.
    let mut guard = SetpointGuard::new(
        ClearanceParams::new(&cfg.mpc, cfg.safety.clearance_margin_m),
        &prm,
    );
    let shape = cfg.link.setpoint_guard;
    // The hold after a planner fallback or a rejected input, as the daemon's link flies it.
    let mut brake: Option<Brake> = None;
    let steps = (world.duration_s / dt).ceil() as usize;
    let mut st = Stats::new(world, cfg);
    let mut trace = Trace::default();
    let (mut plan, mut sp) = (
        None,
        Setpoint {
            p_ned_m: [x0[0], x0[1], x0[2]],
            yaw_rad: x0[ix::YAW],
            ..Default::default()
        },
    );
    let (mut u_cmd, mut next_fol) = ([prm.hover_thrust_n(); 4], 0.0);
    let mut cycle = None;
    for step in 0..=steps {
        let t = step as f64 * dt;
        let x = plant.x;
        if st.plant_step(&x, t) {
            break;
        }
        if step % plan_every == 0 {
            let scan = lidar.scan(
                world,
                [x[ix::PN], x[ix::PE], x[ix::PD]],
                [x[ix::ROLL], x[ix::PITCH], x[ix::YAW]],
                t,
            );
            // The daemon's own perception and planning stage.
            let c = stage.cycle(x, &scan, t, clock);
            st.record_cycle(&c, [x[0], x[1]], wps);
            guard.set_segments(&c.segments, [x[ix::PN], x[ix::PE]]);
            // Like the daemon's link (`Companion::take_cycle`): the planner's fallback (its
            // braking plan) or a rejected input is not flown; the link brakes to a hold along
            // its own trajectory, anchored where the first such cycle found the vehicle, until
            // a plan that is not a fallback comes.
            match &c.output {
                Ok(o) if !matches!(o.status, PlanStatus::Fallback { .. }) => {
                    plan = Some(o.plan.clone());
                    brake = None;
                }
                _ => {
                    plan = None;
                    brake = brake.or_else(|| {
                        Some(Brake::new(
                            &x,
                            t,
                            sp.joint_rad,
                            cfg.safety.brake_decel_mps2,
                            cfg.safety.brake_decel_max_mps2,
                            Some(&guard),
                        ))
                    });
                }
            }
            cycle = Some(c);
        }
        // The setpoint moves along the latest plan, or the hold's braking.
        if let Some(b) = &brake {
            sp = b.setpoint(t);
        } else if let Some(p) = &plan {
            sp = setpoint::sample(p, t + lead);
            if shape && guard.apply(&x, &mut sp) {
                st.guard_s += dt;
            }
        }
        if let Some(mut c) = cycle.take() {
            c.setpoint = sp;
            observer(&c);
        }
        if t + 1e-12 >= next_fol {
            // The follower gets what the link would send: no yaw rate unless it is sent.
            if !cfg.link.yaw_rate_feedforward {
                sp.yaw_rate_radps = 0.0;
            }
            u_cmd = follower.update(&x, &sp, fol_dt);
            next_fol += fol_dt;
        }
        if step % (cfg.sim.plant_rate_hz / 20.0).round().max(1.0) as usize == 0 {
            trace.path_ne_m.push([x[0], x[1]]);
        }
        if step % (cfg.sim.plant_rate_hz / 4.0).round().max(1.0) as usize == 0 {
            trace.footprints.push((
                Footprint::at(&prm, [x[0], x[1]], x[ix::YAW], x[ix::ALPHA]),
                x[ix::ALPHA],
            ));
        }
        let g = gust.step(&mut rng, dt);
        plant.step(u_cmd, sp.joint_rad, g, dt);
    }
    let x = plant.x;
    trace.path_ne_m.push([x[0], x[1]]);
    let metrics = summarize(world, cfg, &st);
    SimResult { metrics, trace }
}

pub(crate) fn summarize(world: &World, cfg: &Config, st: &Stats) -> Metrics {
    let (reached, min_clear, max_alpha) = (st.reached, st.min_clear, st.max_alpha);
    let collided = min_clear <= 0.0;
    let cycles = st.solve_ms.len();
    let per_cycle = |total: f64| {
        if cycles > 0 {
            total / cycles as f64
        } else {
            0.0
        }
    };
    let mut m = Metrics {
        scenario: world.name.clone(),
        crf: cfg.cost.crf,
        seed: cfg.sim.seed,
        reached_goal: reached.is_some(),
        collided,
        success: reached.is_some() && !collided,
        time_to_goal_s: reached,
        min_clearance_m: min_clear,
        first_contact: st.contact.clone(),
        min_planned_clearance_m: st.min_planned,
        min_planned_seen_clearance_m: st.min_planned_seen,
        mean_deviation_m: if st.dev_n > 0 {
            st.dev_sum / st.dev_n as f64
        } else {
            0.0
        },
        max_deviation_m: st.dev_max,
        max_joint_angle_rad: max_alpha,
        guard_active_s: st.guard_s,
        planner: PlannerStats {
            cycles,
            solve_ms_p50: metrics::percentile(&st.solve_ms, 50.0),
            solve_ms_p99: metrics::percentile(&st.solve_ms, 99.0),
            solve_ms_max: metrics::percentile(&st.solve_ms, 100.0),
            sqp_iterations_mean: per_cycle(st.iterations as f64),
            qp_iterations_mean: per_cycle(st.qp_iterations as f64),
            qp_iterations_max: st.qp_iterations_max,
            failures: st.failures,
            deadline_misses: st.misses,
        },
        expect_met: false,
        expect_failures: Vec::new(),
    };
    m.expect_failures = check_expect(&world.expect, &m);
    m.expect_met = m.expect_failures.is_empty();
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::footprint::half_width_m;
    use crate::model::hover_state;
    use crate::perception::Segment;

    /// A cycle planned from the origin with `segments`, whose plan is hovers at `nodes`
    /// (north, east); node 0 is the origin.
    fn cycle(segments: Vec<Segment>, nodes: &[[f64; 2]]) -> Cycle {
        let mut x = vec![hover_state([0.0, 0.0, -1.0], 0.0)];
        x.extend(nodes.iter().map(|p| hover_state([p[0], p[1], -1.0], 0.0)));
        Cycle {
            segments,
            ..crate::pipeline::converged_cycle(x)
        }
    }

    #[test]
    fn plans_are_measured_against_the_true_world_and_against_the_segments_seen_apart() {
        // GIVEN a true wall whose face is 0.3 m east of the path, and a cycle that saw only a
        // segment 0.5 m west of it, which the true world does not have
        let w = metrics::east_wall_world();
        let cfg = Config::default();
        let prm = VehicleParams::from(&cfg.vehicle);
        let half = half_width_m(&prm, 0.0);
        let west = Segment {
            start_m: [-2.0, -0.5],
            end_m: [2.0, -0.5],
            cluster: 0,
        };
        let mut st = Stats::new(&w, &cfg);
        let wps = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]];
        // WHEN a plan along the path is recorded
        st.record_cycle(
            &cycle(vec![west], &[[0.2, 0.0], [0.4, 0.0]]),
            [0.0, 0.0],
            &wps,
        );
        // THEN its clearance is 0.3 m less the half width from the true wall, and 0.5 m less
        // the half width from the seen segment
        let (t, s) = (st.min_planned.unwrap(), st.min_planned_seen.unwrap());
        assert!((t - (0.3 - half)).abs() < 1e-9, "true {t}");
        assert!((s - (0.5 - half)).abs() < 1e-9, "seen {s}");
        // WHEN a plan whose last node swerves 0.4 m west, its west props 0.1 m past the seen
        // face (inside the slab behind it), is recorded
        st.record_cycle(
            &cycle(vec![west], &[[0.2, 0.0], [0.4, -0.4]]),
            [0.0, 0.0],
            &wps,
        );
        // THEN the seen clearance goes below zero by the props' depth behind the face and their
        // radius, while the true one keeps the first plan's
        let s = st.min_planned_seen.unwrap();
        let props_out = half - prm.prop_radius_m;
        let depth = 0.4 + props_out - 0.5;
        assert!((s - (-depth - prm.prop_radius_m)).abs() < 1e-9, "seen {s}");
        assert!((st.min_planned.unwrap() - (0.3 - half)).abs() < 1e-9);
        // A cycle with no segment, one the planner rejected, and a failed one that flies the
        // previous plan again (made before the segment was seen) change neither.
        st.record_cycle(&cycle(Vec::new(), &[[0.0, -2.0]]), [0.0, 0.0], &wps);
        let mut replayed = cycle(vec![west], &[[0.0, -0.45]]);
        if let Ok(o) = &mut replayed.output {
            o.status = PlanStatus::QpFailed {
                error: "MaxIterations".into(),
            };
        }
        st.record_cycle(&replayed, [0.0, 0.0], &wps);
        let mut rejected = cycle(vec![west], &[[0.0, -0.45]]);
        rejected.output = Err(crate::mpc::PlannerError::NonFiniteTime(f64::NAN));
        st.record_cycle(&rejected, [0.0, 0.0], &wps);
        assert_eq!(st.min_planned_seen, Some(s));
        assert!(st.min_planned.unwrap() > 0.0);
    }
}
