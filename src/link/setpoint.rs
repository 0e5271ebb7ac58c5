//! Setpoint shaping: the latest plan sampled at the follower's time (position, velocity,
//! acceleration feed-forward, yaw, joint angle). Shared by the simulator and the PX4 link.

use crate::model::ix;
use crate::mpc::Plan;

/// One setpoint in the configuration frame (NED world).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Setpoint {
    /// Position (north, east, down), m.
    pub p_ned_m: [f64; 3],
    /// Velocity feed-forward (north, east, down), m/s.
    pub v_ned_mps: [f64; 3],
    /// Feed-forward acceleration: the plan's velocity slope over the current stage plus the
    /// plan's disturbance feed-forward ([`Plan::feedforward_ned_mps2`]).
    pub a_ned_mps2: [f64; 3],
    /// Yaw ψ of the configuration frame, rad (the autopilot gets ψ + factor·α).
    pub yaw_rad: f64,
    /// Joint angle α, rad.
    pub joint_rad: f64,
    /// Yaw-rate feed-forward dψ/dt, rad/s: the plan's yaw slope over the current stage, as
    /// the acceleration is its velocity slope (0 at rest).
    pub yaw_rate_radps: f64,
    /// The joint's rate dα/dt over the current stage, rad/s: with it the autopilot's yaw
    /// rate is dψ/dt + factor·dα/dt.
    pub joint_rate_radps: f64,
}

impl Setpoint {
    /// At rest at state `x`: its position, yaw ψ and joint angle α, no velocity.
    pub fn at_rest(x: &crate::model::State) -> Self {
        Self {
            p_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
            v_ned_mps: [0.0; 3],
            a_ned_mps2: [0.0; 3],
            yaw_rad: x[ix::YAW],
            joint_rad: x[ix::ALPHA],
            yaw_rate_radps: 0.0,
            joint_rate_radps: 0.0,
        }
    }
}

/// The plan at `t_s`, interpolated linearly between nodes; before the plan its first node,
/// past its end its last node at rest.
pub fn sample(plan: &Plan, t_s: f64) -> Setpoint {
    let n = plan.x.len();
    if n == 0 || plan.t_s.len() != n {
        return Setpoint::default();
    }
    let ff = feedforward(plan);
    if n == 1 || t_s >= plan.t_s[n - 1] {
        let x = plan.x[n - 1];
        let mut s = from_state(&x, ff);
        if n > 1 && t_s >= plan.t_s[n - 1] {
            s.v_ned_mps = [0.0; 3];
        }
        return s;
    }
    let k = plan.t_s.partition_point(|&t| t <= t_s).clamp(1, n - 1) - 1;
    let (t0, t1) = (plan.t_s[k], plan.t_s[k + 1]);
    let dt = (t1 - t0).max(1e-9);
    let f = ((t_s - t0) / dt).clamp(0.0, 1.0);
    let (a, b) = (plan.x[k], plan.x[k + 1]);
    let lerp = |i: usize| a[i] + f * (b[i] - a[i]);
    Setpoint {
        p_ned_m: [lerp(ix::PN), lerp(ix::PE), lerp(ix::PD)],
        v_ned_mps: [lerp(ix::VN), lerp(ix::VE), lerp(ix::VD)],
        a_ned_mps2: std::array::from_fn(|i| (b[ix::VN + i] - a[ix::VN + i]) / dt + ff[i]),
        yaw_rad: lerp(ix::YAW),
        joint_rad: lerp(ix::ALPHA),
        yaw_rate_radps: (b[ix::YAW] - a[ix::YAW]) / dt,
        joint_rate_radps: (b[ix::ALPHA] - a[ix::ALPHA]) / dt,
    }
}

/// How a plan becomes the setpoint streamed at time t (`link.setpoint_lead_s`,
/// `link.reversal_guard`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lead {
    /// The setpoint at t is the plan at t + this, s.
    pub lead_s: f64,
    /// An axis whose acceleration at t + lead opposes the plan's mean acceleration over
    /// [t, t + lead] carries the mean instead.
    pub reversal_guard: bool,
}

impl Lead {
    /// From `[link]`.
    pub fn from_config(link: &crate::config::LinkConfig) -> Self {
        Self {
            lead_s: link.setpoint_lead_s,
            reversal_guard: link.reversal_guard,
        }
    }

    /// The setpoint streamed at `t_s`: the plan at t + lead ([`sample`]).
    ///
    /// With the reversal guard, an axis on which the plan turns round within the lead (its
    /// acceleration at t + lead and its mean acceleration over [t, t + lead],
    /// (v(t + lead) − v(t)) / lead, have opposite signs) carries the mean. The plan at t + lead
    /// alone would feed forward the acceleration that brings the vehicle back from where the
    /// plan first goes, before it has gone there: measured on random forests, a plan backing
    /// away from a pillar sent +3.5 m/s² towards the pillar with the position 0.24 m behind
    /// the vehicle, the follower's net command pointed into the pillar, and the vehicle crept
    /// 0.11–0.14 m into it. The disturbance feed-forward is added either way.
    pub fn sample(&self, plan: &Plan, t_s: f64) -> Setpoint {
        let mut s = sample(plan, t_s + self.lead_s);
        if !self.reversal_guard || self.lead_s <= 0.0 {
            return s;
        }
        let now = sample(plan, t_s);
        let ff = feedforward(plan);
        for i in 0..3 {
            let at_lead = s.a_ned_mps2[i] - ff[i];
            let mean = (s.v_ned_mps[i] - now.v_ned_mps[i]) / self.lead_s;
            if at_lead * mean < 0.0 {
                s.a_ned_mps2[i] = mean + ff[i];
            }
        }
        s
    }
}

