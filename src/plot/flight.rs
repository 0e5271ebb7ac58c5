//! A flight figure: the top view (obstacles, reference and flown paths, the swept footprint
//! coloured by joint angle, start, goal and the first contact) framed on the flown region and
//! the obstacles near it, and beside it the flight over time ([`super::timeline`]).

use super::colormap::{joint_angle_color, rgb, Rgb, JOINT_ANGLE, JOINT_ANGLE_RANGE_RAD};
use super::frame::{
    circle_en, colorbar, en, font, titled, Frame, TopChart, BAR_ROOM_PX, TICK_PX, TITLE_AREA_PX,
};
use super::timeline::Timeline;
use super::view::Bounds;
use super::{draw_err, Figure, PlotError};
use crate::model::footprint::Footprint;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Fill of the obstacles in the top view.
pub const OBSTACLE_FILL: Rgb = [160, 160, 160];
const OBSTACLE_EDGE: Rgb = [95, 95, 95];
const REFERENCE: Rgb = [90, 90, 90];
const FLOWN: Rgb = [15, 15, 15];
/// Opacity of a swept prop disc.
const SWEPT_OPACITY: f64 = 0.22;
/// An obstacle lying wholly within this distance of the flown region is framed whole, m.
const NEAR_M: f64 = 1.0;
/// Share of the width the top view takes when a timeline is beside it.
const TOP_VIEW_SHARE: f64 = 0.56;

/// The first contact: where the vehicle was and what touched.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMark {
    /// Where the vehicle was, [north, east], m.
    pub p_ne_m: [f64; 2],
    /// What touched what (the part and the obstacle).
    pub label: String,
}

/// What a flight figure shows. Every point is `[north, east]` in the world frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct TopView {
    /// Title above the top view.
    pub title: String,
    /// Obstacles at flight altitude as closed polygons (any orientation, may be non-convex).
    pub obstacles: Vec<Vec<[f64; 2]>>,
    /// The reference path.
    pub reference_ne_m: Vec<[f64; 2]>,
    /// The flown path.
    pub flown_ne_m: Vec<[f64; 2]>,
    /// The footprint along the flight with its joint angle α, rad.
    pub footprints: Vec<(Footprint, f64)>,
    /// Where the flight started.
    pub start_ne_m: Option<[f64; 2]>,
    /// The goal.
    pub goal_ne_m: Option<[f64; 2]>,
    /// Radius of the goal tolerance circle, m; none drawn when not positive.
    pub goal_tolerance_m: f64,
    /// The first contact, marked with a red cross.
    pub contact: Option<ContactMark>,
    /// The panel over time; none: the top view alone.
    pub timeline: Option<Timeline>,
    /// The region to show; `None` frames the flight ([`TopView::view_bounds`]).
    pub bounds: Option<Bounds>,
    /// Space around the framed region, m.
    pub margin_m: f64,
    /// Image `[width, height]`, px.
    pub size_px: [u32; 2],
}

impl Default for TopView {
    fn default() -> Self {
        Self {
            title: String::new(),
            obstacles: Vec::new(),
            reference_ne_m: Vec::new(),
            flown_ne_m: Vec::new(),
            footprints: Vec::new(),
            start_ne_m: None,
            goal_ne_m: None,
            goal_tolerance_m: 0.0,
            contact: None,
            timeline: None,
            bounds: None,
            margin_m: 0.3,
            size_px: [1000, 760],
        }
    }
}

impl TopView {
    /// The given bounds, or the flight (path, prop discs, start, goal and its tolerance,
    /// contact) plus every obstacle lying wholly within 1 m of it, plus the margin; a 2 m
    /// square about the origin when there is nothing. Obstacles further out are clipped, so
    /// a 21 m wall with a 0.32 m slot shows the slot, not the wall.
    pub fn view_bounds(&self) -> Bounds {
        if let Some(b) = self.bounds {
            return b;
        }
        let mut pts: Vec<[f64; 2]> = self.flown_ne_m.clone();
        for (fp, _) in &self.footprints {
            let r = if fp.prop_radius_m.is_finite() {
                fp.prop_radius_m
            } else {
                0.0
            };
            pts.extend(
                fp.rotors_m
                    .iter()
                    .flat_map(|p| [[p[0] - r, p[1] - r], [p[0] + r, p[1] + r]]),
            );
        }
        pts.extend(self.start_ne_m);
        pts.extend(self.contact.as_ref().map(|c| c.p_ne_m));
        if let Some(g) = self.goal_ne_m {
            let r = self.tolerance_m().unwrap_or(0.0);
            pts.extend([[g[0] - r, g[1] - r], [g[0] + r, g[1] + r]]);
        }
        let Some(core) = Bounds::around(pts.iter().copied(), 0.0) else {
            return Bounds::square([0.0, 0.0], 1.0);
        };
        let near = Bounds::around(pts.iter().copied(), NEAR_M).unwrap_or(core);
        let inside = |p: &[f64; 2]| {
            (near.north_m[0]..=near.north_m[1]).contains(&p[0])
                && (near.east_m[0]..=near.east_m[1]).contains(&p[1])
        };
        for o in &self.obstacles {
            if !o.is_empty() && o.iter().all(inside) {
                pts.extend(o.iter().copied());
            }
        }
        Bounds::around(pts, self.margin_m).unwrap_or(core)
    }

