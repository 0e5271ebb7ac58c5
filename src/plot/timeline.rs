//! The flight over time: joint angle, footprint clearance, speed and solve time, stacked on
//! one time axis, with the first contact as a red line.

use super::colormap::{rgb, Rgb};
use super::frame::{font, LABEL_PX, TICK_PX};
use super::{draw_err, PlotError};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

const LINE: Rgb = [30, 80, 170];
const CONTACT: Rgb = [220, 0, 0];
/// The joint panel's fixed range: the travel [0, π/2] with a little room, rad.
const JOINT_RANGE_RAD: (f64, f64) = (-0.08, 1.65);
/// Clearances beyond this are drawn at it (no obstacle near), m.
const CLEARANCE_CAP_M: f64 = 1.0;

/// Samples of a flight; `t_s`, `joint_rad`, `clearance_m` and `speed_mps` run in step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Timeline {
    /// Time of each sample (one per planner cycle), s.
    pub t_s: Vec<f64>,
    /// Joint angle α, rad.
    pub joint_rad: Vec<f64>,
    /// Footprint clearance to the true obstacles, m (≤ 0: contact; ∞: none near).
    pub clearance_m: Vec<f64>,
    /// Speed |v|, m/s.
    pub speed_mps: Vec<f64>,
    /// Planner solve times `(t_s, ms)` (wall clock).
    pub solve_ms: Vec<(f64, f64)>,
    /// Time of the first contact, marked on every panel, s.
    pub contact_t_s: Option<f64>,
}

struct Panel {
    label: &'static str,
    points: Vec<(f64, f64)>,
    /// A fixed y range (the joint's travel), else one fitted to the points.
    fixed: Option<(f64, f64)>,
    /// A horizontal reference line (the contact threshold of the clearance).
    zero_line: bool,
}

fn finite(t: &[f64], v: &[f64], cap: f64) -> Vec<(f64, f64)> {
    t.iter()
        .zip(v)
        .filter(|(t, v)| t.is_finite() && !v.is_nan())
        .map(|(t, v)| (*t, v.min(cap)))
        .filter(|(_, v)| v.is_finite())
        .collect()
}

/// A y range holding `points` (and 0 with `zero`), padded by 8 %.
fn y_range(points: &[(f64, f64)], zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.1))
        });
    if zero || !lo.is_finite() {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if (hi - lo).is_nan() || hi - lo <= 1e-9 {
        hi = lo + 1.0;
    }
    let pad = 0.08 * (hi - lo);
    (lo - pad, hi + pad)
}

impl Timeline {
    fn t_end(&self) -> f64 {
        let last = self.t_s.last().copied().unwrap_or(0.0);
        let solve = self.solve_ms.last().map_or(0.0, |p| p.0);
        let t = last.max(solve);
        if t.is_finite() && t > 0.0 {
            t
        } else {
            1.0
        }
    }

    fn panels(&self) -> [Panel; 4] {
        let p = |label, points, zero_line| Panel {
            label,
            points,
            fixed: None,
            zero_line,
        };
        let joint = Panel {
            fixed: Some(JOINT_RANGE_RAD),
            ..p(
                "joint angle (rad)",
                finite(&self.t_s, &self.joint_rad, f64::INFINITY),
                false,
            )
        };
        [
            joint,
            p(
                "clearance (m)",
                finite(&self.t_s, &self.clearance_m, CLEARANCE_CAP_M),
                true,
            ),
            p(
                "speed (m/s)",
                finite(&self.t_s, &self.speed_mps, f64::INFINITY),
                false,
            ),
            p(
                "solve (ms)",
                self.solve_ms
                    .iter()
                    .copied()
                    .filter(|(t, v)| t.is_finite() && v.is_finite())
                    .collect(),
                false,
            ),
        ]
    }

    /// Draws the four panels stacked in `area`.
    ///
    /// # Errors
    /// [`PlotError::Draw`].
    pub fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let rows = area.split_evenly((4, 1));
        let t_end = self.t_end();
        for (k, (row, panel)) in rows.iter().zip(self.panels()).enumerate() {
            let last = k == 3;
            let (lo, hi) = panel
                .fixed
                .unwrap_or_else(|| y_range(&panel.points, panel.zero_line));
            let mut chart = ChartBuilder::on(row)
                .margin_top(8)
                .margin_right(24)
                .margin_left(30)
                .x_label_area_size(if last { 52 } else { 22 })
                .y_label_area_size(84)
                .build_cartesian_2d(0.0..t_end, lo..hi)
                .map_err(draw_err)?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(panel.label)
                .axis_desc_style(font(LABEL_PX - 2))
                .label_style(font(TICK_PX - 1))
                .light_line_style(RGBColor(238, 238, 238))
                .bold_line_style(RGBColor(222, 222, 222))
                .y_labels(4)
                .x_labels(8);
            if last {
                mesh.x_desc("time (s)");
            }
            mesh.draw().map_err(draw_err)?;
            if panel.zero_line {
                chart
                    .draw_series([DashedPathElement::new(
                        vec![(0.0, 0.0), (t_end, 0.0)],
                        6,
                        4,
                        BLACK.mix(0.6).stroke_width(1),
                    )])
                    .map_err(draw_err)?;
            }
            chart
                .draw_series([PathElement::new(panel.points, rgb(LINE).stroke_width(2))])
                .map_err(draw_err)?;
            if let Some(t) = self.contact_t_s.filter(|t| t.is_finite()) {
                chart
                    .draw_series([PathElement::new(
                        vec![(t, lo), (t, hi)],
                        rgb(CONTACT).stroke_width(2),
                    )])
                    .map_err(draw_err)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_the_data_and_zero_and_survive_nothing() {
        let (lo, hi) = y_range(&[(0.0, 0.2), (1.0, 0.5)], true);
        assert!(lo < 0.0 && hi > 0.5);
        let (lo, hi) = y_range(&[], false);
        assert!(lo < hi);
        let pts = finite(&[0.0, 1.0, 2.0], &[f64::INFINITY, f64::NAN, 0.3], 1.0);
        assert_eq!(pts, vec![(0.0, 1.0), (2.0, 0.3)], "∞ capped, NaN dropped");
    }
}