/// The plan's disturbance feed-forward, or zero where it is not finite (a plan read from
/// elsewhere; the planner's own is finite by construction).
fn feedforward(plan: &Plan) -> [f64; 3] {
    if plan.feedforward_ned_mps2.iter().all(|v| v.is_finite()) {
        plan.feedforward_ned_mps2
    } else {
        [0.0; 3]
    }
}

fn from_state(x: &crate::model::State, a: [f64; 3]) -> Setpoint {
    Setpoint {
        p_ned_m: [x[ix::PN], x[ix::PE], x[ix::PD]],
        v_ned_mps: [x[ix::VN], x[ix::VE], x[ix::VD]],
        a_ned_mps2: a,
        yaw_rad: x[ix::YAW],
        joint_rad: x[ix::ALPHA],
        yaw_rate_radps: 0.0,
        joint_rate_radps: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;

    fn plan() -> Plan {
        let mut a = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut b = hover_state([0.1, 0.0, -1.0], 0.2);
        a[ix::VN] = 0.0;
        b[ix::VN] = 2.0;
        b[ix::ALPHA] = 1.0;
        Plan {
            t_s: vec![5.0, 5.1],
            x: vec![a, b],
            u: vec![[0.0; 5]],
            feedforward_ned_mps2: [0.0; 3],
        }
    }

    #[test]
    fn interpolates_between_nodes_with_the_stage_acceleration() {
        let s = sample(&plan(), 5.05);
        assert!((s.p_ned_m[0] - 0.05).abs() < 1e-12 && (s.v_ned_mps[0] - 1.0).abs() < 1e-12);
        assert!((s.a_ned_mps2[0] - 20.0).abs() < 1e-9);
        assert!((s.yaw_rad - 0.1).abs() < 1e-12 && (s.joint_rad - 0.5).abs() < 1e-12);
        // The yaw and joint slopes over the stage: 0.2 rad and 1 rad in 0.1 s.
        assert!(
            (s.yaw_rate_radps - 2.0).abs() < 1e-9,
            "{}",
            s.yaw_rate_radps
        );
        assert!(
            (s.joint_rate_radps - 10.0).abs() < 1e-9,
            "{}",
            s.joint_rate_radps
        );
    }

    #[test]
    fn past_the_end_holds_the_last_node_at_rest() {
        let s = sample(&plan(), 9.0);
        assert_eq!(s.p_ned_m, [0.1, 0.0, -1.0]);
        assert_eq!(s.v_ned_mps, [0.0; 3]);
        assert_eq!(s.joint_rad, 1.0);
        assert_eq!((s.yaw_rate_radps, s.joint_rate_radps), (0.0, 0.0));
    }

    /// A plan that backs away north→south and comes back: node velocities north +0.1, −0.5,
    /// −0.7, −0.3, +0.3 m/s at 0.1 s spacing (east: a steady acceleration, no reversal), with a
    /// disturbance feed-forward.
    fn reversal() -> Plan {
        let vn = [0.1, -0.5, -0.7, -0.3, 0.3];
        let x = vn
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let mut s = hover_state([0.0, 0.0, -1.0], 0.0);
                s[ix::VN] = v;
                s[ix::VE] = 0.2 * k as f64;
                s
            })
            .collect();
        Plan {
            t_s: (0..5).map(|k| 0.1 * k as f64).collect(),
            x,
            u: vec![[0.0; 5]; 4],
            feedforward_ned_mps2: [0.25, -0.5, 0.0],
        }
    }

    #[test]
    fn an_axis_the_plan_turns_round_on_within_the_lead_carries_the_mean_acceleration() {
        let lead = |reversal_guard| Lead {
            lead_s: 0.35,
            reversal_guard,
        };
        let p = reversal();
        // At t + lead (stage 3 → 4) the plan accelerates north at +6 m/s²; over the lead its
        // velocity goes from +0.1 to 0.0 m/s: a mean of −0.286 m/s².
        let off = lead(false).sample(&p, 0.0);
        assert!(
            (off.a_ned_mps2[0] - (6.0 + 0.25)).abs() < 1e-9,
            "{:?}",
            off.a_ned_mps2
        );
        let on = lead(true).sample(&p, 0.0);
        let mean = (0.0 - 0.1) / 0.35;
        assert!(
            (on.a_ned_mps2[0] - (mean + 0.25)).abs() < 1e-9,
            "{:?}",
            on.a_ned_mps2
        );
        // East accelerates the same way throughout: the acceleration at t + lead stays, as do
        // position, velocity and the disturbance feed-forward on every axis.
        assert!(
            (on.a_ned_mps2[1] - (2.0 - 0.5)).abs() < 1e-9,
            "{:?}",
            on.a_ned_mps2
        );
        assert_eq!((on.p_ned_m, on.v_ned_mps), (off.p_ned_m, off.v_ned_mps));
        assert_eq!(on.a_ned_mps2[1..], off.a_ned_mps2[1..]);
        // Without a lead there is no window to compare with.
        let none = Lead {
            lead_s: 0.0,
            reversal_guard: true,
        };
        assert_eq!(none.sample(&p, 0.25), sample(&p, 0.25));
    }

    #[test]
    fn a_plan_that_keeps_its_direction_is_sampled_at_the_lead() {
        let p = plan();
        let g = Lead {
            lead_s: 0.05,
            reversal_guard: true,
        };
        assert_eq!(g.sample(&p, 5.0), sample(&p, 5.05));
    }

    #[test]
    fn empty_plan_is_harmless() {
        let p = Plan {
            t_s: vec![],
            x: vec![],
            u: vec![],
            feedforward_ned_mps2: [0.0; 3],
        };
        assert_eq!(sample(&p, 1.0), Setpoint::default());
    }
}
