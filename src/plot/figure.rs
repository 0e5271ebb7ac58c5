//! A figure frame: title, an equal-aspect plot area in metres with ticked axes, an optional
//! colour bar at its right and a legend inside it.
//!
//! The plot area is a top view of the NED world ([`TopViewMap`]: north up, east right), so
//! the horizontal axis is "east (m)" and the vertical axis "north (m)". Use: [`Figure::new`],
//! draw the content through [`Figure::plot`] (clipped to the plot area) in pixels given by
//! [`Figure::map`], then [`Figure::finish`] adds frame, ticks, labels, legend and colour bar.

use super::canvas::{Image, PxRect, Rgb, BLACK, WHITE};
use super::font::{draw_text, draw_text_up, text_width_px, HAlign, TextStyle, VAlign, CAP_H};
use super::legend::{draw_colorbar, draw_legend, ColorBar, LegendEntry, COLORBAR_W_PX};
use super::shape::Shape;
use super::view::{Bounds, TopViewMap};

/// Text scale of labels and the largest of the title (smaller when it would not fit).
pub const LABEL_SCALE: u32 = 2;
pub const TITLE_SCALE: u32 = 3;
/// Background of the page and of the plot area, and the colour of grid lines.
pub const PAGE: Rgb = WHITE;
pub const GRID: Rgb = [228, 228, 228];

const TICK_PX: f64 = 6.0;
const PAD_PX: f64 = 14.0;
/// Smallest spacing between axis ticks and between colour-bar ticks, px.
const AXIS_TICK_SPACING_PX: f64 = 70.0;
pub(crate) const BAR_TICK_SPACING_PX: f64 = 70.0;

/// What a figure shows: a title, its size, the world region and an optional colour bar.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSpec {
    pub title: String,
    /// Image `[width, height]`, px.
    pub size_px: [u32; 2],
    /// The world region the plot area shows (fitted with equal aspect, never cropped).
    pub bounds: Bounds,
    pub colorbar: Option<ColorBar>,
    /// Grow `bounds` to the shape of the available plot area so the plot fills the page
    /// (shows more world, never less); otherwise the plot area is shrunk to `bounds`.
    pub fill_page: bool,
}

/// A figure being drawn.
#[derive(Debug, Clone)]
pub struct Figure {
    image: Image,
    map: TopViewMap,
    plot: PxRect,
    bounds: Bounds,
    title: String,
    colorbar: Option<ColorBar>,
}

impl Figure {
    /// Lay out the page for `spec` and paint the background and the grid.
    pub fn new(spec: &FigureSpec) -> Self {
        let image = Image::new(spec.size_px[0], spec.size_px[1], PAGE);
        let (plot, map, bounds) = layout(&image, spec);
        let mut fig = Self {
            image,
            map,
            plot,
            bounds,
            title: spec.title.clone(),
            colorbar: spec.colorbar.clone(),
        };
        fig.draw_grid();
        fig
    }

    /// The world → pixel map of the plot area.
    pub fn map(&self) -> &TopViewMap {
        &self.map
    }

    /// The plot area, px.
    pub fn plot_rect(&self) -> PxRect {
        self.plot
    }

    /// The image, clipped to the plot area, for drawing content.
    pub fn plot(&mut self) -> &mut Image {
        self.image.set_clip(Some(self.plot));
        &mut self.image
    }

    /// Add frame, ticks, axis titles, title, the legend (if `legend` is not empty) and the
    /// colour bar, and return the picture.
    pub fn finish(mut self, legend: &[LegendEntry]) -> Image {
        let plot = self.plot;
        draw_legend(self.plot(), plot, legend);
        self.image.set_clip(None);
        self.draw_frame_and_ticks();
        self.draw_titles();
        if let Some(bar) = &self.colorbar {
            let r = colorbar_rect(self.plot);
            draw_colorbar(&mut self.image, r, bar);
        }
        self.image
    }

    fn draw_grid(&mut self) {
        let (p, m, b) = (self.plot, self.map, self.bounds);
        let mut s = Shape::new();
        for e in ticks(b.east_m, axis_step(m.px_per_m)) {
            let x = m.to_px([0.0, e])[0];
            s.segment([x, p.y0], [x, p.y1], 1.0);
        }
        for n in ticks(b.north_m, axis_step(m.px_per_m)) {
            let y = m.to_px([n, 0.0])[1];
            s.segment([p.x0, y], [p.x1, y], 1.0);
        }
        self.plot().fill(&s, GRID, 1.0);
    }