    pub(super) fn tolerance_m(&self) -> Option<f64> {
        let r = self.goal_tolerance_m;
        (r.is_finite() && r > 0.0).then_some(r)
    }

    /// The top view's area size, px (the left part when a timeline is beside it).
    fn top_view_size(&self) -> (u32, u32) {
        let [w, h] = self.size_px.map(|v| v.clamp(1, super::MAX_SIDE_PX));
        let w = match self.timeline {
            Some(_) => (f64::from(w) * TOP_VIEW_SHARE) as u32,
            None => w,
        };
        (w, h.saturating_sub(TITLE_AREA_PX))
    }

    /// Where the top view sits below the title (bounds grown to fill its area).
    pub fn frame(&self) -> Frame {
        let right = if self.footprints.is_empty() {
            0
        } else {
            BAR_ROOM_PX
        };
        Frame::place(self.top_view_size(), self.view_bounds(), right, true)
    }

    /// The pixel of world point `p_ne_m` on the rendered figure.
    pub fn pixel_of(&self, p_ne_m: [f64; 2]) -> (i32, i32) {
        let (x, y) = self.frame().to_px(p_ne_m);
        (x, y + TITLE_AREA_PX as i32)
    }
}

impl Figure for TopView {
    fn size_px(&self) -> [u32; 2] {
        self.size_px
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        let below = titled(root, &self.title)?;
        let (left, right) = below.split_horizontally(self.top_view_size().0);
        let frame = self.frame();
        let mut chart = frame.chart(&left)?;
        self.draw_world(&mut chart)?;
        super::marks::draw_markers(self, &mut chart)?;
        chart
            .configure_series_labels()
            .position(super::marks::legend_corner(self, &frame))
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(110, 110, 110))
            .label_font(font(TICK_PX))
            .draw()
            .map_err(draw_err)?;
        if !self.footprints.is_empty() {
            colorbar(
                &left,
                frame.plot_px,
                JOINT_ANGLE,
                JOINT_ANGLE_RANGE_RAD,
                "joint angle (rad)",
            )?;
        }
        match &self.timeline {
            Some(t) => t.draw(&right),
            None => Ok(()),
        }
    }
}

