//! A small hand-drawn 5 × 9 bitmap font and text drawing at integer scale.
//!
//! Each glyph is 5 columns wide; rows 0–6 hold capitals and digits (baseline under row 6),
//! rows 7–8 the descenders of `g j p q y , _`. A character without a glyph is drawn as an
//! outlined box, so unknown input is visible and never a panic. Sizes below are in pixels at
//! scale 1; everything multiplies by `scale`.

use super::canvas::{Image, Rgb};

/// Glyph cell width and the advance from one character to the next, px at scale 1.
pub const GLYPH_W: u32 = 5;
pub const ADVANCE: u32 = 6;
/// Cap height (rows 0–6), px at scale 1.
pub const CAP_H: u32 = 7;

/// `'#'` is ink; missing trailing rows are blank. One glyph per line, so the table reads
/// as a table.
#[rustfmt::skip]
const GLYPHS: &[(char, &[&str])] = &[
    ('0', &[".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."]),
    ('1', &["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."]),
    ('2', &[".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"]),
    ('3', &["#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."]),
    ('4', &["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."]),
    ('5', &["#####", "#....", "####.", "....#", "....#", "#...#", ".###."]),
    ('6', &["..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."]),
    ('7', &["#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."]),
    ('8', &[".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."]),
    ('9', &[".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."]),
    ('A', &[".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"]),
    ('B', &["####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."]),
    ('C', &[".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."]),
    ('D', &["###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."]),
    ('E', &["#####", "#....", "#....", "####.", "#....", "#....", "#####"]),
    ('F', &["#####", "#....", "#....", "####.", "#....", "#....", "#...."]),
    ('G', &[".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"]),
    ('H', &["#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"]),
    ('I', &[".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."]),
    ('J', &["..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."]),
    ('K', &["#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"]),
    ('L', &["#....", "#....", "#....", "#....", "#....", "#....", "#####"]),
    ('M', &["#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"]),
    ('N', &["#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"]),
    ('O', &[".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."]),
    ('P', &["####.", "#...#", "#...#", "####.", "#....", "#....", "#...."]),
    ('Q', &[".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"]),
    ('R', &["####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"]),
    ('S', &[".####", "#....", "#....", ".###.", "....#", "....#", "####."]),
    ('T', &["#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."]),
    ('U', &["#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."]),
    ('V', &["#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."]),
    ('W', &["#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."]),
    ('X', &["#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"]),
    ('Y', &["#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."]),
    ('Z', &["#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"]),
    ('a', &[".....", ".....", ".###.", "....#", ".####", "#...#", ".####"]),
    ('b', &["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."]),
    ('c', &[".....", ".....", ".###.", "#....", "#....", "#...#", ".###."]),
    ('d', &["....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"]),
    ('e', &[".....", ".....", ".###.", "#...#", "#####", "#....", ".###."]),
    ('f', &["..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."]),
    ('g', &[".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."]),
    ('h', &["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"]),
    ('i', &["..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."]),
    ('j', &["...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."]),
    ('k', &["#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."]),
    ('l', &[".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."]),
    ('m', &[".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#"]),
    ('n', &[".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"]),
    ('o', &[".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."]),
    ('p', &[".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."]),
    ('q', &[".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"]),
    ('r', &[".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."]),
    ('s', &[".....", ".....", ".####", "#....", ".###.", "....#", "####."]),
    ('t', &[".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."]),
    ('u', &[".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"]),
    ('v', &[".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."]),
    ('w', &[".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."]),
    ('x', &[".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"]),
    ('y', &[".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."]),
    ('z', &[".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"]),
    ('.', &[".....", ".....", ".....", ".....", ".....", ".##..", ".##.."]),
    (',', &[".....", ".....", ".....", ".....", ".....", ".##..", ".##..", "..#..", ".#..."]),
    ('-', &[".....", ".....", ".....", "#####", ".....", ".....", "....."]),
    ('+', &[".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."]),
    (':', &[".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."]),
    ('/', &[".....", "....#", "...#.", "..#..", ".#...", "#....", "....."]),
    ('(', &["...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."]),
    (')', &[".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."]),
    ('=', &[".....", ".....", "#####", ".....", "#####", ".....", "....."]),
    ('_', &[".....", ".....", ".....", ".....", ".....", ".....", ".....", "#####"]),
    ('%', &["##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"]),
    (' ', &[]),
];

/// Outlined box for characters without a glyph.
const UNKNOWN: &[&str] = &[
    "#####", "#...#", "#...#", "#...#", "#...#", "#...#", "#####",
];

/// Horizontal placement of a text relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical placement relative to the anchor, measured on the capitals (rows 0–6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    Top,
    Middle,
    Bottom,
}

/// How to draw a text: integer scale (≥ 1), colour and alignment to the anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextStyle {
    pub scale: u32,
    pub color: Rgb,
    pub h: HAlign,
    pub v: VAlign,
}

/// The rows of `c`'s glyph, or the unknown-character box.
pub fn glyph(c: char) -> &'static [&'static str] {
    GLYPHS
        .iter()
        .find(|(g, _)| *g == c)
        .map_or(UNKNOWN, |(_, rows)| rows)
}

/// Whether `c` has its own glyph.
pub fn has_glyph(c: char) -> bool {
    GLYPHS.iter().any(|(g, _)| *g == c)
}

/// Width of `text` drawn at `scale`, px (no trailing spacing).
pub fn text_width_px(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    if n == 0 {
        0
    } else {
        scale
            .max(1)
            .saturating_mul((n - 1).saturating_mul(ADVANCE).saturating_add(GLYPH_W))
    }
}

