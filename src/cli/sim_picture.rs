//! `sim --png OUT.png|OUT.svg`: the flight figure (top view framed on the flight, the first
//! contact marked, and joint angle, clearance, speed and solve time over time).

use anyhow::Result;
use morphoplan::model::{ix, VehicleParams};
use morphoplan::pipeline::Cycle;
use morphoplan::plot::{self, ContactMark, Timeline, TopView};
use morphoplan::sim::metrics::footprint_clearance_m;
use morphoplan::sim::runner::SimResult;
use morphoplan::sim::World;
use std::path::Path;

/// Adds one planner cycle to the timeline: the state's joint angle, footprint clearance to
/// the true world and speed, and the solve time.
pub fn sample(tl: &mut Timeline, world: &World, prm: &VehicleParams, e: &Cycle) {
    let x = &e.state;
    tl.t_s.push(e.t_s);
    tl.joint_rad.push(x[ix::ALPHA]);
    tl.clearance_m.push(footprint_clearance_m(world, prm, x));
    tl.speed_mps
        .push(x[ix::VN].hypot(x[ix::VE]).hypot(x[ix::VD]));
    if let Ok(o) = &e.output {
        tl.solve_ms.push((e.t_s, o.timings.total_ms));
    }
}

/// Writes the figure of a finished run to `path` (PNG or SVG by its extension).
///
/// # Errors
/// An unknown extension or an unwritable file, naming it.
pub fn picture(world: &World, res: &SimResult, mut timeline: Timeline, path: &Path) -> Result<()> {
    let m = &res.metrics;
    let alt = world.start.altitude_m;
    timeline.contact_t_s = m.first_contact.as_ref().map(|c| c.t_s);
    let contact = m.first_contact.as_ref().map(|c| ContactMark {
        p_ne_m: c.p_ne_m,
        label: format!("{} at {:.1} s, {:.3} m deep", c.part, c.t_s, c.depth_m),
    });
    let view = TopView {
        title: format!(
            "{}: {} (reduction factor {})",
            world.name,
            if m.success { "success" } else { "failure" },
            if m.crf { "on" } else { "off" }
        ),
        obstacles: world
            .obstacles
            .iter()
            .filter_map(|o| o.outline_at(alt))
            .collect(),
        reference_ne_m: world
            .reference
            .waypoints_m
            .iter()
            .map(|w| [w[0], w[1]])
            .collect(),
        flown_ne_m: res.trace.path_ne_m.clone(),
        footprints: res.trace.footprints.clone(),
        start_ne_m: Some(world.start.position_m),
        goal_ne_m: Some(world.goal.position_m),
        goal_tolerance_m: world.goal.tolerance_m,
        contact,
        timeline: Some(timeline),
        size_px: [1600, 800],
        ..TopView::default()
    };
    plot::save(&view, path)?;
    Ok(())
}
