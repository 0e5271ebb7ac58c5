//! Legend box, vertical colour bar and the shared marker symbols, in pixel coordinates.

use super::canvas::{Image, PxRect, Rgb, BLACK, WHITE};
use super::colormap::{normalize, ColorMap};
use super::figure::{nice_step, tick_label, ticks, BAR_TICK_SPACING_PX, GRID, LABEL_SCALE, PAGE};
use super::font::{draw_text, draw_text_up, text_width_px, HAlign, TextStyle, VAlign, CAP_H};
use super::shape::Shape;

/// Width of the colour bar, px.
pub const COLORBAR_W_PX: f64 = 22.0;
/// Fill of the goal star.
pub const GOAL_FILL: Rgb = [250, 190, 20];

const ROW_PX: f64 = 26.0;
const SYMBOL_W_PX: f64 = 36.0;
const PAD_PX: f64 = 10.0;

/// A colour scale: `range = (low, high)` in the caption's unit maps onto `map`'s bottom → top.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorBar {
    pub map: ColorMap,
    pub range: (f64, f64),
    pub caption: String,
}

/// How a legend entry is drawn (sizes in px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegendSymbol {
    /// A line, optionally dashed, optionally with a darker casing around it.
    Line {
        color: Rgb,
        width_px: f64,
        dashed: bool,
        casing: Option<Rgb>,
    },
    /// A filled square with a thin dark outline.
    Patch { color: Rgb, opacity: f64 },
    /// A filled disc with an outline of the same colour.
    Disc { color: Rgb, opacity: f64 },
    /// A circle outline.
    Ring { color: Rgb, dashed: bool },
    /// The start marker: a white disc ringed in black.
    Start,
    /// The goal marker: a gold star outlined in black.
    Goal,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub label: String,
    pub symbol: LegendSymbol,
}

/// The start marker of radius `r` px at `c`.
pub fn draw_start_marker(img: &mut Image, c: [f64; 2], r: f64) {
    let mut s = Shape::new();
    img.fill(s.disc(c, r), WHITE, 1.0);
    let mut s = Shape::new();
    img.fill(s.ring(c, r, 2.5).disc(c, 0.3 * r), BLACK, 1.0);
}

/// The goal marker (five-pointed star) of outer radius `r` px at `c`.
pub fn draw_goal_marker(img: &mut Image, c: [f64; 2], r: f64) {
    let mut star = Shape::new();
    star.star(c, r, 0.45 * r, 5);
    img.fill(&star, GOAL_FILL, 1.0);
    if let Some(contour) = star.pieces().first().and_then(|p| p.first()) {
        let mut closed = contour.clone();
        closed.push(contour[0]);
        let mut s = Shape::new();
        img.fill(s.polyline(&closed, 1.5), BLACK, 1.0);
    }
}

/// Draw `symbol` centred at `c` in a cell `w` px wide.
pub fn draw_symbol(img: &mut Image, symbol: &LegendSymbol, c: [f64; 2], w: f64) {
    let (a, b) = ([c[0] - 0.5 * w, c[1]], [c[0] + 0.5 * w, c[1]]);
    let mut s = Shape::new();
    match *symbol {
        LegendSymbol::Line {
            color,
            width_px,
            dashed,
            casing,
        } => {
            if let Some(k) = casing {
                img.fill(Shape::new().segment(a, b, width_px + 3.0), k, 1.0);
            }
            if dashed {
                s.dashed(&[a, b], width_px, 8.0, 5.0);
            } else {
                s.segment(a, b, width_px);
            }
            img.fill(&s, color, 1.0);
        }
        LegendSymbol::Patch { color, opacity } => {
            let h = 0.3 * w;
            img.fill(
                s.rect([c[0] - h, c[1] - h], [c[0] + h, c[1] + h]),
                color,
                opacity,
            );
            let r = [
                [c[0] - h, c[1] - h],
                [c[0] + h, c[1] - h],
                [c[0] + h, c[1] + h],
                [c[0] - h, c[1] + h],
                [c[0] - h, c[1] - h],
            ];
            img.fill(Shape::new().polyline(&r, 1.0), [90, 90, 90], 1.0);
        }
        LegendSymbol::Disc { color, opacity } => {
            img.fill(s.disc(c, 0.25 * w), color, opacity);
            img.fill(Shape::new().ring(c, 0.25 * w, 1.2), color, 1.0);
        }
        LegendSymbol::Ring { color, dashed } => {
            let r = 0.28 * w;
            if dashed {
                let mut pts = super::shape::circle(c, r);
                pts.push(pts[0]);
                s.dashed(&pts, 1.5, 5.0, 3.0);
            } else {
                s.ring(c, r, 1.5);
            }
            img.fill(&s, color, 1.0);
        }
        LegendSymbol::Start => draw_start_marker(img, c, 0.22 * w),
        LegendSymbol::Goal => draw_goal_marker(img, c, 0.3 * w),
    }
}

