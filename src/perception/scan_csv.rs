//! Scan files: CSV with the header `angle_rad,range_m` (optionally `,quality`), one return
//! per line, bearing in the body frame (positive clockwise from the nose seen from above).
//! A leading `revolution` column (as `lidar-dump` prints) holds several revolutions in one
//! file: [`parse_scans_csv`] splits them where the index changes.
//! `inf`, `nan` and `0` ranges are invalid returns, kept as they are; a line that does not
//! parse is an error naming its line number. Blank lines are skipped. Quality is all or
//! nothing per revolution: an empty quality field drops it for that revolution.

use super::types::Scan;
use std::path::{Path, PathBuf};

/// Why a scan file could not be read. Every variant names the file; lines are 1-based.
#[derive(Debug, thiserror::Error)]
pub enum ScanCsvError {
    // The OS error is in the message, not a `source`, so an error chain prints it once.
    /// The file could not be read.
    #[error("{file}: cannot read: {error}")]
    Io {
        /// The file.
        file: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// The first line is not a header this reader knows.
    #[error("{file}:1: expected the header `{expected}`, found {found:?}")]
    Header {
        /// The file.
        file: PathBuf,
        /// The header(s) expected.
        expected: &'static str,
        /// The first line as found.
        found: String,
    },
    /// A data line does not parse.
    #[error("{file}:{line}: {message}")]
    Line {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
}

/// Reads a one-revolution scan file; the scan's stamp is 0.
///
/// # Errors
/// [`ScanCsvError`] naming the file and, for content errors, the line.
pub fn read_scan_csv(path: &Path) -> Result<Scan, ScanCsvError> {
    parse_scan_csv(&read(path)?, path)
}

/// Reads a scan file of one or more revolutions (`[revolution,]angle_rad,range_m[,quality]`);
/// revolution k (in file order) is stamped k seconds.
///
/// # Errors
/// As [`read_scan_csv`].
pub fn read_scans_csv(path: &Path) -> Result<Vec<Scan>, ScanCsvError> {
    parse_scans_csv(&read(path)?, path)
}

fn read(path: &Path) -> Result<String, ScanCsvError> {
    std::fs::read_to_string(path).map_err(|error| ScanCsvError::Io {
        file: path.to_path_buf(),
        error,
    })
}

/// Parses one-revolution scan CSV text; `file` is used only in error messages.
///
/// # Errors
/// As [`read_scan_csv`].
pub fn parse_scan_csv(text: &str, file: &Path) -> Result<Scan, ScanCsvError> {
    let scans = parse(text, file, false)?;
    Ok(scans.into_iter().next().unwrap_or_else(|| Scan {
        quality: header_has_quality(text).then(Vec::new),
        ..Scan::default()
    }))
}

/// Parses scan CSV text of one or more revolutions; `file` is used only in error messages.
///
/// # Errors
/// As [`read_scan_csv`].
pub fn parse_scans_csv(text: &str, file: &Path) -> Result<Vec<Scan>, ScanCsvError> {
    parse(text, file, true)
}

/// The columns of a header: (has a revolution column, has a quality column).
fn columns(header: &str, allow_revolution: bool) -> Option<(bool, bool)> {
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let (with_rev, rest) = match cols.split_first() {
        Some((&"revolution", rest)) if allow_revolution => (true, rest),
        _ => (false, &cols[..]),
    };
    match rest {
        ["angle_rad", "range_m"] => Some((with_rev, false)),
        ["angle_rad", "range_m", "quality"] => Some((with_rev, true)),
        _ => None,
    }
}

fn header_line(text: &str) -> &str {
    text.lines()
        .next()
        .unwrap_or("")
        .trim()
        .trim_start_matches('\u{feff}')
}

fn header_has_quality(text: &str) -> bool {
    columns(header_line(text), false).is_some_and(|(_, q)| q)
}

fn parse(text: &str, file: &Path, allow_revolution: bool) -> Result<Vec<Scan>, ScanCsvError> {
    let header = header_line(text);
    let Some((with_rev, with_quality)) = columns(header, allow_revolution) else {
        return Err(ScanCsvError::Header {
            file: file.to_path_buf(),
            expected: if allow_revolution {
                "[revolution,]angle_rad,range_m[,quality]"
            } else {
                "angle_rad,range_m` or `angle_rad,range_m,quality"
            },
            found: header.chars().take(80).collect(),
        });
    };
    let mut scans: Vec<(u64, Scan)> = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let row =
            parse_line(line, with_rev, with_quality).map_err(|message| ScanCsvError::Line {
                file: file.to_path_buf(),
                line: i + 1,
                message,
            })?;
        push(&mut scans, row, with_quality);
    }
    Ok(scans.into_iter().map(|(_, s)| s).collect())
}

/// One parsed data line: revolution index, bearing, range, quality.
struct Row {
    revolution: u64,
    angle_rad: f64,
    range_m: f64,
    quality: Option<u8>,
}

/// Appends a row, starting a new revolution where the index changes.
fn push(scans: &mut Vec<(u64, Scan)>, row: Row, with_quality: bool) {
    if scans.last().is_none_or(|(k, _)| *k != row.revolution) {
        let scan = Scan {
            stamp_s: scans.len() as f64,
            quality: with_quality.then(Vec::new),
            ..Scan::default()
        };
        scans.push((row.revolution, scan));
    }
    let Some((_, s)) = scans.last_mut() else {
        return;
    };
    s.angles_rad.push(row.angle_rad);
    s.ranges_m.push(row.range_m);
    match row.quality {
        Some(q) => s.quality.iter_mut().for_each(|qs| qs.push(q)),
        None => s.quality = None,
    }
}

/// One data line; the error says what is wrong with it.
fn parse_line(line: &str, with_rev: bool, with_quality: bool) -> Result<Row, String> {
    let all: Vec<&str> = line.split(',').map(str::trim).collect();
    let expected = 2 + usize::from(with_rev) + usize::from(with_quality);
    if all.len() != expected {
        return Err(format!(
            "expected {expected} fields, found {} in {line:?}",
            all.len()
        ));
    }
    let revolution = match with_rev {
        true => all[0]
            .parse()
            .map_err(|_| format!("revolution {:?} is not a non-negative integer", all[0]))?,
        false => 0,
    };
    let fields = &all[usize::from(with_rev)..];
    let angle_rad: f64 = fields[0]
        .parse()
        .map_err(|_| format!("angle_rad {:?} is not a number", fields[0]))?;
    if !angle_rad.is_finite() {
        return Err(format!("angle_rad {:?} must be finite", fields[0]));
    }
    let range_m: f64 = fields[1].parse().map_err(|_| {
        format!(
            "range_m {:?} is not a number (use inf, nan or 0 for no return)",
            fields[1]
        )
    })?;
    let quality = match fields.get(2) {
        Some(q) if !q.is_empty() => Some(
            q.parse()
                .map_err(|_| format!("quality {q:?} is not an integer in 0..=255"))?,
        ),
        _ => None,
    };
    Ok(Row {
        revolution,
        angle_rad,
        range_m,
        quality,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scan, ScanCsvError> {
        parse_scan_csv(text, Path::new("s.csv"))
    }

    #[test]
    fn invalid_returns_are_kept_not_errors() {
        let s = parse("angle_rad,range_m\n0.0,1.5\n0.1,inf\n0.2,nan\n\n0.3,0\n").unwrap();
        assert_eq!(s.angles_rad, vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(s.ranges_m[0], 1.5);
        assert!(s.ranges_m[1].is_infinite() && s.ranges_m[2].is_nan() && s.ranges_m[3] == 0.0);
        assert_eq!(s.quality, None);
    }

    #[test]
    fn quality_column_is_read() {
        let s = parse("angle_rad, range_m, quality\r\n0.5, 2.0, 47\r\n").unwrap();
        assert_eq!(s.quality, Some(vec![47]));
    }

    #[test]
    fn malformed_line_names_its_number() {
        let e = parse("angle_rad,range_m\n0.0,1.0\n0.1,abc\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.csv:3: range_m \"abc\" is not a number"),
            "{e}"
        );
        let e = parse("angle_rad,range_m\n0.0\n").unwrap_err().to_string();
        assert!(e.starts_with("s.csv:2: expected 2 fields, found 1"), "{e}");
        let e = parse("angle_rad,range_m,quality\n0.0,1.0,300\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.csv:2: quality \"300\""), "{e}");
        let e = parse("angle_rad,range_m\nnan,1.0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.csv:2: angle_rad \"nan\" must be finite"),
            "{e}"
        );
    }

    #[test]
    fn missing_or_wrong_header_is_an_error() {
        for text in ["", "0.0,1.0\n", "range_m,angle_rad\n"] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("s.csv:1: expected the header"), "{e}");
        }
    }

    #[test]
    fn revolution_column_splits_scans() {
        let text = "revolution,angle_rad,range_m,quality\n0,0.0,1.5,\n0,1.0,2.0,\n3,0.5,1.0,9\n";
        let s = parse_scans_csv(text, Path::new("s.csv")).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].angles_rad, vec![0.0, 1.0]);
        assert_eq!(s[0].quality, None, "an empty quality field drops it");
        assert_eq!((s[1].stamp_s, s[1].quality.clone()), (1.0, Some(vec![9])));
        let e = parse_scans_csv("revolution,angle_rad,range_m\n-1,0,1\n", Path::new("s.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.csv:2: revolution \"-1\""), "{e}");
    }

    #[test]
    fn one_revolution_reader_rejects_the_revolution_column() {
        let e = parse("revolution,angle_rad,range_m\n0,0,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.csv:1: expected the header"), "{e}");
        assert_eq!(
            parse("angle_rad,range_m,quality\n").unwrap().quality,
            Some(vec![])
        );
    }
}
