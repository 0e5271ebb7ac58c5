//! The markers of a flight's top view (goal and its tolerance, start, first contact) and
//! where its legend goes.

use super::colormap::{rgb, Rgb};
use super::flight::TopView;
use super::frame::{circle_en, en, font, star_px, Frame, TopChart, TICK_PX};
use super::{draw_err, PlotError};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

const TOLERANCE: Rgb = [20, 130, 60];
const CONTACT: Rgb = [220, 0, 0];
const GOAL_FILL: Rgb = [250, 190, 20];

/// Goal (star and dashed tolerance circle), start, and the first contact with its label.
///
/// # Errors
/// [`PlotError::Draw`].
pub(super) fn draw_markers<'a, DB: DrawingBackend + 'a>(
    v: &TopView,
    chart: &mut TopChart<'a, DB>,
) -> Result<(), PlotError> {
    // Macros, not closures: each use is at another coordinate type (world or legend px).
    macro_rules! star {
        ($c:expr) => {
            EmptyElement::at($c)
                + Polygon::new(star_px(12.0), rgb(GOAL_FILL).filled())
                + PathElement::new(closed(star_px(12.0)), BLACK.stroke_width(1))
        };
    }
    macro_rules! start {
        ($c:expr) => {
            EmptyElement::at($c)
                + Circle::new((0, 0), 8, WHITE.filled())
                + Circle::new((0, 0), 8, BLACK.stroke_width(2))
                + Circle::new((0, 0), 2, BLACK.filled())
        };
    }
    let red = rgb(CONTACT).stroke_width(4);
    macro_rules! cross {
        ($c:expr) => {
            EmptyElement::at($c) + Cross::new((0, 0), 10, red)
        };
    }
    if let Some(g) = v.goal_ne_m {
        if let Some(r) = v.tolerance_m() {
            let mut pts = circle_en(g, r);
            pts.push(pts[0]);
            let s = rgb(TOLERANCE).stroke_width(2);
            chart
                .draw_series([DashedPathElement::new(pts, 7, 4, s)])
                .map_err(draw_err)?
                .label("goal tolerance")
                .legend(move |(x, y)| EmptyElement::at((x + 12, y)) + Circle::new((0, 0), 7, s));
        }
        chart
            .draw_series([star!(en(g))])
            .map_err(draw_err)?
            .label("goal")
            .legend(|(x, y)| star!((x + 12, y)));
    }
    if let Some(s) = v.start_ne_m {
        chart
            .draw_series([start!(en(s))])
            .map_err(draw_err)?
            .label("start")
            .legend(|(x, y)| start!((x + 12, y)));
    }
    if let Some(c) = &v.contact {
        let red_text = rgb(CONTACT);
        let text = Text::new(c.label.clone(), (16, -30), font(TICK_PX).color(&red_text));
        // A pale box under the label, ~0.6 em a character, so it reads over obstacles.
        let w = (c.label.chars().count() as f64 * 0.6 * f64::from(TICK_PX)) as i32;
        let under = Rectangle::new([(12, -34), (20 + w, -10)], WHITE.mix(0.85).filled());
        chart
            .draw_series([cross!(en(c.p_ne_m)) + under + text])
            .map_err(draw_err)?
            .label("first contact")
            .legend(move |(x, y)| cross!((x + 12, y)));
    }
    Ok(())
}

fn closed(mut v: Vec<(i32, i32)>) -> Vec<(i32, i32)> {
    v.extend(v.first().copied());
    v
}

/// The corner of the plot with the least flight content in it.
pub(super) fn legend_corner(v: &TopView, f: &Frame) -> SeriesLabelPosition {
    let b = f.bounds;
    let [cn, ce] = b.center_ne_m();
    let mut count = [0usize; 4];
    let pts = v
        .flown_ne_m
        .iter()
        .chain(v.start_ne_m.iter())
        .chain(v.goal_ne_m.iter());
    let obstacle_pts = v.obstacles.iter().flatten();
    for p in pts.chain(obstacle_pts) {
        let k = usize::from(p[0] < cn) * 2 + usize::from(p[1] < ce);
        count[k] += 1;
    }
    // 0 upper right, 1 upper left, 2 lower right, 3 lower left.
    match (0..4).min_by_key(|k| count[*k]).unwrap_or(0) {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::LowerLeft,
    }
}
