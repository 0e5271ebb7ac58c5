//! The embedded font: DejaVu Sans (Bitstream Vera licence, `fonts/LICENSE-DejaVu.txt`),
//! registered with plotters as its default family `sans-serif`, so every label uses it and
//! no system font is looked up.

use plotters::style::{register_font, FontStyle};
use std::sync::Once;

static DEJAVU_SANS: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// The family name figures ask for.
pub const FAMILY: &str = "sans-serif";

/// Registers the font once per process (later calls do nothing).
pub fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file shipped in the source tree; a failure here would
        // only leave text undrawn, never stop a figure.
        let _ = register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS);
    });
}
