//! Top view of a flight: obstacles, reference and flown paths, the swept footprint coloured
//! by joint angle, start and goal (north up, east right, equal aspect).

use super::canvas::{Image, Rgb};
use super::colormap::{joint_angle_color, JOINT_ANGLE, JOINT_ANGLE_RANGE_RAD};
use super::figure::{Figure, FigureSpec};
use super::legend::{draw_goal_marker, draw_start_marker, ColorBar, LegendEntry, LegendSymbol};
use super::shape::{circle, Shape};
use super::view::{Bounds, TopViewMap};
use crate::model::footprint::Footprint;
use std::f64::consts::FRAC_PI_4;

pub const OBSTACLE_FILL: Rgb = [160, 160, 160];
pub const OBSTACLE_EDGE: Rgb = [95, 95, 95];
pub const REFERENCE: Rgb = [90, 90, 90];
pub const FLOWN: Rgb = [15, 15, 15];
pub const TOLERANCE: Rgb = [20, 130, 60];
/// Opacity of a swept prop disc.
pub const SWEPT_OPACITY: f64 = 0.22;

/// What a top view shows. Every point is `[north, east]` in the world frame, m.
#[derive(Debug, Clone, PartialEq)]
pub struct TopView {
    pub title: String,
    /// Obstacles at flight altitude as closed polygons (any orientation, may be non-convex).
    pub obstacles: Vec<Vec<[f64; 2]>>,
    pub reference_ne_m: Vec<[f64; 2]>,
    pub flown_ne_m: Vec<[f64; 2]>,
    /// The footprint along the flight with its joint angle α, rad.
    pub footprints: Vec<(Footprint, f64)>,
    pub start_ne_m: Option<[f64; 2]>,
    pub goal_ne_m: Option<[f64; 2]>,
    /// Radius of the goal tolerance circle, m; none drawn when not positive.
    pub goal_tolerance_m: f64,
    /// The region to show; `None` fits all content plus `margin_m`.
    pub bounds: Option<Bounds>,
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
            bounds: None,
            margin_m: 0.3,
            size_px: [1000, 760],
        }
    }
}

impl TopView {
    /// The given bounds, or all content (prop discs and tolerance circle included) plus the
    /// margin; a 2 m square around the origin when there is no content.
    pub fn view_bounds(&self) -> Bounds {
        if let Some(b) = self.bounds {
            return b;
        }
        let mut pts: Vec<[f64; 2]> = self.obstacles.iter().flatten().copied().collect();
        pts.extend(self.reference_ne_m.iter().chain(&self.flown_ne_m));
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
        if let Some(g) = self.goal_ne_m {
            let r = self.tolerance_m().unwrap_or(0.0);
            pts.extend([[g[0] - r, g[1] - r], [g[0] + r, g[1] + r]]);
        }
        Bounds::around(pts, self.margin_m).unwrap_or(Bounds::square([0.0, 0.0], 1.0))
    }

    fn tolerance_m(&self) -> Option<f64> {
        let r = self.goal_tolerance_m;
        (r.is_finite() && r > 0.0).then_some(r)
    }
}

impl TopView {
    /// The figure layout [`render_top_view`] uses: a joint-angle colour bar when there are
    /// footprints, bounds grown to fill the page.
    pub fn figure_spec(&self) -> FigureSpec {
        let bar = (!self.footprints.is_empty()).then(|| ColorBar {
            map: JOINT_ANGLE,
            range: JOINT_ANGLE_RANGE_RAD,
            caption: "joint angle (rad)".into(),
        });
        FigureSpec {
            title: self.title.clone(),
            size_px: self.size_px,
            bounds: self.view_bounds(),
            colorbar: bar,
            fill_page: true,
        }
    }
}

/// Draw `view` as a figure with legend and, when there are footprints, a joint-angle bar.
pub fn render_top_view(view: &TopView) -> Image {
    let spec = view.figure_spec();
    let mut fig = Figure::new(&spec);
    let map = *fig.map();
    let img = fig.plot();
    draw_obstacles(img, &map, &view.obstacles);
    for (fp, alpha_rad) in &view.footprints {
        draw_swept(img, &map, fp, *alpha_rad);
    }
    let mut s = Shape::new();
    let pts: Vec<_> = view.reference_ne_m.iter().map(|p| map.to_px(*p)).collect();
    img.fill(s.dashed(&pts, 2.0, 10.0, 6.0), REFERENCE, 1.0);
    let pts: Vec<_> = view.flown_ne_m.iter().map(|p| map.to_px(*p)).collect();
    img.fill(Shape::new().polyline(&pts, 2.5), FLOWN, 1.0);
    draw_goal(img, &map, view);
    if let Some(p) = view.start_ne_m {
        draw_start_marker(img, map.to_px(p), 8.0);
    }
    fig.finish(&legend(view))
}

fn draw_obstacles(img: &mut Image, map: &TopViewMap, obstacles: &[Vec<[f64; 2]>]) {
    let (mut fill, mut edge) = (Shape::new(), Shape::new());
    for poly in obstacles {
        let mut pts: Vec<_> = poly.iter().map(|p| map.to_px(*p)).collect();
        fill.polygon(&pts);
        if let Some(first) = pts.first().copied() {
            pts.push(first);
        }
        edge.polyline(&pts, 1.5);
    }
    img.fill(&fill, OBSTACLE_FILL, 1.0);
    img.fill(&edge, OBSTACLE_EDGE, 1.0);
}

