//! Cost-map figure: a grid of cost values as a heat map on a fixed colour scale, with the
//! obstacle segments and optionally the vehicle footprint drawn over it (top view, north up).

use super::canvas::{Image, Rgb, BLACK, WHITE};
use super::colormap::{ColorMap, NO_DATA, VIRIDIS_LIKE};
use super::figure::{Figure, FigureSpec};
use super::legend::{ColorBar, LegendEntry, LegendSymbol};
use super::shape::Shape;
use super::view::{Bounds, TopViewMap};
use crate::model::footprint::Footprint;
use crate::perception::Segment;

/// Colour of the arm bars.
const ARM: Rgb = [45, 45, 45];

/// A cost grid to draw, its scale and what to draw over it.
///
/// Grid convention: `values` is row-major, `ny` rows × `nx` columns; **row 0 is the
/// southmost row and column 0 the westmost**, so cell `(i, j)` = `values[i * nx + j]` has its
/// centre at north = `center_n + (i + 0.5 − ny/2) · resolution_m`, east =
/// `center_e + (j + 0.5 − nx/2) · resolution_m`. Cells that are NaN, missing (`values` shorter
/// than `nx · ny`) or outside the grid are drawn in the no-data colour.
#[derive(Debug, Clone, PartialEq)]
pub struct CostmapPicture {
    pub title: String,
    /// Centre of the grid and of the view, `[north, east]`, m.
    pub center_ne_m: [f64; 2],
    /// Half side of the square view around `center_ne_m`, m; when not positive, the view
    /// covers the grid.
    pub extent_m: f64,
    /// Cell side, m.
    pub resolution_m: f64,
    pub values: Vec<f64>,
    pub nx: usize,
    pub ny: usize,
    /// Fixed colour scale `(low, high)` in the values' unit, so pictures can be compared.
    pub value_range: (f64, f64),
    /// Colour-bar caption, e.g. "obstacle cost J_o".
    pub value_label: String,
    /// Obstacle segments `(start, end)`, `[north, east]`, m.
    pub segments: Vec<([f64; 2], [f64; 2])>,
    pub vehicle: Option<Footprint>,
    /// Image `[width, height]`, px.
    pub size_px: [u32; 2],
}

impl Default for CostmapPicture {
    fn default() -> Self {
        Self {
            title: String::new(),
            center_ne_m: [0.0, 0.0],
            extent_m: 1.0,
            resolution_m: 0.05,
            values: Vec::new(),
            nx: 0,
            ny: 0,
            value_range: (0.0, 1.0),
            value_label: "cost".into(),
            segments: Vec::new(),
            vehicle: None,
            size_px: [900, 760],
        }
    }
}

impl CostmapPicture {
    /// The value of the cell holding world point `p_ne_m`, or `None` (outside, missing, NaN).
    pub fn value_at(&self, p_ne_m: [f64; 2]) -> Option<f64> {
        let r = self.resolution_m;
        if !(r.is_finite() && r > 0.0) {
            return None;
        }
        let i = ((p_ne_m[0] - self.center_ne_m[0]) / r + 0.5 * self.ny as f64).floor();
        let j = ((p_ne_m[1] - self.center_ne_m[1]) / r + 0.5 * self.nx as f64).floor();
        if !(i >= 0.0 && j >= 0.0 && i < self.ny as f64 && j < self.nx as f64) {
            return None;
        }
        let k = (i as usize).checked_mul(self.nx)?.checked_add(j as usize)?;
        let v = *self.values.get(k)?;
        (!v.is_nan()).then_some(v)
    }

    /// The world region shown: the square `center ± extent_m`, or the grid when `extent_m`
    /// is not positive.
    pub fn view_bounds(&self) -> Bounds {
        if self.extent_m.is_finite() && self.extent_m > 0.0 {
            return Bounds::square(self.center_ne_m, self.extent_m);
        }
        let half_n = 0.5 * self.ny as f64 * self.resolution_m;
        let half_e = 0.5 * self.nx as f64 * self.resolution_m;
        let [n, e] = self.center_ne_m;
        Bounds {
            north_m: [n - half_n, n + half_n],
            east_m: [e - half_e, e + half_e],
        }
    }
}

