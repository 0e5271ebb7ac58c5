//! RGB raster canvas and anti-aliased shape filling in pixel coordinates. The world → pixel
//! map of the top view (north up, east right, equal aspect) is [`super::view::TopViewMap`];
//! the shapes themselves (lines, polylines, discs, rings, polygons, markers) are built with
//! [`Shape`].
//!
//! Pixel coordinates are `[x, y]` in pixels, x to the right, y **down**, origin at the top-left
//! corner of the top-left pixel; pixel `(i, j)` covers `[i, i + 1) × [j, j + 1)`.
//!
//! Shapes (see [`Shape`]) are rasterized with 4 × 4 point samples per pixel: every piece of a
//! shape sets the samples it covers (even-odd rule within a piece), pieces are united, and the
//! pixel is blended once with coverage = covered samples / 16. A semi-transparent polyline thus
//! never darkens where its own segments overlap.

use super::shape::Shape;

/// An sRGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

pub const WHITE: Rgb = [255, 255, 255];
pub const BLACK: Rgb = [0, 0, 0];

/// Largest accepted image side, px; larger requests are clamped (no panic, bounded memory).
pub const MAX_SIDE_PX: u32 = 8192;

/// Samples per pixel along each axis.
const SS: i64 = 4;

/// An axis-aligned rectangle in pixel coordinates, `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PxRect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl PxRect {
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
}

/// An RGB8 raster image (row-major, top row first) with a clip rectangle for drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    data: Vec<u8>,
    /// Integer pixel bounds drawing is limited to: `[x0, y0, x1, y1)`.
    clip: [i64; 4],
}

impl Image {
    /// A `width × height` image filled with `background`; each side is clamped to
    /// `1..=MAX_SIDE_PX` so every image is a valid PNG.
    pub fn new(width: u32, height: u32, background: Rgb) -> Self {
        let (w, h) = (width.clamp(1, MAX_SIDE_PX), height.clamp(1, MAX_SIDE_PX));
        let data = background.repeat(w as usize * h as usize);
        Self {
            width: w,
            height: h,
            data,
            clip: [0, 0, i64::from(w), i64::from(h)],
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGB8 bytes, row-major, top row first (what a PNG encoder takes).
    pub fn pixels(&self) -> &[u8] {
        &self.data
    }

    /// The colour at pixel `(x, y)`, or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }

    /// Limit drawing to `rect` (rounded to whole pixels), or to the whole image with `None`.
    pub fn set_clip(&mut self, rect: Option<PxRect>) {
        let full = [0, 0, i64::from(self.width), i64::from(self.height)];
        self.clip = match rect {
            None => full,
            Some(r) => [
                (r.x0.round() as i64).clamp(0, full[2]),
                (r.y0.round() as i64).clamp(0, full[3]),
                (r.x1.round() as i64).clamp(0, full[2]),
                (r.y1.round() as i64).clamp(0, full[3]),
            ],
        };
    }

    /// Blend `color` over pixel `(x, y)` with weight `a` in [0, 1]; ignored outside the clip.
    pub fn blend(&mut self, x: i64, y: i64, color: Rgb, a: f64) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        if x < cx0 || y < cy0 || x >= cx1 || y >= cy1 || a.is_nan() || a <= 0.0 {
            return;
        }
        let a = a.min(1.0);
        let i = 3 * (y as usize * self.width as usize + x as usize);
        for (d, c) in self.data[i..i + 3].iter_mut().zip(color) {
            *d = (f64::from(*d) * (1.0 - a) + f64::from(c) * a).round() as u8;
        }
    }

    /// Fill the whole-pixel rectangle at `(x, y)` of size `w × h` px with an opaque colour.
    pub fn fill_rect_px(&mut self, x: i64, y: i64, w: i64, h: i64, color: Rgb) {
        let [cx0, cy0, cx1, cy1] = self.clip;
        for yy in y.max(cy0)..y.saturating_add(h).min(cy1) {
            for xx in x.max(cx0)..x.saturating_add(w).min(cx1) {
                self.blend(xx, yy, color, 1.0);
            }
        }
    }

    /// Paint `shape` in `color` with opacity in [0, 1], anti-aliased (see the module docs).
    pub fn fill(&mut self, shape: &Shape, color: Rgb, opacity: f64) {
        let Some(mut mask) = Mask::covering(shape, self.clip) else {
            return;
        };
        for piece in shape.pieces() {
            mask.add_piece(piece);
        }
        for (row, y) in (mask.y0..mask.y1).enumerate() {
            for (col, x) in (mask.x0..mask.x1).enumerate() {
                let bits = mask.bits[row * mask.w + col];
                if bits != 0 {
                    let coverage = f64::from(bits.count_ones()) / (SS * SS) as f64;
                    self.blend(x, y, color, opacity * coverage);
                }
            }
        }
    }
}

/// The 4 × 4 sample bits of each pixel of a shape's bounding box (clipped).
struct Mask {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
    w: usize,
    bits: Vec<u16>,
}

impl Mask {
    /// An empty mask over the shape's bounding box within `clip`; `None` if nothing is visible.
    fn covering(shape: &Shape, clip: [i64; 4]) -> Option<Self> {
        let b = shape.bounds()?;
        let x0 = (b[0].floor() as i64).max(clip[0]);
        let y0 = (b[1].floor() as i64).max(clip[1]);
        let x1 = (b[2].ceil() as i64).saturating_add(1).min(clip[2]);
        let y1 = (b[3].ceil() as i64).saturating_add(1).min(clip[3]);
        if x0 >= x1 || y0 >= y1 {
            return None;
        }
        let w = (x1 - x0) as usize;
        let bits = vec![0u16; w * (y1 - y0) as usize];
        Some(Self {
            x0,
            y0,
            x1,
            y1,
            w,
            bits,
        })
    }

