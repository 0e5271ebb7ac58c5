//! Seeded random forests: scenarios the planner has never seen, for testing it on the general
//! case rather than on the bundled worlds. Cylindrical pillars are drawn one at a time,
//! uniformly in a box between a start and a goal 7 m apart, and kept only where every gap to
//! the pillars already placed is at least the minimum; the start and the goal keep a clear
//! disc around them. Pure: the text of a scenario file (`config/scenarios/README.md`'s schema).

use super::rng::Rng;
use std::fmt::Write;

/// What a forest is drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForestSpec {
    /// Every draw follows from it.
    pub seed: u64,
    /// Number of pillars.
    pub pillars: usize,
    /// The smallest free gap between two pillars' surfaces, m.
    pub min_gap_m: f64,
    /// Pillar radii are uniform in this range, m.
    pub radius_m: [f64; 2],
}

impl Default for ForestSpec {
    /// 14 pillars of radius 0.08–0.2 m, every gap at least 0.30 m: the family of the bundled
    /// `forest_5` (a 0.30 m gap passes only folded, 0.16 m wide, with margin).
    fn default() -> Self {
        Self {
            seed: 1,
            pillars: 14,
            min_gap_m: 0.30,
            radius_m: [0.08, 0.2],
        }
    }
}

/// Start (north, east), m; the goal is 7 m north of it.
const START_M: [f64; 2] = [0.0, 0.0];
const GOAL_M: [f64; 2] = [7.0, 0.0];
/// Pillar centres are drawn in north × east = [1, 6] × [−1.5, 1.5] m.
const NORTH_M: [f64; 2] = [1.0, 6.0];
const EAST_M: [f64; 2] = [-1.5, 1.5];
/// No pillar surface within this of the start or the goal, m.
const CLEAR_AROUND_M: f64 = 0.6;
/// Draws per pillar before the spec is declared impossible.
const TRIES_PER_PILLAR: usize = 20_000;

/// Why no forest could be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ForestError {
    /// A field of the spec is out of range.
    #[error("{0}")]
    Invalid(String),
    /// The pillars did not fit with the gap asked for.
    #[error("only {placed} of {asked} pillars fit with every gap >= {gap} m in {tries} draws; ask for fewer pillars or a smaller gap")]
    Crowded {
        /// Pillars placed.
        placed: usize,
        /// Pillars asked for.
        asked: usize,
        /// The gap asked for, m.
        gap: f64,
        /// Draws made.
        tries: usize,
    },
}

/// One pillar: centre (north, east) and radius, m.
pub type Pillar = ([f64; 2], f64);