/// Draw a legend box for `entries` inside `plot`, in the corner covering the least content
/// (ties: top right, top left, bottom right, bottom left). Nothing for no entries.
pub fn draw_legend(img: &mut Image, plot: PxRect, entries: &[LegendEntry]) {
    if entries.is_empty() {
        return;
    }
    let label_w = entries
        .iter()
        .map(|e| text_width_px(&e.label, LABEL_SCALE))
        .max();
    let w = PAD_PX + SYMBOL_W_PX + 10.0 + f64::from(label_w.unwrap_or(0)) + PAD_PX;
    let cap = f64::from(CAP_H * LABEL_SCALE);
    let h = ROW_PX * entries.len() as f64 + 2.0 * PAD_PX - (ROW_PX - cap);
    let bx = emptiest_corner(img, plot, w, h);
    img.fill(
        Shape::new().rect([bx.x0, bx.y0], [bx.x1, bx.y1]),
        WHITE,
        0.9,
    );
    img.fill(&outline(bx), [110, 110, 110], 1.0);
    let style = TextStyle {
        scale: LABEL_SCALE,
        color: BLACK,
        h: HAlign::Left,
        v: VAlign::Middle,
    };
    for (i, e) in entries.iter().enumerate() {
        let y = bx.y0 + PAD_PX + 0.5 * cap + ROW_PX * i as f64;
        let symbol_c = [bx.x0 + PAD_PX + 0.5 * SYMBOL_W_PX, y];
        draw_symbol(img, &e.symbol, symbol_c, SYMBOL_W_PX);
        draw_text(
            img,
            &e.label,
            [bx.x0 + PAD_PX + SYMBOL_W_PX + 10.0, y],
            &style,
        );
    }
}

/// The `w × h` px box, inset 10 px in a corner of `plot`, over the least content.
fn emptiest_corner(img: &Image, plot: PxRect, w: f64, h: f64) -> PxRect {
    let inset = 10.0;
    let (left, right) = (plot.x0 + inset, plot.x1 - inset - w);
    let (top, bottom) = (plot.y0 + inset, plot.y1 - inset - h);
    let boxes = [[right, top], [left, top], [right, bottom], [left, bottom]].map(|p| PxRect {
        x0: p[0].round(),
        y0: p[1].round(),
        x1: (p[0] + w).round(),
        y1: (p[1] + h).round(),
    });
    let best = boxes.iter().min_by_key(|r| content_pixels(img, **r));
    *best.unwrap_or(&boxes[0])
}

/// Pixels in `r` that are neither page nor grid colour (content under a legend there).
fn content_pixels(img: &Image, r: PxRect) -> usize {
    let (x0, y0) = (r.x0.max(0.0) as u32, r.y0.max(0.0) as u32);
    let (x1, y1) = (r.x1.max(0.0) as u32, r.y1.max(0.0) as u32);
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| img.pixel(x, y).is_some_and(|p| p != PAGE && p != GRID))
        .count()
}

