//! Footprint clearance constraints: every prop disc of the planned footprint (and optionally
//! discs of the same radius on its arms and centre, [`DISCS`]) keeps `prop radius + margin`
//! from the obstacle segments the LiDAR has seen, and each arm, a bar between two rotors,
//! keeps `margin` from them and runs through none ([`ArmBar`]).
//!
//! The paper's obstacle cost J_o (Eq. 11) is a penalty only: the tracking terms can
//! pull a plan through a pillar. These rows make collision-freedom of the plan a constraint.
//! For stage k = 1 … N and disc i with centre c_i(x_k) = p + R(ψ)·b_i(α) (b_i the rotor
//! position in the body frame, [`crate::model::footprint::rotor_positions_body_m`], half of it,
//! or zero), and each of
//! the nearest segments j of that disc,
//!
//!   h_ij(x_k) = sd(c_i(x_k), segment j) ≥ r_prop + margin,
//!
//! where sd is the signed distance from the disc centre to a slab of depth D behind the segment
//! (on the side away from the vehicle: the LiDAR saw the face, and some solid lies behind it),
//! negative inside the slab. The QP takes the rows linearized at the current iterate, with exact gradients in
//! (north, east, ψ, α):
//!
//!   h_ij + ∇h_ij · Δx_k + s_k ≥ r_prop + margin,   s_k ≥ 0,
//!
//! with one slack s_k per stage whose ℓ1 penalty ρ_s·s_k keeps every QP feasible (the measured
//! state may already be inside the margin). The merit and the termination test count the true
//! violation V = Σ_k max_ij (r_prop + margin − h_ij(x_k))⁺ over *all* seen segments, not only
//! the rows the QP carried.

use crate::geom::{dot, sub};
use crate::model::footprint::rotor_positions_body_m;
use crate::model::{ix, State, VehicleParams};
use crate::perception::Segment;

/// The tunables of the clearance rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearanceParams {
    /// Extra distance each prop disc keeps from a segment, m.
    pub margin_m: f64,
    /// Rows per prop disc and stage: its nearest segments.
    pub per_disc: usize,
    /// Segments farther than this from a disc centre get no row, m.
    pub look_radius_m: f64,
    /// ℓ1 penalty per metre of slack.
    pub penalty: f64,
    /// Depth of the solid assumed behind a seen face, m.
    pub face_depth_m: f64,
    /// Also the five inner discs ([`DISCS`]): arms and centre, not only the props.
    pub body_discs: bool,
    /// Also rows for the two arms as bars ([`ArmBar`]): no slab corner within `margin_m` of
    /// an arm, no arm through a slab.
    pub arms: bool,
}

impl ClearanceParams {
    /// The `[mpc]` clearance settings with `margin_m` (`safety.clearance_margin_m`).
    pub fn new(mpc: &crate::config::MpcConfig, margin_m: f64) -> Self {
        Self {
            margin_m,
            per_disc: mpc.clearance_segments_per_disc,
            look_radius_m: mpc.clearance_look_radius_m,
            penalty: mpc.clearance_penalty,
            face_depth_m: mpc.clearance_face_depth_m,
            body_discs: mpc.clearance_body_discs,
            arms: mpc.clearance_arms,
        }
    }
}

/// One linearized row: `value + grad · (Δn, Δe, Δψ, Δα) ≥ 0` (value = h − r_prop − margin
/// for a disc, d − margin for an arm).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// The distance at the linearization point less what it must keep, m.
    pub value: f64,
    /// ∂/∂(north, east, ψ, α) of the value.
    pub grad: [f64; 4],
}

/// A seen segment as the front of a slab: the face, its unit direction and length, the unit
/// normal towards the side the vehicle saw it from, and the slab's depth behind it.
#[derive(Debug, Clone, Copy)]
struct Face {
    a: [f64; 2],
    dir: [f64; 2],
    len_m: f64,
    n: [f64; 2],
    depth_m: f64,
}

impl Face {
    /// Signed distance from `c` to the slab and its gradient with respect to `c`.
    ///
    /// In the face's frame (u along it from `a`, w along the normal, positive in front) the
    /// slab is [0, L] × [−D, 0]. Its exact signed distance is continuous everywhere: in front
    /// of the face it is the distance to the face (w over the face, the distance to an end
    /// beyond it); beside the slab the distance to its side; inside, minus the distance to the
    /// nearest side. A bare signed distance to the face ("negative behind its line") would jump
    /// from +d to −d where a point beside an obstacle crosses the face's end normal, and the
    /// line search would stall on that jump.
    fn signed_distance(&self, c: [f64; 2]) -> (f64, [f64; 2]) {
        let ac = sub(c, self.a);
        let (u, w) = (dot(ac, self.dir), dot(ac, self.n));
        let (hl, hd) = (0.5 * self.len_m, 0.5 * self.depth_m);
        // Offsets from the slab's centre, and how far outside each pair of sides.
        let (cu, cw) = (u - hl, w + hd);
        let (qu, qw) = (cu.abs() - hl, cw.abs() - hd);
        let (su, sw) = (cu.signum(), cw.signum());
        let to_world = |gu: f64, gw: f64| {
            [
                gu * self.dir[0] + gw * self.n[0],
                gu * self.dir[1] + gw * self.n[1],
            ]
        };
        if qu > 0.0 || qw > 0.0 {
            let (ou, ow) = (qu.max(0.0), qw.max(0.0));
            let d = ou.hypot(ow);
            (d, to_world(su * ou / d, sw * ow / d))
        } else if qu > qw {
            (qu, to_world(su, 0.0))
        } else {
            (qw, to_world(0.0, sw))
        }
    }

