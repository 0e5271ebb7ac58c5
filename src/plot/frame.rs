//! The equal-aspect top-view chart (east right, north up, 1 m the same number of pixels both
//! ways), the vertical colour bar beside it, and shared markers and styles.

use super::colormap::{rgb, ColorMap};
use super::view::Bounds;
use super::{draw_err, fonts, PlotError};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The chart type of a top view: x east, y north, m.
pub type TopChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Title text, px.
pub const TITLE_PX: u32 = 26;
/// Axis titles and legend, px.
pub const LABEL_PX: u32 = 19;
/// Tick labels, px.
pub const TICK_PX: u32 = 16;
/// Room for the tick labels and axis title below a chart …
pub const X_LABELS_PX: u32 = 58;
/// … and left of it, px.
pub const Y_LABELS_PX: u32 = 78;
/// Width of a colour bar, px.
const BAR_W_PX: u32 = 24;
/// Room a colour bar with its labels and caption takes at the right, px.
pub const BAR_ROOM_PX: u32 = 130;
const PAD_PX: u32 = 14;

/// The font at `px` (the embedded DejaVu Sans).
pub fn font(px: u32) -> TextStyle<'static> {
    (fonts::FAMILY, px).into_font().into()
}

/// Where the plotting area of a top view sits in its drawing area, px, and what it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The region shown, m.
    pub bounds: Bounds,
    /// Plotting area `[x0, y0, x1, y1]` in the drawing area's pixels.
    pub plot_px: [i32; 4],
}

impl Frame {
    /// The largest equal-aspect plotting area for `bounds` in an area `size` px, leaving
    /// room for labels (left, bottom) and `right_px` at the right; with `fill` the bounds are
    /// grown to the area's shape (more world, never less), else the area shrinks to them.
    pub fn place(size: (u32, u32), bounds: Bounds, right_px: u32, fill: bool) -> Self {
        let (w, h) = (f64::from(size.0), f64::from(size.1));
        let (x0, y0) = (f64::from(PAD_PX + Y_LABELS_PX), f64::from(PAD_PX));
        let aw = (w - x0 - f64::from(right_px + PAD_PX)).max(1.0);
        let ah = (h - y0 - f64::from(X_LABELS_PX + PAD_PX)).max(1.0);
        let mut b = bounds.sanitized();
        if fill {
            b = b.grown_to_aspect(aw / ah);
        }
        let (de, dn) = (b.east_m[1] - b.east_m[0], b.north_m[1] - b.north_m[0]);
        let s = (aw / de).min(ah / dn);
        let (pw, ph) = ((de * s).min(aw), (dn * s).min(ah));
        let (px0, py0) = (x0 + 0.5 * (aw - pw), y0 + 0.5 * (ah - ph));
        Self {
            bounds: b,
            plot_px: [
                px0.round() as i32,
                py0.round() as i32,
                (px0 + pw).round() as i32,
                (py0 + ph).round() as i32,
            ],
        }
    }

    /// Pixel of world point `[north, east]` (the linear map plotters applies), for tests.
    pub fn to_px(&self, p_ne_m: [f64; 2]) -> (i32, i32) {
        let [x0, y0, x1, y1] = self.plot_px.map(f64::from);
        let b = &self.bounds;
        let fx = (p_ne_m[1] - b.east_m[0]) / (b.east_m[1] - b.east_m[0]);
        let fy = (b.north_m[1] - p_ne_m[0]) / (b.north_m[1] - b.north_m[0]);
        (
            (x0 + fx * (x1 - x0)).round() as i32,
            (y0 + fy * (y1 - y0)).round() as i32,
        )
    }

    /// The chart whose plotting area is exactly [`Self::plot_px`] of `area`, with its mesh.
    ///
    /// # Errors
    /// [`PlotError::Draw`].
    pub fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> Result<TopChart<'a, DB>, PlotError> {
        let (w, h) = area.dim_in_pixel();
        let [x0, y0, x1, y1] = self.plot_px;
        let b = &self.bounds;
        let mut chart = ChartBuilder::on(area)
            .margin_left((x0 - Y_LABELS_PX as i32).max(0))
            .margin_top(y0.max(0))
            .margin_right((w as i32 - x1).max(0))
            .margin_bottom((h as i32 - y1 - X_LABELS_PX as i32).max(0))
            .x_label_area_size(X_LABELS_PX)
            .y_label_area_size(Y_LABELS_PX)
            .build_cartesian_2d(b.east_m[0]..b.east_m[1], b.north_m[0]..b.north_m[1])
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("east (m)")
            .y_desc("north (m)")
            .axis_desc_style(font(LABEL_PX))
            .label_style(font(TICK_PX))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(222, 222, 222))
            .x_labels(8)
            .y_labels(8)
            .draw()
            .map_err(draw_err)?;
        Ok(chart)
    }
}