    fn draw_frame_and_ticks(&mut self) {
        let (p, m, b) = (self.plot, self.map, self.bounds);
        let step = axis_step(m.px_per_m);
        let mut s = Shape::new();
        let frame =
            |x0: f64, y0: f64, x1: f64, y1: f64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
        s.contours(vec![
            frame(p.x0 - 1.0, p.y0 - 1.0, p.x1 + 1.0, p.y1 + 1.0),
            frame(p.x0, p.y0, p.x1, p.y1),
        ]);
        let style = label_style(HAlign::Center, VAlign::Top);
        for e in ticks(b.east_m, step) {
            let x = m.to_px([0.0, e])[0];
            s.segment([x, p.y1], [x, p.y1 + TICK_PX], 1.5);
            draw_text(
                &mut self.image,
                &tick_label(e, step),
                [x, p.y1 + TICK_PX + 5.0],
                &style,
            );
        }
        let style = label_style(HAlign::Right, VAlign::Middle);
        for n in ticks(b.north_m, step) {
            let y = m.to_px([n, 0.0])[1];
            s.segment([p.x0 - TICK_PX, y], [p.x0, y], 1.5);
            draw_text(
                &mut self.image,
                &tick_label(n, step),
                [p.x0 - TICK_PX - 5.0, y],
                &style,
            );
        }
        self.image.fill(&s, BLACK, 1.0);
    }

    fn draw_titles(&mut self) {
        let p = self.plot;
        let cap = f64::from(CAP_H * LABEL_SCALE);
        let cx = 0.5 * (p.x0 + p.x1);
        let below = p.y1 + TICK_PX + 5.0 + cap + 12.0;
        draw_text(
            &mut self.image,
            "east (m)",
            [cx, below],
            &label_style(HAlign::Center, VAlign::Top),
        );
        let x = p.x0 - TICK_PX - 5.0 - north_label_w(&self.bounds, &self.map) - 12.0 - 0.5 * cap;
        draw_text_up(
            &mut self.image,
            "north (m)",
            [x, 0.5 * (p.y0 + p.y1)],
            LABEL_SCALE,
            BLACK,
        );
        let (w, scale) = (
            f64::from(self.image.width()),
            title_scale(&self.title, self.image.width()),
        );
        let half = 0.5 * f64::from(text_width_px(&self.title, scale));
        // Centred over the plot, shifted as needed to stay on the page.
        let x = cx.min(w - PAD_PX - half).max(PAD_PX + half);
        let style = TextStyle {
            scale,
            color: BLACK,
            h: HAlign::Center,
            v: VAlign::Bottom,
        };
        draw_text(&mut self.image, &self.title, [x, p.y0 - 14.0], &style);
    }
}

/// The largest title scale (3, 2, 1) at which `title` fits a page `page_w_px` wide.
fn title_scale(title: &str, page_w_px: u32) -> u32 {
    let room = page_w_px.saturating_sub(2 * PAD_PX as u32);
    (1..=TITLE_SCALE)
        .rev()
        .find(|s| text_width_px(title, *s) <= room)
        .unwrap_or(1)
}

fn label_style(h: HAlign, v: VAlign) -> TextStyle {
    TextStyle {
        scale: LABEL_SCALE,
        color: BLACK,
        h,
        v,
    }
}

/// Place the plot area: margins for labels and colour bar, the largest equal-aspect box for
/// the bounds (grown to the area first with `fill_page`), and the group (labels, box,
/// colour bar) centred on the page. Returns the area, its map and the bounds it shows.
fn layout(img: &Image, spec: &FigureSpec) -> (PxRect, TopViewMap, Bounds) {
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let cap = f64::from(CAP_H * LABEL_SCALE);
    let top = if spec.title.is_empty() {
        PAD_PX
    } else {
        2.0 * PAD_PX + f64::from(CAP_H * title_scale(&spec.title, img.width()))
    };
    let bottom = TICK_PX + 5.0 + cap + 12.0 + cap + PAD_PX;
    let right = spec
        .colorbar
        .as_ref()
        .map_or(PAD_PX + 10.0, |b| colorbar_margin(b, h - top - bottom));
    let place = |label_w: f64| {
        let left = PAD_PX + cap + 12.0 + label_w + 5.0 + TICK_PX;
        let avail = PxRect {
            x0: left,
            y0: top,
            x1: (w - right).max(left + 1.0),
            y1: (h - bottom).max(top + 1.0),
        };
        let mut b = spec.bounds.sanitized();
        if spec.fill_page {
            b = b.grown_to_aspect(avail.width() / avail.height());
        }
        let m = TopViewMap::fit(&b, avail);
        let (bw, bh) = (
            m.len_px(b.east_m[1] - b.east_m[0]),
            m.len_px(b.north_m[1] - b.north_m[0]),
        );
        let x0 = (0.5 * (w - (left + bw + right))).max(0.0) + left;
        let y0 = top + 0.5 * (avail.height() - bh).max(0.0);
        let plot = PxRect {
            x0: x0.round(),
            y0: y0.round(),
            x1: (x0 + bw).round(),
            y1: (y0 + bh).round(),
        };
        (plot, TopViewMap::fit(&b, plot), b)
    };
    // Two passes: the north labels' width depends on the scale the first pass finds.
    let (_, m, b) = place(f64::from(text_width_px("-0.0", LABEL_SCALE)));
    place(north_label_w(&b, &m))
}