    /// The slab's corners: the face's two ends, then the back's.
    fn corners(&self) -> [[f64; 2]; 4] {
        let b = [
            self.a[0] + self.len_m * self.dir[0],
            self.a[1] + self.len_m * self.dir[1],
        ];
        let back = |p: [f64; 2]| {
            [
                p[0] - self.depth_m * self.n[0],
                p[1] - self.depth_m * self.n[1],
            ]
        };
        [self.a, b, back(b), back(self.a)]
    }

    /// Whether the segment `p`–`q` passes through the slab's interior: the segment clipped
    /// to [0, L] × [−D, 0] in the face's frame (Liang–Barsky) is not empty.
    fn crossed_by(&self, p: [f64; 2], q: [f64; 2]) -> bool {
        let frame = |c: [f64; 2]| {
            let ac = sub(c, self.a);
            (dot(ac, self.dir), dot(ac, self.n))
        };
        let ((u0, w0), (u1, w1)) = (frame(p), frame(q));
        let (du, dw) = (u1 - u0, w1 - w0);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        // Each side as `pp · t ≤ qq` for the point p + t (q − p).
        let sides = [
            (-du, u0),
            (du, self.len_m - u0),
            (-dw, w0 + self.depth_m),
            (dw, -w0),
        ];
        for (pp, qq) in sides {
            if pp == 0.0 {
                if qq < 0.0 {
                    return false;
                }
            } else if pp < 0.0 {
                t0 = t0.max(qq / pp);
            } else {
                t1 = t1.min(qq / pp);
            }
        }
        t0 < t1
    }
}

/// The clearance rows of one cycle's segments; buffers reused across cycles.
#[derive(Debug, Clone)]
pub struct Clearance {
    params: ClearanceParams,
    prm: VehicleParams,
    faces: Vec<Face>,
    /// Scratch: (value, index) per face for the nearest-first pick.
    scratch: Vec<(f64, usize)>,
    /// Scratch: (value, 4 · face + corner, row) of the arms' candidate rows.
    arm_scratch: Vec<(f64, usize, Row)>,
}

/// How many discs of prop radius the footprint can be covered with: the four prop discs, a disc
/// at each arm's half-length and one at the centre (`mpc.clearance_body_discs`). The props
/// alone leave the folded vehicle's middle unguarded: folded, they sit 0.456 m apart along the
/// body, and a plan through a random forest put a 0.126 m pillar between the front and rear
/// props, the arms through it (the props kept their margin; the flight touched). With the
/// five inner discs consecutive disc centres are 0.114 m apart, under a disc diameter, so no
/// gap is left, and the vehicle's width is still the props'. Measured, though: with them 5 of
/// 8 gusty narrow_window flights touched (none without), so they are off by default: they make
/// the folded vehicle as wide as its props along its whole length, where an arm is thin. The
/// arms' bar rows ([`ArmBar`], on by default) guard the same gap with the margin alone.
pub const DISCS: usize = 9;

/// Disc centres in the world and their derivatives by ψ and α, for one state: rotors u1..u4,
/// the arms' half-length points in the same order, the centre.
struct Discs {
    c: [[f64; 2]; DISCS],
    dpsi: [[f64; 2]; DISCS],
    dalpha: [[f64; 2]; DISCS],
}

/// Signs of the body components (x, y) of rotors u1..u4: (+l c, +l s), (−l c, −l s),
/// (+l c, −l s), (−l c, +l s).
const ROTOR_SIGNS: [(f64, f64); 4] = [(1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0)];

fn discs(prm: &VehicleParams, x: &State) -> Discs {
    let (sy, cy) = x[ix::YAW].sin_cos();
    let alpha = x[ix::ALPHA];
    let b = rotor_positions_body_m(prm, alpha);
    // b_i = (±l c, ±l s) with s = sin(π/4 − α/2), c = cos(π/4 − α/2): ∂c/∂α = s/2 and
    // ∂s/∂α = −c/2, so ∂b_i/∂α = (±l s/2, ∓l c/2) with the signs of b_i's own components.
    let (s, c) = VehicleParams::arm_sc(alpha);
    let l = prm.arm_length_m;
    let rot = |v: [f64; 2]| [cy * v[0] - sy * v[1], sy * v[0] + cy * v[1]];
    let drot = |v: [f64; 2]| [-sy * v[0] - cy * v[1], cy * v[0] - sy * v[1]];
    let mut out = Discs {
        c: [[x[ix::PN], x[ix::PE]]; DISCS],
        dpsi: [[0.0; 2]; DISCS],
        dalpha: [[0.0; 2]; DISCS],
    };
    for (i, (bi, (sx, sb))) in b.iter().zip(ROTOR_SIGNS).enumerate() {
        let db = [sx * l * s * 0.5, -sb * l * c * 0.5];
        // The rotor (scale 1) and its arm's half-length point (scale ½).
        for (j, f) in [(i, 1.0), (i + 4, 0.5)] {
            let bj = [f * bi[0], f * bi[1]];
            let w = rot(bj);
            out.c[j] = [x[ix::PN] + w[0], x[ix::PE] + w[1]];
            out.dpsi[j] = drot(bj);
            out.dalpha[j] = rot([f * db[0], f * db[1]]);
        }
    }
    out
}

