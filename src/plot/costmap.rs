//! Cost-map figure: a grid of cost values as a heat map on a fixed colour scale, with the
//! obstacle segments and optionally the vehicle footprint drawn over it (top view, north up).

use super::colormap::{rgb, ColorMap, Rgb, NO_DATA, VIRIDIS_LIKE};
use super::frame::{
    circle_en, colorbar, en, font, titled, Frame, TopChart, BAR_ROOM_PX, TICK_PX, TITLE_AREA_PX,
};
use super::view::Bounds;
use super::{draw_err, Figure, PlotError};
use crate::model::footprint::Footprint;
use crate::perception::Segment;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A cost grid to draw, its scale and what to draw over it.
///
/// Grid convention: `values` is row-major, `ny` rows × `nx` columns; **row 0 is the
/// southmost row and column 0 the westmost**, so cell `(i, j)` = `values[i * nx + j]` has its
/// centre at north = `center_n + (i + 0.5 − ny/2) · resolution_m`, east =
/// `center_e + (j + 0.5 − nx/2) · resolution_m`. Cells that are NaN, missing (`values` shorter
/// than `nx · ny`) or outside the grid are drawn in the no-data colour.
#[derive(Debug, Clone, PartialEq)]
pub struct CostmapPicture {
    /// Title above the map.
    pub title: String,
    /// Centre of the grid and of the view, `[north, east]`, m.
    pub center_ne_m: [f64; 2],
    /// Half side of the square view around `center_ne_m`, m; when not positive, the view
    /// covers the grid.
    pub extent_m: f64,
    /// Cell side, m.
    pub resolution_m: f64,
    /// The cost per cell (see the grid convention above).
    pub values: Vec<f64>,
    /// Columns, west to east.
    pub nx: usize,
    /// Rows, south to north.
    pub ny: usize,
    /// Fixed colour scale `(low, high)` in the values' unit, so pictures can be compared.
    pub value_range: (f64, f64),
    /// Colour-bar caption, e.g. "obstacle cost J_o".
    pub value_label: String,
    /// Obstacle segments `(start, end)`, `[north, east]`, m.
    pub segments: Vec<([f64; 2], [f64; 2])>,
    /// The vehicle's footprint at the pose, drawn over the map.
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

/// Colour of the arm bars.
const ARM: Rgb = [45, 45, 45];

impl CostmapPicture {
    /// Where the heat map sits in the area below the title.
    pub fn frame(&self) -> Frame {
        let s = self.size_px;
        let h = s[1].saturating_sub(TITLE_AREA_PX);
        Frame::place((s[0], h), self.view_bounds(), BAR_ROOM_PX, false)
    }

    /// The pixel of world point `p_ne_m` on the rendered figure.
    pub fn pixel_of(&self, p_ne_m: [f64; 2]) -> (i32, i32) {
        let (x, y) = self.frame().to_px(p_ne_m);
        (x, y + TITLE_AREA_PX as i32)
    }
}

impl Figure for CostmapPicture {
    fn size_px(&self) -> [u32; 2] {
        self.size_px
    }

    /// Heat map on the fixed colour scale with its bar, segments, vehicle and legend.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        let area = titled(root, &self.title)?;
        let frame = self.frame();
        let mut chart = frame.chart(&area)?;
        self.draw_heat(&mut chart)?;
        draw_segments(&mut chart, &self.segments)?;
        if let Some(fp) = &self.vehicle {
            draw_vehicle(&mut chart, fp)?;
        }
        if !self.segments.is_empty() || self.vehicle.is_some() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(110, 110, 110))
                .label_font(font(TICK_PX))
                .draw()
                .map_err(draw_err)?;
        }
        colorbar(
            &area,
            frame.plot_px,
            COST_MAP,
            self.value_range,
            &self.value_label,
        )
    }
}

