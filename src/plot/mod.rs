//! The project's pictures as PNG: cost maps and top views of flights (DESIGN.md §2).
//!
//! Everything here is pure (it builds an [`Image`] in memory) except [`save_png`], the one
//! function that writes a file. World content is drawn in the top view of the NED world:
//! north up, east right, equal aspect ([`view`]).

pub mod canvas;
pub mod colormap;
pub mod costmap;
pub mod figure;
pub mod font;
pub mod legend;
pub mod shape;
pub mod trajectory;
pub mod view;

pub use canvas::{Image, PxRect, Rgb};
pub use costmap::{render_costmap, CostmapPicture};
pub use shape::Shape;
pub use trajectory::{render_top_view, TopView};
pub use view::{Bounds, TopViewMap};

use std::path::{Path, PathBuf};

/// Why a picture could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{file}: cannot encode PNG: {source}")]
    Encode {
        file: PathBuf,
        #[source]
        source: png::EncodingError,
    },
    #[error("{file}: cannot write: {source}")]
    Write {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The PNG (8-bit RGB) bytes of `image`.
///
/// # Errors
/// The encoder's error, which for an in-memory buffer does not happen in practice.
pub fn encode_png(image: &Image) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, image.width(), image.height());
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(image.pixels())?;
    writer.finish()?;
    Ok(bytes)
}

/// Write `image` to `path` as a PNG, replacing any existing file.
///
/// # Errors
/// [`PlotError::Encode`] or [`PlotError::Write`], both naming `path`.
pub fn save_png(image: &Image, path: &Path) -> Result<(), PlotError> {
    let file = path.to_path_buf();
    let bytes = encode_png(image).map_err(|source| PlotError::Encode {
        file: file.clone(),
        source,
    })?;
    std::fs::write(path, bytes).map_err(|source| PlotError::Write { file, source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn png_round_trips_through_the_decoder() {
        // GIVEN a 7 × 3 image with a known pixel pattern
        let mut img = Image::new(7, 3, [10, 20, 30]);
        img.fill_rect_px(2, 1, 3, 1, [200, 100, 0]);
        let path = std::env::temp_dir().join(format!(
            "morphoplan-plot-roundtrip-{}-{:?}.png",
            std::process::id(),
            std::thread::current().id()
        ));
        // WHEN saved and decoded again
        save_png(&img, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        let mut reader = png::Decoder::new(Cursor::new(bytes)).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        // THEN size, colour type and every byte match
        assert_eq!((info.width, info.height), (7, 3));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], img.pixels());
    }

    #[test]
    fn save_errors_name_the_file() {
        let img = Image::new(2, 2, [0, 0, 0]);
        let path = Path::new("/nonexistent-dir-for-morphoplan/x.png");
        let e = save_png(&img, path).unwrap_err().to_string();
        assert!(
            e.starts_with("/nonexistent-dir-for-morphoplan/x.png: cannot write"),
            "{e}"
        );
    }
}