/// The rotors each arm joins, as indices into [`Discs`]: u1–u2 and u3–u4, each a straight bar
/// through the centre.
const ARM_ENDS: [(usize, usize); 2] = [(0, 1), (2, 3)];

/// One arm in the world: a bar from rotor `p` (unit direction `e`, length `len`, unit normal
/// `m` = e rotated +90°) and the derivatives of `p` and `e` by ψ and α.
///
/// The prop discs guard the bar's ends with r_prop + margin; what they miss is an obstacle
/// between them. For a slab corner q whose foot on the bar's line falls inside the bar the
/// distance is |s| with the offset s = m · (q − p), and
///
///   ∂s/∂(n, e) = −m,   ∂s/∂θ = ∂m/∂θ · (q − p) − m · ∂p/∂θ   (θ = ψ, α),
///   ∂e/∂θ = (I − e eᵀ) ∂(p₂ − p)/∂θ / len,   ∂m/∂θ = ∂e/∂θ rotated +90°.
struct ArmBar {
    p: [f64; 2],
    q: [f64; 2],
    e: [f64; 2],
    m: [f64; 2],
    len: f64,
    /// ∂p/∂ψ, ∂p/∂α.
    dp: [[f64; 2]; 2],
    /// ∂m/∂ψ, ∂m/∂α.
    dm: [[f64; 2]; 2],
}

impl ArmBar {
    fn new(g: &Discs, (i, j): (usize, usize)) -> Self {
        let (p, q) = (g.c[i], g.c[j]);
        let d = sub(q, p);
        let len = d[0].hypot(d[1]).max(1e-9);
        let e = [d[0] / len, d[1] / len];
        let perp = |v: [f64; 2]| [-v[1], v[0]];
        let dm_by = |dpi: [f64; 2], dpj: [f64; 2]| {
            let dd = sub(dpj, dpi);
            let along = dot(e, dd);
            perp([(dd[0] - e[0] * along) / len, (dd[1] - e[1] * along) / len])
        };
        Self {
            p,
            q,
            e,
            m: perp(e),
            len,
            dp: [g.dpsi[i], g.dalpha[i]],
            dm: [dm_by(g.dpsi[i], g.dpsi[j]), dm_by(g.dalpha[i], g.dalpha[j])],
        }
    }

    /// The offset s of `c` from the bar's line, where its foot falls along the bar (0 at p,
    /// 1 at the far end), and ∂s/∂(north, east, ψ, α).
    fn offset(&self, c: [f64; 2]) -> (f64, f64, [f64; 4]) {
        let pc = sub(c, self.p);
        let s = dot(self.m, pc);
        let t = dot(self.e, pc) / self.len;
        let by = |k: usize| dot(self.dm[k], pc) - dot(self.m, self.dp[k]);
        (s, t, [-self.m[0], -self.m[1], by(0), by(1)])
    }

    /// The rows of this bar against `face`, as (slab corner, row, whether the bar crosses the
    /// slab), `need` the distance to keep. A bar through the slab gives one row: the corner
    /// on the side it is nearer to must go back across the bar's line (value −min(S⁺, S⁻) −
    /// need, S± the largest offset on either side: continuous with the distance rows where a
    /// corner reaches the bar). Otherwise each corner whose foot falls inside the bar gives
    /// |s| − need.
    fn rows(&self, face: &Face, need: f64, mut emit: impl FnMut(usize, Row, bool)) {
        let corners = face.corners();
        let off = corners.map(|c| self.offset(c));
        if face.crossed_by(self.p, self.q) {
            let (mut hi, mut lo) = (0, 0);
            for (i, o) in off.iter().enumerate() {
                if o.0 > off[hi].0 {
                    hi = i;
                }
                if o.0 < off[lo].0 {
                    lo = i;
                }
            }
            // Back across on the side the slab reaches less far past the line.
            let (i, sign) = if off[hi].0 <= -off[lo].0 {
                (hi, -1.0)
            } else {
                (lo, 1.0)
            };
            let (s, _, g) = off[i];
            emit(
                i,
                Row {
                    value: sign * s - need,
                    grad: g.map(|v| sign * v),
                },
                true,
            );
            return;
        }
        for (i, &(s, t, g)) in off.iter().enumerate() {
            if t > 0.0 && t < 1.0 {
                let sign = if s < 0.0 { -1.0 } else { 1.0 };
                emit(
                    i,
                    Row {
                        value: s.abs() - need,
                        grad: g.map(|v| sign * v),
                    },
                    false,
                );
            }
        }
    }
}

impl Clearance {
    /// Rows for `prm`'s prop discs under `params`; buffers for 64 segments to start.
    pub fn new(params: ClearanceParams, prm: &VehicleParams) -> Self {
        Self {
            params,
            prm: prm.clone(),
            faces: Vec::with_capacity(64),
            scratch: Vec::with_capacity(64),
            arm_scratch: Vec::with_capacity(64),
        }
    }

    /// How many discs carry rows: the props, or with `body_discs` all [`DISCS`].
    pub fn disc_count(&self) -> usize {
        if self.params.body_discs {
            DISCS
        } else {
            4
        }
    }