/// One footprint of the swept path: faint prop discs and arms in the joint angle's colour.
fn draw_swept(img: &mut Image, map: &TopViewMap, fp: &Footprint, alpha_rad: f64) {
    let color = joint_angle_color(alpha_rad);
    let r = map.len_px(fp.prop_radius_m);
    let (mut discs, mut rings, mut arms) = (Shape::new(), Shape::new(), Shape::new());
    for p in fp.rotors_m {
        discs.disc(map.to_px(p), r);
        rings.ring(map.to_px(p), r, 1.0);
    }
    for [a, b] in fp.arms_m {
        arms.segment(map.to_px(a), map.to_px(b), 1.5);
    }
    img.fill(&discs, color, SWEPT_OPACITY);
    img.fill(&rings, color, 0.7);
    img.fill(&arms, color, 0.5);
}

fn draw_goal(img: &mut Image, map: &TopViewMap, view: &TopView) {
    let Some(g) = view.goal_ne_m else {
        return;
    };
    let c = map.to_px(g);
    if let Some(r) = view.tolerance_m() {
        let mut ring = circle(c, map.len_px(r));
        ring.push(ring[0]);
        img.fill(Shape::new().dashed(&ring, 1.8, 7.0, 4.0), TOLERANCE, 1.0);
    }
    draw_goal_marker(img, c, 11.0);
}

/// Legend entries for what the view contains.
fn legend(view: &TopView) -> Vec<LegendEntry> {
    let mut e = Vec::new();
    let mut add = |present: bool, label: &str, symbol: LegendSymbol| {
        if present {
            e.push(LegendEntry {
                label: label.into(),
                symbol,
            });
        }
    };
    add(
        !view.obstacles.is_empty(),
        "obstacle",
        LegendSymbol::Patch {
            color: OBSTACLE_FILL,
            opacity: 1.0,
        },
    );
    add(
        view.reference_ne_m.len() > 1,
        "reference",
        LegendSymbol::Line {
            color: REFERENCE,
            width_px: 2.0,
            dashed: true,
            casing: None,
        },
    );
    add(
        view.flown_ne_m.len() > 1,
        "flown",
        LegendSymbol::Line {
            color: FLOWN,
            width_px: 2.5,
            dashed: false,
            casing: None,
        },
    );
    let mid = joint_angle_color(FRAC_PI_4);
    add(
        !view.footprints.is_empty(),
        "props",
        LegendSymbol::Disc {
            color: mid,
            opacity: 2.0 * SWEPT_OPACITY,
        },
    );
    add(view.start_ne_m.is_some(), "start", LegendSymbol::Start);
    add(view.goal_ne_m.is_some(), "goal", LegendSymbol::Goal);
    add(
        view.goal_ne_m.is_some() && view.tolerance_m().is_some(),
        "goal tolerance",
        LegendSymbol::Ring {
            color: TOLERANCE,
            dashed: true,
        },
    );
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;
    use std::f64::consts::FRAC_PI_2;

    fn pixel_of(view: &TopView, p_ne_m: [f64; 2]) -> [u32; 2] {
        let spec = view.figure_spec();
        let px = Figure::new(&spec).map().to_px(p_ne_m);
        [px[0] as u32, px[1] as u32]
    }

    #[test]
    fn empty_view_is_a_valid_figure() {
        let img = render_top_view(&TopView::default());
        assert_eq!((img.width(), img.height()), (1000, 760));
        let odd = TopView {
            obstacles: vec![vec![], vec![[f64::NAN, 0.0]; 3]],
            flown_ne_m: vec![[f64::INFINITY, 0.0], [0.0, 0.0]],
            goal_ne_m: Some([0.0, 0.0]),
            goal_tolerance_m: f64::NAN,
            size_px: [0, 0],
            ..TopView::default()
        };
        let img = render_top_view(&odd);
        assert_eq!((img.width(), img.height()), (1, 1));
    }

    #[test]
    fn obstacle_and_folded_props_are_coloured() {
        let prm = VehicleParams::default();
        let view = TopView {
            obstacles: vec![vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]],
            footprints: vec![(Footprint::at(&prm, [0.0, 3.0], 0.0, FRAC_PI_2), FRAC_PI_2)],
            ..TopView::default()
        };
        let img = render_top_view(&view);
        let [x, y] = pixel_of(&view, [0.5, 0.5]);
        assert_eq!(img.pixel(x, y), Some(OBSTACLE_FILL));
        // Folded, nose north: rotor u1 at north 0.228. Its disc centre is tinted red; a
        // point off the props and arms stays neutral (page or grid).
        let [x, y] = pixel_of(&view, [0.228, 3.0]);
        let c = img.pixel(x, y).unwrap();
        assert!(c[0] > c[2] + 20 && c[1] < 230, "{c:?}");
        let [x, y] = pixel_of(&view, [0.1, 3.25]);
        let c = img.pixel(x, y).unwrap();
        assert!(c[0] == c[1] && c[1] == c[2] && c[0] > 200, "{c:?}");
        let view_fit = view.view_bounds();
        assert!(view_fit.east_m[1] >= 3.08 + 0.3 - 1e-9, "{view_fit:?}");
    }
}
