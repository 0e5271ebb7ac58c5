//! Leaving a stall in front of an obstacle by trying laterally shifted starts.
//!
//! The SQP is a local method and the objective is not convex: with a straight reference that
//! runs into a wall, the obstacle cost's rise in front of the wall balances the pull of the
//! reference, and a plan can come to rest there while a passage (a low-cost channel of the
//! reduction factor) lies a few decimetres to the side, out of reach of the local gradient.
//! When the vehicle is at rest and its plan lags far behind the reference, the
//! planner also solves the cycle from the plan shifted sideways — one offset per cycle, in
//! turn to either side and farther out — and flies the result only if its objective (cost
//! plus the clearance penalty) is lower: the same problem, a second start.

use crate::model::{ix, State};
use crate::reference::{Path, StageRef};

/// Lateral shifts tried in turn, m (positive: right of the path direction).
const OFFSETS_M: [f64; 6] = [0.3, -0.3, 0.6, -0.6, 0.9, -0.9];

/// Below this speed the vehicle is at rest, m/s.
const REST_SPEED_MPS: f64 = 0.05;

/// The plan is stalled when its middle node covers less than this fraction of the way the
/// reference's middle node does.
const STALL_FRACTION: f64 = 0.25;

/// The next offset to try.
#[derive(Debug, Clone, Default)]
pub struct Escape {
    next: usize,
}

impl Escape {
    /// Whether the cycle is stalled: the vehicle at rest, not at the goal, and the plan's
    /// middle node less than a quarter as far along the path as the reference's (a plan that
    /// hovers while its last nodes dash for the reference counts as stalled too).
    pub fn stalled(path: &Path, x0: &State, plan: &[State], refs: &[StageRef]) -> bool {
        let mid = plan.len() / 2;
        let (Some(node), Some(r_mid), Some(r0), Some(r_last)) =
            (plan.get(mid), refs.get(mid), refs.first(), refs.last())
        else {
            return false;
        };
        let speed = x0[ix::VN].hypot(x0[ix::VE]);
        if speed > REST_SPEED_MPS || r_last.at_goal {
            return false;
        }
        let t = |p: [f64; 3]| path.nearest_time_s(p);
        let t_start = t(r0.p_ned_m);
        let covered = t([node[ix::PN], node[ix::PE], node[ix::PD]]) - t_start;
        let expected = t(r_mid.p_ned_m) - t_start;
        expected > 0.0 && covered < STALL_FRACTION * expected
    }

    /// Shifts the plan `x` (nodes 1 … N) sideways by the next offset, ramping in over the
    /// first half of the horizon, perpendicular to each node's path direction.
    pub fn shift(&mut self, refs: &[StageRef], x: &mut [State]) -> f64 {
        let offset = OFFSETS_M[self.next % OFFSETS_M.len()];
        self.next += 1;
        let ramp = (x.len() / 2).max(1) as f64;
        for (k, (xk, r)) in x.iter_mut().zip(refs).enumerate().skip(1) {
            let w = offset * (k as f64 / ramp).min(1.0);
            let (s, c) = r.path_dir_rad.sin_cos();
            // Right of a path heading ψ (north 0, east π/2) is (−sin ψ, cos ψ).
            xk[ix::PN] -= w * s;
            xk[ix::PE] += w * c;
        }
        offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;
    use crate::reference::Speeds;

    fn refs(path: &Path, n: usize) -> Vec<StageRef> {
        (0..=n)
            .map(|k| {
                let s = path.sample(k as f64 * 0.1);
                StageRef {
                    p_ned_m: s.p_ned_m,
                    path_dir_rad: s.dir_rad,
                    at_goal: s.at_goal,
                    ..Default::default()
                }
            })
            .collect()
    }

    #[test]
    fn a_plan_at_rest_behind_its_reference_is_stalled_a_moving_one_is_not() {
        let speeds = Speeds {
            horizontal_mps: 0.2,
            vertical_mps: 0.5,
        };
        let path = Path::new(&[[0.0, 0.0, 1.0], [10.0, 0.0, 1.0]], speeds).unwrap();
        let r = refs(&path, 25);
        let x0 = hover_state([0.0, 0.0, -1.0], 0.0);
        // GIVEN a plan that stays where it is while the reference runs 0.5 m ahead
        let still = vec![x0; 26];
        assert!(Escape::stalled(&path, &x0, &still, &r));
        // AND one that follows the reference
        let mut along = still.clone();
        for (k, x) in along.iter_mut().enumerate() {
            x[ix::PN] = 0.02 * k as f64;
        }
        assert!(!Escape::stalled(&path, &x0, &along, &r));
        // AND the vehicle moving: not at rest
        let mut moving = x0;
        moving[ix::VN] = 0.2;
        assert!(!Escape::stalled(&path, &moving, &still, &r));
    }

    #[test]
    fn shifts_alternate_sides_and_ramp_in() {
        let speeds = Speeds {
            horizontal_mps: 0.2,
            vertical_mps: 0.5,
        };
        let path = Path::new(&[[0.0, 0.0, 1.0], [10.0, 0.0, 1.0]], speeds).unwrap();
        let r = refs(&path, 10);
        let mut e = Escape::default();
        let mut x = vec![hover_state([0.0, 0.0, -1.0], 0.0); 11];
        // THEN the first shift is 0.3 m to the right of a north path (east +), node 0 stays,
        // node 5 (half the horizon) and beyond carry all of it
        assert_eq!(e.shift(&r, &mut x), 0.3);
        assert_eq!(x[0][ix::PE], 0.0);
        assert!((x[2][ix::PE] - 0.12).abs() < 1e-12);
        assert!((x[10][ix::PE] - 0.3).abs() < 1e-12 && x[10][ix::PN].abs() < 1e-12);
        let mut y = vec![hover_state([0.0, 0.0, -1.0], 0.0); 11];
        assert_eq!(e.shift(&r, &mut y), -0.3);
        assert!((y[10][ix::PE] + 0.3).abs() < 1e-12);
    }
}