    /// The margin, row counts and penalty in use.
    pub fn params(&self) -> &ClearanceParams {
        &self.params
    }

    /// The distance every disc centre must keep, m: r_prop + margin.
    pub fn required_m(&self) -> f64 {
        self.prm.prop_radius_m + self.params.margin_m
    }

    /// Replaces the segments (world frame). `vehicle_ne_m` is where the vehicle was when they
    /// were seen: its side of each segment is the free side, the slab lies behind. Non-finite
    /// segments are skipped; a point (or a segment the vehicle was in line with) gets a
    /// normal pointing at the vehicle.
    pub fn set_segments(&mut self, segments: &[Segment], vehicle_ne_m: [f64; 2]) {
        self.faces.clear();
        for s in segments {
            if !s.start_m.iter().chain(&s.end_m).all(|v| v.is_finite()) {
                continue;
            }
            let d = sub(s.end_m, s.start_m);
            let len = d[0].hypot(d[1]);
            let to_vehicle = sub(vehicle_ne_m, s.start_m);
            let (dir, n) = if len > 1e-9 {
                let dir = [d[0] / len, d[1] / len];
                let left = [-dir[1], dir[0]];
                let side = dot(left, to_vehicle);
                let n = if side < 0.0 {
                    [-left[0], -left[1]]
                } else {
                    left
                };
                (dir, n)
            } else {
                let r = to_vehicle[0].hypot(to_vehicle[1]).max(1e-9);
                let n = [to_vehicle[0] / r, to_vehicle[1] / r];
                ([-n[1], n[0]], n)
            };
            self.faces.push(Face {
                a: s.start_m,
                dir,
                len_m: len,
                n,
                depth_m: self.params.face_depth_m,
            });
        }
    }

    /// How many rows a stage carries: per disc its nearest segments, and with `arms` as many
    /// again as two discs would have for the arms' nearest slab corners.
    pub fn rows_per_stage(&self) -> usize {
        self.disc_rows() + self.arm_rows()
    }

    fn disc_rows(&self) -> usize {
        self.disc_count() * self.params.per_disc
    }

    fn arm_rows(&self) -> usize {
        if self.params.arms {
            2 * self.params.per_disc
        } else {
            0
        }
    }

    /// Every arm row of `x` against every face, with whether its bar crosses the slab.
    /// `g`: the discs of the state, computed once by the caller.
    fn each_arm_row(&self, g: &Discs, mut f: impl FnMut(usize, usize, Row, bool)) {
        if !self.params.arms {
            return;
        }
        for ends in ARM_ENDS {
            let bar = ArmBar::new(g, ends);
            for (j, face) in self.faces.iter().enumerate() {
                bar.rows(face, self.params.margin_m, |i, row, crossing| {
                    f(j, i, row, crossing);
                });
            }
        }
    }

    /// Fills `rows` (length [`Self::rows_per_stage`]) for the state `x`: per disc its nearest
    /// segments within the look radius; unused rows are `None`.
    pub fn stage_rows(&mut self, x: &State, rows: &mut [Option<Row>]) {
        rows.fill(None);
        let g = discs(&self.prm, x);
        let need = self.required_m();
        let per = self.params.per_disc;
        for i in 0..self.disc_count() {
            self.scratch.clear();
            for (j, f) in self.faces.iter().enumerate() {
                let (h, _) = f.signed_distance(g.c[i]);
                if h <= self.params.look_radius_m {
                    self.scratch.push((h, j));
                }
            }
            let take = per.min(self.scratch.len());
            if take == 0 {
                continue;
            }
            self.scratch
                .select_nth_unstable_by(take - 1, |a, b| a.0.total_cmp(&b.0));
            for (r, &(_, j)) in self.scratch[..take].iter().enumerate() {
                let (h, n) = self.faces[j].signed_distance(g.c[i]);
                rows[i * per + r] = Some(Row {
                    value: h - need,
                    grad: [n[0], n[1], dot(n, g.dpsi[i]), dot(n, g.dalpha[i])],
                });
            }
        }
        // The arms: the nearest slab corners over both bars, one row per corner (folded, the
        // two bars all but coincide: the nearer one's row).
        let mut cand = std::mem::take(&mut self.arm_scratch);
        cand.clear();
        let look = self.params.look_radius_m - self.params.margin_m;
        self.each_arm_row(&g, |j, i, row, _| {
            if row.value <= look {
                cand.push((row.value, 4 * j + i, row));
            }
        });
        cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let (base, slots) = (self.disc_rows(), self.arm_rows());
        let mut r = 0;
        for k in 0..cand.len() {
            if r == slots {
                break;
            }
            if cand[..k].iter().any(|c| c.1 == cand[k].1) {
                continue;
            }
            rows[base + r] = Some(cand[k].2);
            r += 1;
        }
        self.arm_scratch = cand;
    }

    /// The violation of state `x` against every segment: max over discs and segments of
    /// (r_prop + margin − h)⁺, and with `arms` over the arms' rows of (−value)⁺, m.
    pub fn violation(&self, x: &State) -> f64 {
        let smallest = self.min_distance(x);
        let mut v = (self.required_m() - smallest).max(0.0);
        self.each_arm_row(&discs(&self.prm, x), |_, _, row, _| v = v.max(-row.value));
        v
    }