/// Widest north tick label, px.
fn north_label_w(bounds: &Bounds, m: &TopViewMap) -> f64 {
    let step = axis_step(m.px_per_m);
    let w = ticks(bounds.north_m, step)
        .map(|n| text_width_px(&tick_label(n, step), LABEL_SCALE))
        .max();
    f64::from(w.unwrap_or(0))
}

/// Room right of the plot for a colour bar of height `bar_h_px`, px.
fn colorbar_margin(bar: &ColorBar, bar_h_px: f64) -> f64 {
    let (lo, hi) = bar.range;
    let step = nice_step(BAR_TICK_SPACING_PX * (hi - lo) / bar_h_px.max(1.0));
    let w = ticks([lo, hi], step)
        .map(|v| text_width_px(&tick_label(v, step), LABEL_SCALE))
        .max();
    24.0 + COLORBAR_W_PX
        + TICK_PX
        + 5.0
        + f64::from(w.unwrap_or(0))
        + 12.0
        + f64::from(CAP_H * LABEL_SCALE)
        + PAD_PX
}

/// The colour bar's rectangle beside the plot area `p`.
fn colorbar_rect(p: PxRect) -> PxRect {
    PxRect {
        x0: p.x1 + 24.0,
        y0: p.y0,
        x1: p.x1 + 24.0 + COLORBAR_W_PX,
        y1: p.y1,
    }
}

/// Axis tick step for a scale of `px_per_m`, m.
fn axis_step(px_per_m: f64) -> f64 {
    nice_step(AXIS_TICK_SPACING_PX / px_per_m)
}

/// The smallest "nice" step ≥ `raw`: 1, 2 or 5 times a power of ten (… 0.1, 0.2, 0.5, 1, 2,
/// 5 …). Non-finite or non-positive `raw` gives 1.
pub fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * decade)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade)
}

/// The multiples of `step` inside `range` (at most 1000 of them).
pub fn ticks(range: [f64; 2], step: f64) -> impl Iterator<Item = f64> {
    let ok = range[0].is_finite() && range[1].is_finite() && step.is_finite() && step > 0.0;
    let (k0, k1) = if ok {
        (
            (range[0] / step - 1e-9).ceil() as i64,
            (range[1] / step + 1e-9).floor() as i64,
        )
    } else {
        (0, -1)
    };
    (k0..=k1.min(k0.saturating_add(999))).map(move |k| k as f64 * step)
}

/// A tick value printed with as many decimals as `step` needs (0.5 → "1.5", 2 → "4").
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = if step >= 1.0 || !step.is_finite() {
        0
    } else {
        (-step.log10() - 1e-9).ceil() as usize
    };
    let v = if value.abs() < 1e-9 * step.abs() {
        0.0
    } else {
        value
    };
    format!("{v:.prec$}", prec = decimals.min(9))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_are_1_2_5_decades() {
        assert_eq!(nice_step(0.07), 0.1);
        assert_eq!(nice_step(0.11), 0.2);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(0.5), 0.5);
        assert_eq!(nice_step(1.2), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(6.0), 10.0);
        assert_eq!(nice_step(f64::NAN), 1.0);
    }

    #[test]
    fn ticks_and_labels() {
        let t: Vec<String> = ticks([-0.3, 1.05], 0.5)
            .map(|v| tick_label(v, 0.5))
            .collect();
        assert_eq!(t, ["0.0", "0.5", "1.0"]);
        let t: Vec<String> = ticks([-4.0, 4.0], 2.0)
            .map(|v| tick_label(v, 2.0))
            .collect();
        assert_eq!(t, ["-4", "-2", "0", "2", "4"]);
        assert_eq!(tick_label(0.15, 0.05), "0.15");
        assert_eq!(ticks([0.0, f64::INFINITY], 1.0).count(), 0);
        assert_eq!(ticks([0.0, 1e12], 1.0).count(), 1000);
    }

    #[test]
    fn plot_area_has_equal_aspect_and_fits_the_page() {
        // 4 m east × 2 m north: the box must be twice as wide as tall.
        let spec = FigureSpec {
            title: "t".into(),
            size_px: [800, 600],
            bounds: Bounds {
                north_m: [0.0, 2.0],
                east_m: [0.0, 4.0],
            },
            colorbar: None,
            fill_page: false,
        };
        let fig = Figure::new(&spec);
        let p = fig.plot_rect();
        assert!((p.width() - 2.0 * p.height()).abs() <= 2.0, "{p:?}");
        assert!(
            p.x0 > 0.0 && p.y0 > 0.0 && p.x1 < 800.0 && p.y1 < 600.0,
            "{p:?}"
        );
        let img = fig.finish(&[]);
        assert_eq!((img.width(), img.height()), (800, 600));
    }
}