/// The ink cells of `text` as `(column, row)` at scale 1, left edge of the first glyph at 0.
fn ink(text: &str) -> impl Iterator<Item = (u32, u32)> + '_ {
    text.chars().enumerate().flat_map(|(i, c)| {
        let x0 = i as u32 * ADVANCE;
        glyph(c).iter().enumerate().flat_map(move |(row, bits)| {
            bits.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'#')
                .map(move |(col, _)| (x0 + col as u32, row as u32))
        })
    })
}

/// Draw `text` with its anchor at `at` (pixel coordinates), left to right.
pub fn draw_text(img: &mut Image, text: &str, at: [f64; 2], style: &TextStyle) {
    let s = style.scale.max(1);
    let w = f64::from(text_width_px(text, s));
    let h = f64::from(CAP_H * s);
    let x0 = match style.h {
        HAlign::Left => at[0],
        HAlign::Center => at[0] - 0.5 * w,
        HAlign::Right => at[0] - w,
    };
    let y0 = match style.v {
        VAlign::Top => at[1],
        VAlign::Middle => at[1] - 0.5 * h,
        VAlign::Bottom => at[1] - h,
    };
    let (x0, y0, s) = (x0.round() as i64, y0.round() as i64, i64::from(s));
    for (col, row) in ink(text) {
        let (c, r) = (i64::from(col), i64::from(row));
        img.fill_rect_px(x0 + c * s, y0 + r * s, s, s, style.color);
    }
}

/// Draw `text` turned 90° counter-clockwise (reading bottom to top, as a vertical axis
/// title), centred on `center` along its length and across its capitals.
pub fn draw_text_up(img: &mut Image, text: &str, center: [f64; 2], scale: u32, color: Rgb) {
    let s = scale.max(1);
    let w = f64::from(text_width_px(text, s));
    let h = f64::from(CAP_H * s);
    // Unrotated (col, row) maps to (x, y) = (left + row, bottom - col).
    let left = (center[0] - 0.5 * h).round() as i64;
    let bottom = (center[1] + 0.5 * w).round() as i64;
    let s = i64::from(s);
    for (col, row) in ink(text) {
        let (c, r) = (i64::from(col), i64::from(row));
        img.fill_rect_px(left + r * s, bottom - (c + 1) * s, s, s, color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::canvas::{BLACK, WHITE};

    fn inked(img: &Image) -> usize {
        img.pixels().chunks(3).filter(|p| p[0] == 0).count()
    }

    const STYLE: TextStyle = TextStyle {
        scale: 2,
        color: BLACK,
        h: HAlign::Left,
        v: VAlign::Top,
    };

    #[test]
    fn every_required_character_has_a_distinct_glyph() {
        let required = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz.-+:/()=_% ";
        for c in required.chars() {
            assert!(has_glyph(c), "missing {c:?}");
            assert!(glyph(c).iter().all(|r| r.len() == 5), "{c:?} is not 5 wide");
            assert!(glyph(c).len() <= 9, "{c:?} is taller than 9 rows");
        }
        let mut seen: Vec<_> = GLYPHS.iter().map(|(_, rows)| *rows).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), GLYPHS.len(), "two characters share a bitmap");
    }

    #[test]
    fn text_renders_ink_inside_its_box() {
        let mut img = Image::new(100, 40, WHITE);
        draw_text(&mut img, "Ab1", [10.0, 5.0], &STYLE);
        // "A" alone has 20 ink cells; at scale 2 each is 4 px.
        assert!(inked(&img) > 3 * 20, "{}", inked(&img));
        assert_eq!(text_width_px("Ab1", 2), 2 * (2 * 6 + 5));
        // Nothing left of the anchor or right of the width.
        for y in 0..40 {
            assert_eq!(img.pixel(9, y), Some(WHITE));
            assert_eq!(img.pixel(10 + 34, y), Some(WHITE));
        }
    }

    #[test]
    fn right_and_middle_alignment_move_the_box() {
        let mut img = Image::new(60, 30, WHITE);
        let style = TextStyle {
            h: HAlign::Right,
            v: VAlign::Middle,
            ..STYLE
        };
        draw_text(&mut img, "I", [50.0, 15.0], &style);
        // "I" spans columns 1..4 of its 5 × 2 px cell ending at x = 50, rows 15 ± 7.
        assert_eq!(img.pixel(49, 15), Some(WHITE));
        assert_eq!(img.pixel(45, 15), Some(BLACK));
        assert_eq!(img.pixel(45, 7), Some(WHITE));
        assert_eq!(img.pixel(45, 8), Some(BLACK));
    }

    #[test]
    fn unknown_characters_and_odd_input_do_not_panic() {
        let mut img = Image::new(50, 50, WHITE);
        draw_text(&mut img, "µ°€\u{0}", [-1e9, f64::NAN], &STYLE);
        draw_text(&mut img, "", [0.0, 0.0], &STYLE);
        assert_eq!(inked(&img), 0);
        draw_text(&mut img, "€", [0.0, 0.0], &STYLE);
        assert!(inked(&img) > 0, "an unknown character is drawn as a box");
        draw_text_up(&mut img, "north (m)", [25.0, 25.0], 1, BLACK);
    }

    #[test]
    fn vertical_text_is_taller_than_wide() {
        let mut img = Image::new(40, 120, WHITE);
        draw_text_up(&mut img, "HHHH", [20.0, 60.0], 2, BLACK);
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for y in 0..120 {
            for x in 0..40 {
                if img.pixel(x, y) == Some(BLACK) {
                    xs.push(x);
                    ys.push(y);
                }
            }
        }
        let span = |v: &[u32]| v.iter().max().unwrap() - v.iter().min().unwrap() + 1;
        assert_eq!(span(&xs), 14);
        assert_eq!(span(&ys), text_width_px("HHHH", 2));
    }
}