    /// The smallest signed distance of a disc centre to any segment, m (∞ with none).
    pub fn min_distance(&self, x: &State) -> f64 {
        let g = discs(&self.prm, x);
        let mut m = f64::INFINITY;
        for &c in &g.c[..self.disc_count()] {
            for f in &self.faces {
                m = m.min(f.signed_distance(c).0);
            }
        }
        m
    }

    /// Moves the position (north, east) of `x` the shortest way out of the clearance margin
    /// of every seen segment, yaw and joint angle kept, by at most `max_shift_m` in all;
    /// returns the violation left ([`Self::violation`]), 0 when it got out. A state with a
    /// disc centre behind a face is left where it is.
    ///
    /// Each step solves, in least squares, "every violated disc–segment pair exactly at the
    /// margin" linearized in the position (between two faces, a slot, that is the middle)
    /// and takes at most 5 cm; the least violated position met is kept.
    pub fn push_out(&self, x: &mut State, max_shift_m: f64) -> f64 {
        const STEPS: usize = 20;
        const STEP_MAX_M: f64 = 0.05;
        // Aim a micrometre past the margin, so round-off leaves no violation.
        let need = self.required_m() + 1e-6;
        let origin = [x[ix::PN], x[ix::PE]];
        let mut best = (self.violation(x), *x);
        for _ in 0..STEPS {
            if best.0 <= 0.0 {
                break;
            }
            let g = discs(&self.prm, x);
            // A disc centre behind a face (inside the solid assumed there) is not moved: the
            // shortest way out may be through the obstacle's far side, which nothing has seen.
            let mut behind = g.c[..self.disc_count()]
                .iter()
                .any(|&c| self.faces.iter().any(|f| f.signed_distance(c).0 < 0.0));
            // So is an arm through a slab.
            self.each_arm_row(&g, |_, _, _, crossing| behind |= crossing);
            if behind {
                break;
            }
            // Normal equations of Σ (h − need + n·Δ)² over the violated pairs.
            let (mut a, mut b) = ([[1e-9, 0.0], [0.0, 1e-9]], [0.0; 2]);
            let mut add = |v: f64, n: [f64; 2]| {
                if v < 0.0 {
                    for r in 0..2 {
                        for col in 0..2 {
                            a[r][col] += n[r] * n[col];
                        }
                        b[r] -= n[r] * v;
                    }
                }
            };
            for &c in &g.c[..self.disc_count()] {
                for f in &self.faces {
                    let (h, n) = f.signed_distance(c);
                    add(h - need, n);
                }
            }
            self.each_arm_row(&g, |_, _, row, _| {
                add(row.value - 1e-6, [row.grad[0], row.grad[1]]);
            });
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            let mut d = [
                (a[1][1] * b[0] - a[0][1] * b[1]) / det,
                (a[0][0] * b[1] - a[1][0] * b[0]) / det,
            ];
            let len = d[0].hypot(d[1]);
            if !len.is_finite() || len < 1e-6 {
                break;
            }
            if len > STEP_MAX_M {
                d = [d[0] * STEP_MAX_M / len, d[1] * STEP_MAX_M / len];
            }
            let mut p = [x[ix::PN] + d[0], x[ix::PE] + d[1]];
            // Keep within max_shift_m of where it started.
            let off = sub(p, origin);
            let r = off[0].hypot(off[1]);
            if r > max_shift_m {
                p = [
                    origin[0] + off[0] * max_shift_m / r,
                    origin[1] + off[1] * max_shift_m / r,
                ];
            }
            x[ix::PN] = p[0];
            x[ix::PE] = p[1];
            let v = self.violation(x);
            if v < best.0 {
                best = (v, *x);
            }
        }
        *x = best.1;
        best.0
    }