/// The pillars of `spec`'s forest.
///
/// # Errors
/// A spec out of range, or more pillars than fit with its gap.
pub fn pillars(spec: &ForestSpec) -> Result<Vec<Pillar>, ForestError> {
    let [r_lo, r_hi] = spec.radius_m;
    if !(r_lo.is_finite() && r_hi.is_finite() && r_lo > 0.0 && r_lo <= r_hi && r_hi <= 1.0) {
        return Err(ForestError::Invalid(format!(
            "radius range {r_lo}..{r_hi} m: need 0 < low <= high <= 1"
        )));
    }
    if !(spec.min_gap_m.is_finite() && (0.0..=3.0).contains(&spec.min_gap_m)) {
        return Err(ForestError::Invalid(format!(
            "minimum gap {} m: need 0 to 3",
            spec.min_gap_m
        )));
    }
    if !(1..=200).contains(&spec.pillars) {
        return Err(ForestError::Invalid(format!(
            "{} pillars: need 1 to 200",
            spec.pillars
        )));
    }
    let mut rng = Rng::new(spec.seed);
    let mut out: Vec<Pillar> = Vec::with_capacity(spec.pillars);
    let mut tries = 0;
    let budget = TRIES_PER_PILLAR * spec.pillars;
    while out.len() < spec.pillars {
        if tries == budget {
            return Err(ForestError::Crowded {
                placed: out.len(),
                asked: spec.pillars,
                gap: spec.min_gap_m,
                tries,
            });
        }
        tries += 1;
        // Drawn to the millimetre, as the file is written, so the file keeps every gap.
        let mm = |v: f64| (v * 1000.0).round() / 1000.0;
        let r = mm(r_lo + (r_hi - r_lo) * rng.uniform()).clamp(r_lo, r_hi);
        let c = [
            mm(NORTH_M[0] + (NORTH_M[1] - NORTH_M[0]) * rng.uniform()),
            mm(EAST_M[0] + (EAST_M[1] - EAST_M[0]) * rng.uniform()),
        ];
        let gap_ok = out
            .iter()
            .all(|(q, rq)| dist(c, *q) - r - rq >= spec.min_gap_m);
        let ends_clear = [START_M, GOAL_M]
            .iter()
            .all(|e| dist(c, *e) - r >= CLEAR_AROUND_M);
        if gap_ok && ends_clear {
            out.push((c, r));
        }
    }
    Ok(out)
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The scenario file of `spec`'s forest, named `forest_<seed>`.
///
/// # Errors
/// As [`pillars`].
pub fn scenario_toml(spec: &ForestSpec) -> Result<String, ForestError> {
    let ps = pillars(spec)?;
    let what = format!(
        "Seeded random forest of {} pillars, every gap at least {:.2} m (seed {})",
        spec.pillars, spec.min_gap_m, spec.seed
    );
    let mut t = String::new();
    // Writing to a String cannot fail.
    let _ = write!(
        t,
        "# {what}\n# Source: generated by `morphoplan forest --seed {seed} --pillars {n} --min-gap {gap} --radius {r0},{r1}`\n\n\
         name = \"forest_{seed}\"\ndescription = \"{what}\"\nduration_s = 80.0\n\n\
         [start]\nposition_m = [{s0:.1}, {s1:.1}]\naltitude_m = 1.2\nyaw_rad = 0.0\n\n\
         [goal]\nposition_m = [{g0:.1}, {g1:.1}]\naltitude_m = 1.2\ntolerance_m = 0.3\n\n\
         [reference]\n# Waypoints [north, east, altitude] in metres, flown in order from the start.\n\
         waypoints_m = [\n  [{s0:.1}, {s1:.1}, 1.2],\n  [{g0:.1}, {g1:.1}, 1.2],\n]\n\n\
         [expect]\n# What a correct planner achieves here.\nreach_goal = true\n",
        seed = spec.seed,
        n = spec.pillars,
        gap = spec.min_gap_m,
        r0 = spec.radius_m[0],
        r1 = spec.radius_m[1],
        s0 = START_M[0],
        s1 = START_M[1],
        g0 = GOAL_M[0],
        g1 = GOAL_M[1],
    );
    for (c, r) in ps {
        let _ = write!(
            t,
            "\n[[obstacles]]\nshape = \"cylinder\"\ncenter_m = [{:.3}, {:.3}]\nradius_m = {:.3}\nheight_m = [0.0, 3.0]\n",
            c[0], c[1], r
        );
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Shape, World};
    use std::path::Path;

    fn world(spec: &ForestSpec) -> World {
        World::from_toml_str(&scenario_toml(spec).unwrap(), Path::new("forest.toml")).unwrap()
    }

    #[test]
    fn a_forest_is_a_valid_scenario_with_every_gap_and_clearance_it_promises() {
        for seed in 1..=20 {
            let spec = ForestSpec {
                seed,
                ..ForestSpec::default()
            };
            let w = world(&spec);
            let cyl: Vec<([f64; 2], f64)> = w
                .obstacles
                .iter()
                .map(|o| match o.shape {
                    Shape::Cylinder { center_m, radius_m } => (center_m, radius_m),
                    ref other => panic!("not a cylinder: {other:?}"),
                })
                .collect();
            assert_eq!(cyl.len(), 14);
            for (i, (c, r)) in cyl.iter().enumerate() {
                assert!((0.08..=0.2).contains(r), "{r}");
                for (q, rq) in &cyl[..i] {
                    assert!(dist(*c, *q) - r - rq >= 0.30 - 1e-9, "seed {seed}");
                }
                for e in [START_M, GOAL_M] {
                    assert!(dist(*c, e) - r >= CLEAR_AROUND_M - 1e-9);
                }
            }
            assert_eq!(w.expect.reach_goal, Some(true));
        }
    }

    #[test]
    fn the_same_seed_draws_the_same_forest_and_another_seed_another() {
        let a = ForestSpec::default();
        let b = ForestSpec { seed: 2, ..a };
        assert_eq!(scenario_toml(&a), scenario_toml(&a));
        assert_ne!(pillars(&a).unwrap(), pillars(&b).unwrap());
    }

    #[test]
    fn a_forest_that_cannot_fit_is_refused_not_looped_on() {
        let spec = ForestSpec {
            pillars: 200,
            min_gap_m: 1.0,
            ..ForestSpec::default()
        };
        match pillars(&spec) {
            Err(ForestError::Crowded { placed, asked, .. }) => {
                assert!(placed < asked && asked == 200)
            }
            other => panic!("{other:?}"),
        }
        for bad in [
            ForestSpec {
                pillars: 0,
                ..ForestSpec::default()
            },
            ForestSpec {
                min_gap_m: f64::NAN,
                ..ForestSpec::default()
            },
            ForestSpec {
                radius_m: [0.3, 0.1],
                ..ForestSpec::default()
            },
        ] {
            assert!(
                matches!(pillars(&bad), Err(ForestError::Invalid(_))),
                "{bad:?}"
            );
        }
    }
}