impl CostmapPicture {
    /// One rectangle per cell (runs of one colour along a row merged), no-data grey around.
    fn draw_heat<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut TopChart<'a, DB>,
    ) -> Result<(), PlotError> {
        let b = chart.x_range();
        let n = chart.y_range();
        chart
            .draw_series([Rectangle::new(
                [(b.start, n.start), (b.end, n.end)],
                rgb(NO_DATA).filled(),
            )])
            .map_err(draw_err)?;
        let r = self.resolution_m;
        if !(r.is_finite() && r > 0.0) || self.nx.checked_mul(self.ny).is_none_or(|c| c > 1 << 24) {
            return Ok(());
        }
        let (e0, n0) = (
            self.center_ne_m[1] - 0.5 * self.nx as f64 * r,
            self.center_ne_m[0] - 0.5 * self.ny as f64 * r,
        );
        let mut rects = Vec::new();
        for i in 0..self.ny {
            let mut j = 0;
            while j < self.nx {
                let c = self.cell_color(i, j);
                let mut k = j + 1;
                while k < self.nx && self.cell_color(i, k) == c {
                    k += 1;
                }
                let (y0, x0) = (n0 + i as f64 * r, e0 + j as f64 * r);
                rects.push(Rectangle::new(
                    [(x0, y0), (e0 + k as f64 * r, y0 + r)],
                    rgb(c).filled(),
                ));
                j = k;
            }
        }
        chart.draw_series(rects).map_err(draw_err)?;
        Ok(())
    }

    fn cell_color(&self, i: usize, j: usize) -> Rgb {
        self.values
            .get(i * self.nx + j)
            .filter(|v| !v.is_nan())
            .map_or(NO_DATA, |v| COST_MAP.map(*v, self.value_range))
    }
}

/// Segments as white bars with a black casing, readable on any colour of the map.
fn draw_segments<'a, DB: DrawingBackend + 'a>(
    chart: &mut TopChart<'a, DB>,
    segments: &[([f64; 2], [f64; 2])],
) -> Result<(), PlotError> {
    if segments.is_empty() {
        return Ok(());
    }
    let line =
        |(a, b): &([f64; 2], [f64; 2]), s: ShapeStyle| PathElement::new(vec![en(*a), en(*b)], s);
    let casing = BLACK.stroke_width(7);
    let core = WHITE.stroke_width(4);
    chart
        .draw_series(segments.iter().map(|s| line(s, casing)))
        .map_err(draw_err)?;
    chart
        .draw_series(segments.iter().map(|s| line(s, core)))
        .map_err(draw_err)?
        .label("segments")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (24, 0)], casing)
                + PathElement::new(vec![(0, 0), (24, 0)], core)
        });
    Ok(())
}

/// The footprint: arm bars, and each prop as a faint white disc ringed in black.
fn draw_vehicle<'a, DB: DrawingBackend + 'a>(
    chart: &mut TopChart<'a, DB>,
    fp: &Footprint,
) -> Result<(), PlotError> {
    let arm = rgb(ARM).stroke_width(4);
    chart
        .draw_series(
            fp.arms_m
                .iter()
                .map(|[a, b]| PathElement::new(vec![en(*a), en(*b)], arm)),
        )
        .map_err(draw_err)?;
    chart
        .draw_series(
            fp.rotors_m
                .iter()
                .map(|p| Polygon::new(circle_en(*p, fp.prop_radius_m), WHITE.mix(0.3).filled())),
        )
        .map_err(draw_err)?;
    let ring = BLACK.stroke_width(2);
    chart
        .draw_series(fp.rotors_m.iter().map(|p| {
            let mut c = circle_en(*p, fp.prop_radius_m);
            c.push(c[0]);
            PathElement::new(c, ring)
        }))
        .map_err(draw_err)?
        .label("vehicle")
        .legend(move |(x, y)| EmptyElement::at((x + 12, y)) + Circle::new((0, 0), 7, ring));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;
    use crate::plot::RgbImage;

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

    fn color_at(img: &RgbImage, pic: &CostmapPicture, p_ne_m: [f64; 2]) -> Option<Rgb> {
        let (x, y) = pic.pixel_of(p_ne_m);
        img.pixel(x as u32, y as u32)
    }

    fn render(pic: &CostmapPicture) -> RgbImage {
        crate::plot::render_rgb(pic).unwrap()
    }

    #[test]
    fn high_cell_is_the_top_colour_and_nan_is_no_data() {
        let pic = picture();
        let img = render(&pic);
        assert_eq!((img.width, img.height), (640, 480));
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
        let img = render(&pic);
        assert_eq!(color_at(&img, &pic, [10.1, 20.5]), Some([255, 255, 255]));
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
        let img = render(&CostmapPicture::default());
        assert_eq!((img.width, img.height), (900, 760));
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
        let img = render(&bad);
        assert_eq!(img.width, 900);
    }
}