/// The `(start, end)` pairs of perception's segments, for [`CostmapPicture::segments`].
pub fn segment_ends(segments: &[Segment]) -> Vec<([f64; 2], [f64; 2])> {
    segments.iter().map(|s| (s.start_m, s.end_m)).collect()
}

/// The colour map cost pictures use.
pub const COST_MAP: ColorMap = VIRIDIS_LIKE;

impl CostmapPicture {
    /// The figure layout [`render_costmap`] uses (so a caller can map world points to the
    /// pixels of the rendered picture with `Figure::new(&spec).map()`).
    pub fn figure_spec(&self) -> FigureSpec {
        FigureSpec {
            title: self.title.clone(),
            size_px: self.size_px,
            bounds: self.view_bounds(),
            colorbar: Some(ColorBar {
                map: COST_MAP,
                range: self.value_range,
                caption: self.value_label.clone(),
            }),
            fill_page: false,
        }
    }
}

/// Draw `pic` as a figure: heat map with colour bar, segments, vehicle, legend.
pub fn render_costmap(pic: &CostmapPicture) -> Image {
    let spec = pic.figure_spec();
    let mut fig = Figure::new(&spec);
    let (map, plot) = (*fig.map(), fig.plot_rect());
    let img = fig.plot();
    draw_heat(img, &map, plot, pic);
    draw_segments(img, &map, &pic.segments);
    let mut legend = Vec::new();
    if !pic.segments.is_empty() {
        legend.push(LegendEntry {
            label: "segments".into(),
            symbol: segment_symbol(),
        });
    }
    if let Some(fp) = &pic.vehicle {
        draw_vehicle(img, &map, fp);
        legend.push(LegendEntry {
            label: "vehicle".into(),
            symbol: LegendSymbol::Ring {
                color: BLACK,
                dashed: false,
            },
        });
    }
    fig.finish(&legend)
}

/// Colour every pixel of `plot` by the cell under its centre (nearest cell, crisp edges).
fn draw_heat(img: &mut Image, map: &TopViewMap, plot: super::PxRect, pic: &CostmapPicture) {
    let (x0, y0) = (plot.x0.round() as i64, plot.y0.round() as i64);
    let (x1, y1) = (plot.x1.round() as i64, plot.y1.round() as i64);
    for y in y0..y1 {
        for x in x0..x1 {
            let p = map.to_world([x as f64 + 0.5, y as f64 + 0.5]);
            let c = pic
                .value_at(p)
                .map_or(NO_DATA, |v| COST_MAP.map(v, pic.value_range));
            img.fill_rect_px(x, y, 1, 1, c);
        }
    }
}

fn segment_symbol() -> LegendSymbol {
    LegendSymbol::Line {
        color: WHITE,
        width_px: 4.0,
        dashed: false,
        casing: Some(BLACK),
    }
}

/// Segments as white bars with a black casing, readable on any colour of the map.
fn draw_segments(img: &mut Image, map: &TopViewMap, segments: &[([f64; 2], [f64; 2])]) {
    let (mut casing, mut core) = (Shape::new(), Shape::new());
    for (a, b) in segments {
        let pts = [map.to_px(*a), map.to_px(*b)];
        casing.polyline(&pts, 7.0);
        core.polyline(&pts, 4.0);
    }
    img.fill(&casing, BLACK, 1.0);
    img.fill(&core, WHITE, 1.0);
}

