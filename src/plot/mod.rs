//! The project's figures on `plotters`: cost maps and flights (a top view and a panel over
//! time), as PNG or SVG by the output file's extension, with an embedded open font (DejaVu
//! Sans, its licence in `src/plot/fonts/LICENSE-DejaVu.txt`).
//!
//! A figure is data ([`CostmapPicture`], [`TopView`]) plus a pure drawing function
//! ([`Figure::draw`]) onto any plotters backend; [`save`] is the one function that writes a
//! file. World content is a top view of the NED world: north up, east right, equal aspect.

pub mod colormap;
pub mod costmap;
pub mod flight;
mod fonts;
pub mod frame;
mod marks;
pub mod timeline;
pub mod view;

pub use colormap::Rgb;
pub use costmap::CostmapPicture;
pub use flight::{ContactMark, TopView};
pub use timeline::Timeline;
pub use view::Bounds;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Largest side of a figure, px.
pub const MAX_SIDE_PX: u32 = 8192;

/// Why a figure could not be drawn or saved.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters could not draw the figure.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The file name ends in neither `.png` nor `.svg`.
    #[error("{file}: unknown picture format (use .png or .svg)")]
    Format {
        /// The file.
        file: PathBuf,
    },
    /// The PNG encoder failed.
    #[error("{file}: cannot encode PNG: {source}")]
    Encode {
        /// The file.
        file: PathBuf,
        /// What the encoder said.
        #[source]
        source: png::EncodingError,
    },
    /// The file could not be written.
    #[error("{file}: cannot write: {source}")]
    Write {
        /// The file.
        file: PathBuf,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
}

/// A drawing error of any backend, as text.
pub(crate) fn draw_err<E: std::error::Error + Send + Sync>(
    e: DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Something drawable at a fixed size.
pub trait Figure {
    /// `[width, height]`, px (clamped to 1 … [`MAX_SIDE_PX`]).
    fn size_px(&self) -> [u32; 2];

    /// Draws the whole figure on `root` (already the figure's size).
    ///
    /// # Errors
    /// [`PlotError::Draw`] when the backend fails.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

fn clamped(size: [u32; 2]) -> (u32, u32) {
    (size[0].clamp(1, MAX_SIDE_PX), size[1].clamp(1, MAX_SIDE_PX))
}

/// An 8-bit RGB picture in memory (rows top to bottom).
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Row-major RGB bytes, 3 per pixel.
    pub pixels: Vec<u8>,
}

impl RgbImage {
    /// The pixel at `(x, y)`, `None` outside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]])
    }
}

/// Draws `fig` into a bitmap.
///
/// # Errors
/// [`PlotError::Draw`].
pub fn render_rgb(fig: &impl Figure) -> Result<RgbImage, PlotError> {
    fonts::register();
    let (w, h) = clamped(fig.size_px());
    let mut pixels = vec![255u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(RgbImage {
        width: w,
        height: h,
        pixels,
    })
}

/// Draws `fig` as SVG text.
///
/// # Errors
/// [`PlotError::Draw`].
pub fn render_svg(fig: &impl Figure) -> Result<String, PlotError> {
    fonts::register();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, clamped(fig.size_px())).into_drawing_area();
        fig.draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

/// The PNG (8-bit RGB) bytes of `img`.
///
/// # Errors
/// The encoder's error (for an in-memory buffer it does not happen in practice).
pub fn encode_png(img: &RgbImage) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(&img.pixels)?;
    writer.finish()?;
    Ok(bytes)
}

/// Writes `fig` to `path`, PNG or SVG by its extension, replacing any existing file.
///
/// # Errors
/// [`PlotError::Format`] for another extension, [`PlotError::Encode`] or
/// [`PlotError::Write`] naming `path`, [`PlotError::Draw`].
pub fn save(fig: &impl Figure, path: &Path) -> Result<(), PlotError> {
    let file = path.to_path_buf();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("png") => encode_png(&render_rgb(fig)?).map_err(|source| PlotError::Encode {
            file: file.clone(),
            source,
        })?,
        Some("svg") => render_svg(fig)?.into_bytes(),
        _ => return Err(PlotError::Format { file }),
    };
    std::fs::write(path, bytes).map_err(|source| PlotError::Write { file, source })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Square;

    impl Figure for Square {
        fn size_px(&self) -> [u32; 2] {
            [7, 3]
        }
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
            root.fill(&RGBColor(10, 20, 30)).map_err(draw_err)?;
            root.draw(&Rectangle::new(
                [(2, 1), (4, 2)],
                RGBColor(200, 100, 0).filled(),
            ))
            .map_err(draw_err)
        }
    }

    #[test]
    fn png_round_trips_through_the_decoder_and_svg_is_svg() {
        let img = render_rgb(&Square).unwrap();
        assert_eq!(img.pixel(0, 0), Some([10, 20, 30]));
        assert_eq!(img.pixel(3, 1), Some([200, 100, 0]));
        let bytes = encode_png(&img).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (7, 3));
        assert_eq!(&buf[..info.buffer_size()], &img.pixels[..]);
        assert!(render_svg(&Square).unwrap().starts_with("<svg"));
    }

    #[test]
    fn save_errors_name_the_file() {
        let e = save(&Square, Path::new("/nonexistent-dir-for-morphoplan/x.png"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("/nonexistent-dir-for-morphoplan/x.png: cannot write"),
            "{e}"
        );
        let e = save(&Square, Path::new("x.gif")).unwrap_err().to_string();
        assert!(e.contains("x.gif") && e.contains(".svg"), "{e}");
    }
}