impl TopView {
    fn draw_world<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut TopChart<'a, DB>,
    ) -> Result<(), PlotError> {
        let poly = |o: &Vec<[f64; 2]>| o.iter().map(|p| en(*p)).collect::<Vec<_>>();
        let fill = rgb(OBSTACLE_FILL).filled();
        let anno = chart
            .draw_series(self.obstacles.iter().map(|o| Polygon::new(poly(o), fill)))
            .map_err(draw_err)?;
        if !self.obstacles.is_empty() {
            anno.label("obstacle")
                .legend(move |(x, y)| Rectangle::new([(x, y - 7), (x + 18, y + 7)], fill));
        }
        let edge = rgb(OBSTACLE_EDGE).stroke_width(2);
        chart
            .draw_series(self.obstacles.iter().map(|o| {
                let mut p = poly(o);
                p.extend(p.first().copied());
                PathElement::new(p, edge)
            }))
            .map_err(draw_err)?;
        self.draw_footprints(chart)?;
        if self.reference_ne_m.len() > 1 {
            let s = rgb(REFERENCE).stroke_width(2);
            let pts: Vec<_> = self.reference_ne_m.iter().map(|p| en(*p)).collect();
            chart
                .draw_series([DashedPathElement::new(pts, 10, 6, s)])
                .map_err(draw_err)?
                .label("reference")
                .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, s));
        }
        if self.flown_ne_m.len() > 1 {
            let s = rgb(FLOWN).stroke_width(3);
            let pts: Vec<_> = self.flown_ne_m.iter().map(|p| en(*p)).collect();
            chart
                .draw_series([PathElement::new(pts, s)])
                .map_err(draw_err)?
                .label("flown")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], s));
        }
        Ok(())
    }

    /// Each footprint: faint prop discs and arms in the joint angle's colour.
    fn draw_footprints<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut TopChart<'a, DB>,
    ) -> Result<(), PlotError> {
        for (fp, alpha) in &self.footprints {
            let c = rgb(joint_angle_color(*alpha));
            chart
                .draw_series(fp.rotors_m.iter().map(|p| {
                    Polygon::new(
                        circle_en(*p, fp.prop_radius_m),
                        c.mix(SWEPT_OPACITY).filled(),
                    )
                }))
                .map_err(draw_err)?;
            let ring = c.mix(0.7).stroke_width(1);
            chart
                .draw_series(fp.rotors_m.iter().map(|p| {
                    let mut pts = circle_en(*p, fp.prop_radius_m);
                    pts.push(pts[0]);
                    PathElement::new(pts, ring)
                }))
                .map_err(draw_err)?;
            let arm = c.mix(0.5).stroke_width(2);
            chart
                .draw_series(
                    fp.arms_m
                        .iter()
                        .map(|[a, b]| PathElement::new(vec![en(*a), en(*b)], arm)),
                )
                .map_err(draw_err)?;
        }
        if !self.footprints.is_empty() {
            let c = rgb(joint_angle_color(std::f64::consts::FRAC_PI_4));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(draw_err)?
                .label("props")
                .legend(move |(x, y)| {
                    EmptyElement::at((x + 12, y))
                        + Circle::new((0, 0), 7, c.mix(0.45).filled())
                        + Circle::new((0, 0), 7, c.stroke_width(1))
                });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;
    use crate::plot::render_rgb;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn empty_and_odd_views_are_valid_figures() {
        let img = render_rgb(&TopView::default()).unwrap();
        assert_eq!((img.width, img.height), (1000, 760));
        let odd = TopView {
            obstacles: vec![vec![], vec![[f64::NAN, 0.0]; 3]],
            flown_ne_m: vec![[f64::INFINITY, 0.0], [0.0, 0.0]],
            goal_ne_m: Some([0.0, 0.0]),
            goal_tolerance_m: f64::NAN,
            size_px: [0, 0],
            ..TopView::default()
        };
        let img = render_rgb(&odd).unwrap();
        assert_eq!((img.width, img.height), (1, 1));
    }

    #[test]
    fn obstacle_and_folded_props_are_coloured() {
        let prm = VehicleParams::default();
        let view = TopView {
            obstacles: vec![vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]],
            footprints: vec![(Footprint::at(&prm, [0.0, 3.0], 0.0, FRAC_PI_2), FRAC_PI_2)],
            flown_ne_m: vec![[0.0, 0.5], [0.0, 3.0]],
            ..TopView::default()
        };
        let img = render_rgb(&view).unwrap();
        let at = |p| {
            let (x, y) = view.pixel_of(p);
            img.pixel(x as u32, y as u32).unwrap()
        };
        assert_eq!(at([0.5, 0.5]), OBSTACLE_FILL);
        // Folded, nose north: rotor u1 at north 0.228. Its disc is tinted red.
        let c = at([0.228, 3.0]);
        assert!(c[0] > c[2] + 20 && c[1] < 230, "{c:?}");
    }

    #[test]
    fn a_long_wall_is_clipped_to_the_flight_and_a_near_pillar_framed_whole() {
        let wall = vec![[3.0, -10.0], [3.0, 10.0], [3.2, 10.0], [3.2, -10.0]];
        let pillar = vec![[1.0, 0.5], [1.0, 0.8], [1.3, 0.8], [1.3, 0.5]];
        let view = TopView {
            obstacles: vec![wall, pillar],
            flown_ne_m: vec![[0.0, 0.0], [4.0, 0.0]],
            margin_m: 0.0,
            ..TopView::default()
        };
        let b = view.view_bounds();
        assert_eq!(
            b.east_m,
            [0.0, 0.8],
            "the wall does not widen the view: {b:?}"
        );
        assert_eq!(b.north_m, [0.0, 4.0]);
    }
}