/// A 1 px outline just inside `r`.
fn outline(r: PxRect) -> Shape {
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let mut s = Shape::new();
    s.contours(vec![
        rect(r.x0, r.y0, r.x1, r.y1),
        rect(r.x0 + 1.0, r.y0 + 1.0, r.x1 - 1.0, r.y1 - 1.0),
    ]);
    s
}

/// Draw the vertical colour bar in `r` (low at the bottom) with ticks, labels and the caption
/// reading upwards at its right. An unusable range draws the ramp without ticks.
pub fn draw_colorbar(img: &mut Image, r: PxRect, bar: &ColorBar) {
    let (y0, y1) = (r.y0.round() as i64, r.y1.round() as i64);
    let h = (y1 - y0).max(1) as f64;
    for y in y0..y1 {
        let t = (y1 as f64 - y as f64 - 0.5) / h;
        img.fill_rect_px(
            r.x0.round() as i64,
            y,
            COLORBAR_W_PX as i64,
            1,
            bar.map.at(t),
        );
    }
    img.fill(
        &outline(PxRect {
            x0: r.x0 - 1.0,
            y0: r.y0 - 1.0,
            x1: r.x1 + 1.0,
            y1: r.y1 + 1.0,
        }),
        BLACK,
        1.0,
    );
    let (lo, hi) = bar.range;
    let step = nice_step(BAR_TICK_SPACING_PX * (hi - lo) / h);
    let style = TextStyle {
        scale: LABEL_SCALE,
        color: BLACK,
        h: HAlign::Left,
        v: VAlign::Middle,
    };
    let mut label_w = 0;
    let mut s = Shape::new();
    for v in ticks([lo, hi], step) {
        let y = r.y1 - normalize(v, (lo, hi)) * r.height();
        if y.is_finite() {
            s.segment([r.x1, y], [r.x1 + 6.0, y], 1.5);
            let label = tick_label(v, step);
            label_w = label_w.max(text_width_px(&label, LABEL_SCALE));
            draw_text(img, &label, [r.x1 + 11.0, y], &style);
        }
    }
    img.fill(&s, BLACK, 1.0);
    let x = r.x1 + 11.0 + f64::from(label_w) + 12.0 + 0.5 * f64::from(CAP_H * LABEL_SCALE);
    draw_text_up(
        img,
        &bar.caption,
        [x, 0.5 * (r.y0 + r.y1)],
        LABEL_SCALE,
        BLACK,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::colormap::VIRIDIS_LIKE;

    #[test]
    fn colorbar_runs_bottom_to_top() {
        let mut img = Image::new(200, 200, WHITE);
        let r = PxRect {
            x0: 20.0,
            y0: 20.0,
            x1: 20.0 + COLORBAR_W_PX,
            y1: 180.0,
        };
        let bar = ColorBar {
            map: VIRIDIS_LIKE,
            range: (0.0, 1.0),
            caption: "cost".into(),
        };
        draw_colorbar(&mut img, r, &bar);
        assert_eq!(img.pixel(30, 179), Some(VIRIDIS_LIKE.at(0.5 / 160.0)));
        assert_eq!(img.pixel(30, 20), Some(VIRIDIS_LIKE.at(159.5 / 160.0)));
        let bad = ColorBar {
            range: (f64::NAN, 1.0),
            ..bar
        };
        draw_colorbar(&mut img, r, &bad);
    }

    #[test]
    fn legend_avoids_content() {
        // Content fills the top half: the legend must go to a bottom corner.
        let mut img = Image::new(400, 300, WHITE);
        img.fill_rect_px(0, 0, 400, 150, [10, 10, 10]);
        let plot = PxRect {
            x0: 0.0,
            y0: 0.0,
            x1: 400.0,
            y1: 300.0,
        };
        let e = LegendEntry {
            label: "path".into(),
            symbol: LegendSymbol::Start,
        };
        draw_legend(&mut img, plot, &[e]);
        assert_eq!(img.pixel(200, 290), Some(WHITE));
        // Legend box edge near the bottom-right corner (inset 10 px).
        assert_ne!(img.pixel(389, 289), Some(WHITE));
    }
}