/// The footprint: arm bars, and each prop as a faint white disc ringed in black.
fn draw_vehicle(img: &mut Image, map: &TopViewMap, fp: &Footprint) {
    let mut arms = Shape::new();
    let w = map.len_px(0.025).max(3.0);
    for [a, b] in fp.arms_m {
        arms.polyline(&[map.to_px(a), map.to_px(b)], w);
    }
    img.fill(&arms, ARM, 1.0);
    let r = map.len_px(fp.prop_radius_m);
    let (mut discs, mut rings) = (Shape::new(), Shape::new());
    for p in fp.rotors_m {
        discs.disc(map.to_px(p), r);
        rings.ring(map.to_px(p), r, 2.0);
    }
    img.fill(&discs, WHITE, 0.3);
    img.fill(&rings, BLACK, 1.0);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;

    /// 4 columns × 2 rows of 0.5 m cells around (10, 20): the cell at row 1 (north), column 3
    /// (east) is high, row 0 column 0 is NaN.
    fn picture() -> CostmapPicture {
        let mut values = vec![0.2; 8];
        values[4 + 3] = 5.0;
        values[0] = f64::NAN;
        CostmapPicture {
            title: "test".into(),
            center_ne_m: [10.0, 20.0],
            extent_m: 1.0,
            resolution_m: 0.5,
            values,
            nx: 4,
            ny: 2,
            value_range: (0.0, 1.0),
            size_px: [640, 480],
            ..CostmapPicture::default()
        }
    }

    fn color_at(img: &Image, pic: &CostmapPicture, p_ne_m: [f64; 2]) -> Option<Rgb> {
        let spec = pic.figure_spec();
        let px = Figure::new(&spec).map().to_px(p_ne_m);
        img.pixel(px[0] as u32, px[1] as u32)
    }

    #[test]
    fn high_cell_is_the_top_colour_and_nan_is_no_data() {
        let pic = picture();
        let img = render_costmap(&pic);
        assert_eq!((img.width(), img.height()), (640, 480));
        // Row 1 column 3 centre: north 10 + (1.5 − 1) 0.5 = 10.25, east 20 + (3.5 − 2) 0.5 = 20.75.
        assert_eq!(color_at(&img, &pic, [10.25, 20.75]), Some(COST_MAP.top()));
        assert_eq!(color_at(&img, &pic, [9.75, 19.25]), Some(NO_DATA));
        assert_eq!(
            color_at(&img, &pic, [9.75, 20.25]),
            Some(COST_MAP.map(0.2, (0.0, 1.0)))
        );
        // North of the grid (inside the view) there is no data.
        assert_eq!(color_at(&img, &pic, [10.75, 20.25]), Some(NO_DATA));
    }

    #[test]
    fn segments_and_vehicle_are_drawn_over_the_heat() {
        let mut pic = picture();
        pic.segments = vec![([9.0, 20.5], [11.0, 20.5])];
        pic.vehicle = Some(Footprint::at(
            &VehicleParams::default(),
            [10.0, 19.5],
            0.0,
            0.0,
        ));
        let img = render_costmap(&pic);
        assert_eq!(color_at(&img, &pic, [10.1, 20.5]), Some(WHITE));
        assert_eq!(color_at(&img, &pic, [10.0, 19.5]), Some(ARM));
    }

    #[test]
    fn perception_segments_convert() {
        let s = Segment {
            start_m: [1.0, 2.0],
            end_m: [3.0, 4.0],
            cluster: 7,
        };
        assert_eq!(segment_ends(&[s]), vec![([1.0, 2.0], [3.0, 4.0])]);
    }

    #[test]
    fn empty_or_malformed_grids_give_a_valid_figure() {
        let img = render_costmap(&CostmapPicture::default());
        assert_eq!((img.width(), img.height()), (900, 760));
        let bad = CostmapPicture {
            values: vec![1.0],
            nx: usize::MAX,
            ny: 3,
            resolution_m: f64::NAN,
            extent_m: f64::NAN,
            value_range: (f64::INFINITY, 0.0),
            center_ne_m: [f64::NAN, 1e300],
            ..CostmapPicture::default()
        };
        let img = render_costmap(&bad);
        assert_eq!(img.width(), 900);
    }
}