    /// The smallest prop-disc clearance of states x_1 … x_N against the segments, m:
    /// distance from a disc edge (not its centre); ∞ with no segment.
    pub fn plan_clearance_m(&self, x: &[State]) -> f64 {
        let m = x
            .iter()
            .skip(1)
            .map(|xk| self.min_distance(xk))
            .fold(f64::INFINITY, f64::min);
        m - self.prm.prop_radius_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::footprint::Footprint;
    use crate::model::hover_state;

    fn params() -> ClearanceParams {
        ClearanceParams {
            margin_m: 0.03,
            per_disc: 2,
            look_radius_m: 3.0,
            penalty: 100.0,
            face_depth_m: 0.2,
            body_discs: false,
            arms: false,
        }
    }

    fn wall(e_m: f64) -> Segment {
        Segment {
            start_m: [-2.0, e_m],
            end_m: [2.0, e_m],
            cluster: 0,
        }
    }

    #[test]
    fn wall_beside_an_unfolded_vehicle() {
        // GIVEN a wall 0.3 m east of a vehicle at the origin, nose north, α = 0: the right
        // rotors sit at east l·sin(π/4) = 0.1612 m, so their centres are 0.1388 m from the wall
        // and the row value is 0.1388 − 0.08 − 0.03 = 0.0288 m
        let prm = VehicleParams::default();
        let mut c = Clearance::new(params(), &prm);
        c.set_segments(&[wall(0.3)], [0.0, 0.0]);
        let x = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut rows = vec![None; c.rows_per_stage()];
        c.stage_rows(&x, &mut rows);
        let expect = 0.3 - 0.228 * std::f64::consts::FRAC_1_SQRT_2 - 0.11;
        let best = rows
            .iter()
            .flatten()
            .map(|r| r.value)
            .fold(f64::INFINITY, f64::min);
        assert!((best - expect).abs() < 1e-9, "{best} vs {expect}");
        // Its gradient points west (away from the wall) in east: moving east lowers h.
        let r = rows.iter().flatten().find(|r| r.value == best).unwrap();
        assert!((r.grad[1] + 1.0).abs() < 1e-12 && r.grad[0].abs() < 1e-12);
        // Folding moves the rotor towards body x: it raises h.
        assert!(r.grad[3] > 0.0);
        assert_eq!(c.violation(&x), 0.0);
    }

    #[test]
    fn push_out_leaves_the_margin_by_the_shortest_way_and_centres_in_a_slot() {
        let prm = VehicleParams::default();
        // GIVEN a folded vehicle (rotors 0.0035 m off body x) 0.05 m from a wall east of it
        // (seen from the west): its edge is 0.05 − 0.0035 − 0.08 = −0.0335 m inside the face
        let mut c = Clearance::new(params(), &prm);
        c.set_segments(&[wall(0.3)], [0.0, 0.0]);
        let mut x = hover_state([0.5, 0.25, -1.0], 0.0);
        x[ix::ALPHA] = 1.54;
        let off = 0.228 * VehicleParams::arm_sc(1.54).0;
        assert!((c.violation(&x) - (0.08 + 0.03 - (0.05 - off))).abs() < 1e-9);
        let before = x;
        // WHEN pushed out THEN it is clear, moved west only (north, yaw, joint kept) and
        // exactly to the margin: r_prop + margin + the rotor's 0.0035 m offset from the wall
        assert_eq!(c.push_out(&mut x, 0.3), 0.0);
        let want_e = 0.3 - 0.08 - 0.03 - off;
        assert!((x[ix::PE] - want_e).abs() < 1e-5, "{}", x[ix::PE]);
        assert_eq!(
            (x[ix::PN], x[ix::YAW], x[ix::ALPHA]),
            (before[ix::PN], before[ix::YAW], before[ix::ALPHA])
        );

        // GIVEN a slot of faces at east ±0.10 (seen from the slot's middle), narrower than
        // the folded vehicle plus both margins (2 · 0.1135), and the vehicle near one side
        c.set_segments(&[wall(0.1), wall(-0.1)], [0.0, 0.0]);
        let mut x = hover_state([0.5, -0.05, -1.0], 0.0);
        x[ix::ALPHA] = 1.54;
        let v0 = c.violation(&x);
        // WHEN pushed out THEN it ends in the middle, where the violation is least
        let left = c.push_out(&mut x, 0.3);
        assert!(x[ix::PE].abs() < 1e-5, "{}", x[ix::PE]);
        assert!(left > 0.0 && left < v0, "{left} vs {v0}");

        // AND the shift is capped: 0.02 m allowed, 0.0635 needed
        c.set_segments(&[wall(0.3)], [0.0, 0.0]);
        let mut x = before;
        let left = c.push_out(&mut x, 0.02);
        assert!(
            (x[ix::PE] - 0.23).abs() < 1e-9 && left > 0.0,
            "{} {left}",
            x[ix::PE]
        );
        // AND with no segment nothing moves
        c.set_segments(&[], [0.0, 0.0]);
        let mut x = before;
        assert_eq!(c.push_out(&mut x, 0.3), 0.0);
        assert_eq!(x, before);
    }

    #[test]
    fn a_thin_pillar_between_the_folded_props_is_a_violation() {
        // GIVEN a folded vehicle, nose north, and a pillar's near face seen 0.06 m east of
        // its centre line (a 0.1 m chord, north −0.05 … 0.05): the props sit at north ±0.228,
        // beside the chord's ends, 0.17 m and more from the slab
        let prm = VehicleParams::default();
        let mut c = Clearance::new(params(), &prm);
        let mut body = Clearance::new(
            ClearanceParams {
                body_discs: true,
                ..params()
            },
            &prm,
        );
        let chord = Segment {
            start_m: [-0.05, 0.06],
            end_m: [0.05, 0.06],
            cluster: 0,
        };
        c.set_segments(&[chord], [0.0, -1.0]);
        body.set_segments(&[chord], [0.0, -1.0]);
        let mut x = hover_state([0.0, 0.0, -1.0], 0.0);
        x[ix::ALPHA] = 1.54;
        let props = Footprint::at(&prm, [0.0, 0.0], 0.0, 1.54).rotors_m;
        let slab = |p: [f64; 2]| c.faces[0].signed_distance(p).0;
        assert!(props.iter().all(|&p| slab(p) > c.required_m()), "{props:?}");
        // THEN the props alone see no violation, AND with the body discs the centre disc,
        // 0.06 m from the face, is inside the margin
        assert_eq!(c.violation(&x), 0.0);
        let c = body;
        assert!((c.violation(&x) - (c.required_m() - 0.06)).abs() < 1e-9);
        let mut c = c;
        let mut rows = vec![None; c.rows_per_stage()];
        c.stage_rows(&x, &mut rows);
        let worst = rows
            .iter()
            .flatten()
            .map(|r| r.value)
            .fold(f64::INFINITY, f64::min);
        assert!((worst - (0.06 - c.required_m())).abs() < 1e-9, "{worst}");
    }

    /// A folded vehicle (α = π/2: both arms on body x, rotors at north ±0.228), nose north at
    /// the origin, and a 0.1 m face across north −0.05 … 0.05 at east `face_e`, seen from
    /// `seen_from`; the clearance with the arms' rows.
    fn folded_over_a_chord(face_e: f64, seen_from: [f64; 2]) -> (Clearance, State) {
        let prm = VehicleParams::default();
        let mut c = Clearance::new(
            ClearanceParams {
                arms: true,
                ..params()
            },
            &prm,
        );
        let chord = Segment {
            start_m: [-0.05, face_e],
            end_m: [0.05, face_e],
            cluster: 0,
        };
        c.set_segments(&[chord], seen_from);
        let mut x = hover_state([0.0, 0.0, -1.0], 0.0);
        x[ix::ALPHA] = std::f64::consts::FRAC_PI_2;
        (c, x)
    }

    #[test]
    fn an_arm_through_a_thin_pillar_between_the_props_is_a_violation() {
        // GIVEN the face at east 0.02 seen from the east: its slab reaches west to −0.18, the
        // arms (east 0) run through it, and the props, 0.178 m beyond its ends, keep their
        // margin
        let (mut c, x) = folded_over_a_chord(0.02, [0.0, 1.0]);
        let props = Footprint::at(&c.prm, [0.0, 0.0], 0.0, std::f64::consts::FRAC_PI_2);
        assert!(props
            .rotors_m
            .iter()
            .all(|&p| c.faces[0].signed_distance(p).0 > c.required_m()));
        assert!(c.min_distance(&x) > c.required_m());
        // THEN the arm rows see it: the face's corners, 0.02 m east of the arms, must go
        // back across them by the margin: a violation of 0.02 + 0.03
        assert!((c.violation(&x) - 0.05).abs() < 1e-9, "{}", c.violation(&x));
        let mut rows = vec![None; c.rows_per_stage()];
        c.stage_rows(&x, &mut rows);
        let worst = rows
            .iter()
            .flatten()
            .min_by(|a, b| a.value.total_cmp(&b.value));
        let worst = worst.expect("an arm row");
        assert!((worst.value + 0.05).abs() < 1e-9, "{worst:?}");
        // AND moving east, back to the side the face was seen from, is what clears it
        assert!((worst.grad[1] - 1.0).abs() < 1e-12, "{worst:?}");
        // AND without the arms' rows nothing is seen
        let mut props_only = c.clone();
        props_only.params.arms = false;
        assert_eq!(props_only.violation(&x), 0.0);
        // AND push-out leaves an arm through a slab where it is (the way out is unseen)
        let mut y = x;
        assert!(c.push_out(&mut y, 0.3) > 0.0);
        assert_eq!(y, x);
    }

    #[test]
    fn an_arm_beside_a_thin_pillar_keeps_only_the_margin() {
        // GIVEN the face 0.06 m east of the arms, seen from the west (slab east of it)
        let (c, mut x) = folded_over_a_chord(0.06, [0.0, -1.0]);
        // THEN the arm, a bar, keeps 0.06 > margin: no violation (a disc of prop radius on
        // the arm would see 0.05 m)
        assert_eq!(c.violation(&x), 0.0);
        // AND 0.01 m nearer than the margin is 0.01 m of violation, and push-out moves the
        // vehicle west by it
        x[ix::PE] = 0.04;
        assert!((c.violation(&x) - 0.01).abs() < 1e-9, "{}", c.violation(&x));
        assert_eq!(c.push_out(&mut x, 0.3), 0.0);
        assert!((x[ix::PE] - 0.03).abs() < 1e-5, "{}", x[ix::PE]);
    }

    #[test]
    fn arm_row_gradients_match_finite_differences_through_and_beside_a_slab() {
        // Through the slab (one row from the crossing) and beside it (corner rows), turned and
        // part unfolded so that every derivative is non-trivial.
        for (face_e, seen_from) in [(0.02, [0.0, 1.0]), (0.06, [0.0, -1.0])] {
            let (mut c, mut x) = folded_over_a_chord(face_e, seen_from);
            x[ix::YAW] = 0.15;
            x[ix::ALPHA] = 1.35;
            let from = c.disc_rows();
            let checked = check_rows_against_fd(&mut c, &x, from);
            assert!(checked >= 4, "{checked} arm checks at east {face_e}");
        }
    }

    #[test]
    fn a_bar_crossing_a_slab_is_found_by_clipping() {
        let face = Face {
            a: [0.0, 0.0],
            dir: [1.0, 0.0],
            len_m: 1.0,
            n: [0.0, 1.0],
            depth_m: 0.2,
        };
        // Through, in front, behind, beside, and ending inside
        assert!(face.crossed_by([0.5, 1.0], [0.5, -1.0]));
        assert!(!face.crossed_by([-1.0, 0.1], [2.0, 0.1]));
        assert!(!face.crossed_by([-1.0, -0.3], [2.0, -0.3]));
        assert!(!face.crossed_by([1.1, 1.0], [1.1, -1.0]));
        assert!(face.crossed_by([0.5, 1.0], [0.5, -0.1]));
        assert!(face.crossed_by([-1.0, -0.1], [2.0, -0.1]));
    }

    #[test]
    fn push_out_leaves_a_disc_behind_a_face_where_it_is() {
        // GIVEN the vehicle's centre 0.05 m behind a face seen from the west (inside the
        // solid assumed there) WHEN pushed out THEN it is not moved (the way out might be
        // through the obstacle) and the violation is reported
        let prm = VehicleParams::default();
        let mut c = Clearance::new(params(), &prm);
        c.set_segments(&[wall(0.3)], [0.0, 0.0]);
        let mut x = hover_state([0.0, 0.35, -1.0], 0.0);
        x[ix::ALPHA] = 1.54;
        let before = x;
        assert!(c.push_out(&mut x, 0.3) > 0.0);
        assert_eq!(x, before);
    }

    #[test]
    fn behind_a_face_is_negative_and_beside_it_positive() {
        // GIVEN the vehicle saw the wall (east 0.3, north −2 … 2) from the west
        let prm = VehicleParams::default();
        let mut c = Clearance::new(params(), &prm);
        c.set_segments(&[wall(0.3)], [0.0, 0.0]);
        let mut x = hover_state([0.0, 0.35, -1.0], 0.0);
        x[ix::ALPHA] = std::f64::consts::FRAC_PI_2; // folded: rotors on body x, at east 0.35
                                                    // THEN the disc centres are 0.05 m inside the 0.2 m slab behind the face: h = −0.05
        assert!((c.min_distance(&x) + 0.05).abs() < 1e-9);
        assert!((c.violation(&x) - 0.16).abs() < 1e-9);
        // AND beyond the wall's end (north 2.3 + 0.228 rotor offset), still behind its line,
        // the distance is to the slab's side: 0.3 − 0.228 … continuous across the end normal
        x[ix::PN] = 2.3 + 0.228;
        let beside = c.min_distance(&x);
        assert!((beside - 0.3).abs() < 1e-9, "{beside}");
        x[ix::PN] = 2.0 + 0.228 + 1e-7;
        assert!(c.min_distance(&x).abs() < 1e-6);
    }

    /// Finite-difference check of every row's gradient in (north, east, ψ, α); the number of
    /// (row, direction) pairs checked among rows `from..`.
    fn check_rows_against_fd(c: &mut Clearance, x: &State, from: usize) -> usize {
        let mut rows = vec![None; c.rows_per_stage()];
        c.stage_rows(x, &mut rows);
        let states = [ix::PN, ix::PE, ix::YAW, ix::ALPHA];
        // The same face as row r, evaluated at x shifted along state si by ±h.
        let fd = |r: usize, si: usize, h: f64| {
            let value = |dx: f64| {
                let mut y = *x;
                y[si] += dx;
                let mut out = vec![None; c.rows_per_stage()];
                c.clone().stage_rows(&y, &mut out);
                out[r].map(|w: Row| w.value)
            };
            Some((value(h)? - value(-h)?) / (2.0 * h))
        };
        let mut checked = 0;
        for (r, row) in rows.iter().enumerate() {
            let Some(row) = row else { continue };
            for (g, &si) in states.iter().enumerate() {
                // Two step sizes that disagree mean a kink (or a switch of the nearest-first
                // pick) within reach: skip that direction.
                let (Some(a), Some(b)) = (fd(r, si, 1e-6), fd(r, si, 1e-7)) else {
                    continue;
                };
                if (a - b).abs() > 1e-5 {
                    continue;
                }
                assert!(
                    (a - row.grad[g]).abs() < 1e-5 * (1.0 + a.abs()),
                    "row {r} d/dx{si}: exact {} fd {a}",
                    row.grad[g]
                );
                checked += usize::from(r >= from);
            }
        }
        checked
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
        #[test]
        fn row_gradients_match_finite_differences(
            pn in -1.0f64..1.0, pe in -1.0f64..1.0, yaw in -3.2f64..3.2, alpha in 0.01f64..1.56,
            seg in proptest::array::uniform4(-1.2f64..1.2),
            seg2 in proptest::array::uniform4(-1.2f64..1.2),
        ) {
            let prm = VehicleParams::default();
            // With the body discs and the arms: every kind of row is checked.
            let mut c = Clearance::new(
                ClearanceParams { body_discs: true, arms: true, ..params() },
                &prm,
            );
            let segs = [
                Segment { start_m: [seg[0], seg[1]], end_m: [seg[2], seg[3]], cluster: 0 },
                Segment { start_m: [seg2[0], seg2[1]], end_m: [seg2[2], seg2[3]], cluster: 1 },
            ];
            c.set_segments(&segs, [0.0, 0.0]);
            let mut x = hover_state([pn, pe, -1.0], yaw);
            x[ix::ALPHA] = alpha;
            // Two segments within 2.4 m: at least one row exists and is checked in some
            // direction (the chance that all four directions of all rows sit on kinks is nil).
            proptest::prop_assert!(check_rows_against_fd(&mut c, &x, 0) > 0);
        }
    }

    #[test]
    fn no_segments_no_rows() {
        let prm = VehicleParams::default();
        let mut c = Clearance::new(params(), &prm);
        c.set_segments(&[], [0.0, 0.0]);
        let x = hover_state([0.0, 0.0, -1.0], 0.0);
        let mut rows = vec![Some(Row::default()); c.rows_per_stage()];
        c.stage_rows(&x, &mut rows);
        assert!(rows.iter().all(Option::is_none));
        assert_eq!(c.violation(&x), 0.0);
        assert_eq!(c.plan_clearance_m(&[x, x]), f64::INFINITY);
    }
}
