//! Scan files: CSV with the header `angle_rad,range_m` (optionally `,quality`), one return
//! per line, bearing in the body frame (positive clockwise from the nose seen from above).
//! `inf`, `nan` and `0` ranges are invalid returns, kept as they are; a line that does not
//! parse is an error naming its line number. Blank lines are skipped.

use super::types::Scan;
use std::path::{Path, PathBuf};

/// Why a scan file could not be read. Every variant names the file; lines are 1-based.
#[derive(Debug, thiserror::Error)]
pub enum ScanCsvError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:1: expected the header `angle_rad,range_m` or `angle_rad,range_m,quality`, found {found:?}")]
    Header { file: PathBuf, found: String },
    #[error("{file}:{line}: {message}")]
    Line {
        file: PathBuf,
        line: usize,
        message: String,
    },
}

/// Reads a scan file; the scan's stamp is 0.
///
/// # Errors
/// [`ScanCsvError`] naming the file and, for content errors, the line.
pub fn read_scan_csv(path: &Path) -> Result<Scan, ScanCsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScanCsvError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_scan_csv(&text, path)
}

/// Parses scan CSV text; `file` is used only in error messages.
///
/// # Errors
/// As [`read_scan_csv`].
pub fn parse_scan_csv(text: &str, file: &Path) -> Result<Scan, ScanCsvError> {
    let mut lines = text.lines().enumerate();
    let header = lines
        .next()
        .map_or("", |(_, l)| l)
        .trim()
        .trim_start_matches('\u{feff}');
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let with_quality = match columns.as_slice() {
        ["angle_rad", "range_m"] => false,
        ["angle_rad", "range_m", "quality"] => true,
        _ => {
            return Err(ScanCsvError::Header {
                file: file.to_path_buf(),
                found: header.chars().take(80).collect(),
            })
        }
    };
    let mut scan = Scan {
        quality: with_quality.then(Vec::new),
        ..Scan::default()
    };
    for (i, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        parse_line(line, &mut scan).map_err(|message| ScanCsvError::Line {
            file: file.to_path_buf(),
            line: i + 1,
            message,
        })?;
    }
    Ok(scan)
}

/// One data line into `scan`; the error says what is wrong with it.
fn parse_line(line: &str, scan: &mut Scan) -> Result<(), String> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    let expected = if scan.quality.is_some() { 3 } else { 2 };
    if fields.len() != expected {
        return Err(format!(
            "expected {expected} fields, found {} in {line:?}",
            fields.len()
        ));
    }
    let angle: f64 = fields[0]
        .parse()
        .map_err(|_| format!("angle_rad {:?} is not a number", fields[0]))?;
    if !angle.is_finite() {
        return Err(format!("angle_rad {:?} must be finite", fields[0]));
    }
    let range: f64 = fields[1].parse().map_err(|_| {
        format!(
            "range_m {:?} is not a number (use inf, nan or 0 for no return)",
            fields[1]
        )
    })?;
    if let Some(q) = scan.quality.as_mut() {
        let v: u8 = fields[2]
            .parse()
            .map_err(|_| format!("quality {:?} is not an integer in 0..=255", fields[2]))?;
        q.push(v);
    }
    scan.angles_rad.push(angle);
    scan.ranges_m.push(range);
    Ok(())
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
}