    /// Set the samples inside one piece (its contours filled with the even-odd rule).
    fn add_piece(&mut self, contours: &[Vec<[f64; 2]>]) {
        let mut xs = Vec::new();
        for y in self.y0..self.y1 {
            for k in 0..SS {
                let sy = y as f64 + (k as f64 + 0.5) / SS as f64;
                crossings(contours, sy, &mut xs);
                for pair in xs.chunks_exact(2) {
                    self.set_span(y, k, pair[0], pair[1]);
                }
            }
        }
    }

    /// Set the samples of sub-row `k` of pixel row `y` whose centres lie in `[xa, xb)`.
    fn set_span(&mut self, y: i64, k: i64, xa: f64, xb: f64) {
        let s = SS as f64;
        let lo = ((xa * s - 0.5).ceil() as i64).max(self.x0 * SS);
        let hi = ((xb * s - 0.5).ceil() as i64).min(self.x1 * SS);
        let row = (y - self.y0) as usize * self.w;
        for sx in lo..hi {
            let col = (sx.div_euclid(SS) - self.x0) as usize;
            self.bits[row + col] |= 1 << (k * SS + sx.rem_euclid(SS));
        }
    }
}

/// The sorted x of every edge crossing of the horizontal line `y` (half-open in y, so a vertex
/// on the line is counted once).
fn crossings(contours: &[Vec<[f64; 2]>], y: f64, xs: &mut Vec<f64>) {
    xs.clear();
    for c in contours {
        for (i, p) in c.iter().enumerate() {
            let q = c[(i + 1) % c.len()];
            if (p[1] <= y) != (q[1] <= y) {
                xs.push(p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]));
            }
        }
    }
    xs.sort_by(f64::total_cmp);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(img: &Image, color: Rgb) -> usize {
        img.pixels().chunks(3).filter(|p| *p == color).count()
    }

    #[test]
    fn sizes_are_clamped_to_a_valid_image() {
        let img = Image::new(0, 100_000, WHITE);
        assert_eq!((img.width(), img.height()), (1, MAX_SIDE_PX));
        assert_eq!(img.pixel(1, 0), None);
    }

    #[test]
    fn horizontal_line_lands_on_its_rows() {
        // GIVEN a 2 px wide line along y = 10 from x = 2 to 18 (butt ends: segment without caps)
        let mut img = Image::new(20, 20, WHITE);
        let mut s = Shape::new();
        s.segment([2.0, 10.0], [18.0, 10.0], 2.0);
        img.fill(&s, BLACK, 1.0);
        // THEN rows 9 and 10 (covering y in [9, 11)) are black over x in [2, 18), nothing else.
        for x in 2..18 {
            assert_eq!(img.pixel(x, 9), Some(BLACK), "x {x}");
            assert_eq!(img.pixel(x, 10), Some(BLACK), "x {x}");
            assert_eq!(img.pixel(x, 8), Some(WHITE));
            assert_eq!(img.pixel(x, 11), Some(WHITE));
        }
        assert_eq!(count(&img, BLACK), 32);
    }

    #[test]
    fn disc_covers_its_area() {
        // A disc of radius 10 px covers about π r² = 314 px; its centre is solid, corners not.
        let mut img = Image::new(40, 40, WHITE);
        let mut s = Shape::new();
        s.disc([20.0, 20.0], 10.0);
        img.fill(&s, BLACK, 1.0);
        let ink: f64 = img
            .pixels()
            .chunks(3)
            .map(|p| 1.0 - f64::from(p[0]) / 255.0)
            .sum();
        assert!((ink - std::f64::consts::PI * 100.0).abs() < 6.0, "{ink}");
        assert_eq!(img.pixel(20, 20), Some(BLACK));
        assert_eq!(img.pixel(11, 11), Some(WHITE));
    }

    #[test]
    fn non_convex_polygon_leaves_its_notch_empty() {
        // An L: the square [0,10]² minus its upper-right quarter [5,10]×[0,5] (y down).
        let mut img = Image::new(10, 10, WHITE);
        let l = [
            [0.0, 0.0],
            [5.0, 0.0],
            [5.0, 5.0],
            [10.0, 5.0],
            [10.0, 10.0],
            [0.0, 10.0],
        ];
        let mut s = Shape::new();
        s.polygon(&l);
        img.fill(&s, BLACK, 1.0);
        assert_eq!(img.pixel(2, 2), Some(BLACK));
        assert_eq!(img.pixel(7, 7), Some(BLACK));
        assert_eq!(img.pixel(7, 2), Some(WHITE));
        assert_eq!(count(&img, BLACK), 75);
    }

    #[test]
    fn clip_limits_drawing() {
        let mut img = Image::new(10, 10, WHITE);
        img.set_clip(Some(PxRect {
            x0: 0.0,
            y0: 0.0,
            x1: 5.0,
            y1: 10.0,
        }));
        let mut s = Shape::new();
        s.rect([0.0, 0.0], [10.0, 10.0]);
        img.fill(&s, BLACK, 1.0);
        assert_eq!(count(&img, BLACK), 50);
        assert_eq!(img.pixel(6, 3), Some(WHITE));
    }

    #[test]
    fn non_finite_and_huge_shapes_do_not_panic() {
        let mut img = Image::new(10, 10, WHITE);
        let mut s = Shape::new();
        s.polygon(&[[f64::NAN, 0.0], [1.0, 1.0], [2.0, 0.0]]);
        s.disc([5.0, 5.0], f64::INFINITY);
        s.segment([-1e300, 5.0], [1e300, 5.0], 2.0);
        img.fill(&s, BLACK, f64::NAN);
        img.fill(&s, BLACK, 1.0);
        assert!(count(&img, BLACK) >= 10);
    }
}