/// A vertical colour bar for `range` on `map`, beside the plotting area `plot_px` of `area`
/// (low at the bottom), with ticks and `caption`.
///
/// # Errors
/// [`PlotError::Draw`].
pub fn colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot_px: [i32; 4],
    map: ColorMap,
    range: (f64, f64),
    caption: &str,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let (lo, hi) = if range.0.is_finite() && range.1.is_finite() && range.1 > range.0 {
        range
    } else {
        (0.0, 1.0)
    };
    let x0 = plot_px[2] + 24;
    let mut bar = ChartBuilder::on(area)
        .margin_left(x0.max(0))
        .margin_right((w as i32 - x0 - BAR_W_PX as i32 - 90).max(0))
        .margin_top(plot_px[1].max(0))
        .margin_bottom((h as i32 - plot_px[3]).max(0))
        .right_y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(draw_err)?;
    bar.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .disable_y_mesh()
        .y_desc(caption)
        .axis_desc_style(font(LABEL_PX))
        .label_style(font(TICK_PX))
        .y_labels(6)
        .draw()
        .map_err(draw_err)?;
    let n = 128;
    let step = (hi - lo) / f64::from(n);
    bar.draw_series((0..n).map(|i| {
        let v0 = lo + f64::from(i) * step;
        let c = rgb(map.at((f64::from(i) + 0.5) / f64::from(n)));
        Rectangle::new([(0.0, v0), (1.0, v0 + step)], c.filled())
    }))
    .map_err(draw_err)?;
    Ok(())
}

/// Height of the title strip at the top of a figure, px.
pub const TITLE_AREA_PX: u32 = 46;

/// Draws `title` centred in the top strip of `root` (in the largest size that fits) and
/// returns the area below it.
///
/// # Errors
/// [`PlotError::Draw`].
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    let (w, _) = root.dim_in_pixel();
    let (top, rest) = root.split_vertically(TITLE_AREA_PX);
    let px = [TITLE_PX, 22, 18, 15, 12]
        .into_iter()
        .find(|px| {
            top.estimate_text_size(title, &font(*px))
                .is_ok_and(|(tw, _)| tw + 2 * PAD_PX <= w)
        })
        .unwrap_or(12);
    let style = font(px).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Center,
    ));
    top.draw(&Text::new(
        title,
        ((w / 2) as i32, (TITLE_AREA_PX / 2) as i32),
        style,
    ))
    .map_err(draw_err)?;
    Ok(rest)
}

/// The points of a circle of radius `r_m` about `c` (east, north), for world-sized discs.
pub fn circle_en(c_ne_m: [f64; 2], r_m: f64) -> Vec<(f64, f64)> {
    (0..32)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 32.0;
            (c_ne_m[1] + r_m * a.cos(), c_ne_m[0] + r_m * a.sin())
        })
        .collect()
}

/// `[north, east]` as the chart's `(x = east, y = north)`.
pub fn en(p_ne_m: [f64; 2]) -> (f64, f64) {
    (p_ne_m[1], p_ne_m[0])
}

/// The five-pointed star's outline, px offsets for an outer radius `r`.
pub fn star_px(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let rr = if k % 2 == 0 { r } else { 0.45 * r };
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(k) / 5.0;
            ((rr * a.cos()).round() as i32, (rr * a.sin()).round() as i32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_keeps_one_scale_for_both_axes() {
        let b = Bounds {
            north_m: [0.0, 2.0],
            east_m: [10.0, 14.0],
        };
        let f = Frame::place((1000, 700), b, 0, false);
        let [x0, y0, x1, y1] = f.plot_px;
        let (sx, sy) = (f64::from(x1 - x0) / 4.0, f64::from(y1 - y0) / 2.0);
        assert!((sx - sy).abs() < 1.0, "{sx} vs {sy} px/m");
        // North up, east right.
        let (a, n) = (f.to_px([1.0, 12.0]), f.to_px([1.5, 12.0]));
        assert!(n.1 < a.1 && n.0 == a.0);
        assert!(f.to_px([1.0, 12.5]).0 > a.0);
        // Filling the page grows the bounds, never shrinks them.
        let g = Frame::place((1000, 700), b, 0, true);
        assert!(g.bounds.north_m[0] <= 0.0 && g.bounds.north_m[1] >= 2.0);
        assert!(g.bounds.east_m[0] <= 10.0 && g.bounds.east_m[1] >= 14.0);
    }
}
