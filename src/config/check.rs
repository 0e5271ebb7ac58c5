//! Range checks for config values: each failure names the key path and what is allowed.

use super::keys::{KeyValue, Range};

/// One out-of-range value: `vehicle.mass_kg = -1.8: must be > 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted key path, e.g. `vehicle.mass_kg`.
    pub key: String,
    /// The offending value, printed as TOML would.
    pub value: String,
    /// What is allowed, e.g. `must be > 0`.
    pub rule: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.rule)
    }
}

/// Collects violations for one section; `key` is joined to the section name.
pub struct Checker<'a> {
    section: &'static str,
    out: &'a mut Vec<Violation>,
}

impl<'a> Checker<'a> {
    pub fn new(section: &'static str, out: &'a mut Vec<Violation>) -> Self {
        Self { section, out }
    }

    fn push(&mut self, key: &str, value: String, rule: String) {
        self.out.push(Violation {
            key: format!("{}.{}", self.section, key),
            value,
            rule,
        });
    }

    /// `v` must lie in `range` (the key's line of its section table).
    pub(super) fn check<V: KeyValue>(&mut self, key: &str, v: &V, range: &Range) {
        if let Some((value, rule)) = v.outside(range) {
            self.push(key, value, rule);
        }
    }

    /// A rule a key's own range cannot express: one relating two keys, or a multiple.
    pub fn rule(&mut self, ok: bool, key: &str, value: impl std::fmt::Display, rule: &str) {
        if !ok {
            self.push(key, value.to_string(), rule.into());
        }
    }
}

/// Where a TOML parse error is: 1-based line and column, the key path as a `"path: "`
/// prefix (empty when unknown), and the parser's message.
pub struct TomlErrorAt {
    pub line: usize,
    pub col: usize,
    pub key_prefix: String,
    pub message: String,
}

/// Locates a `toml` parse error in `text`; `key_path` names the key at a byte offset (each
/// file format knows its own tables, e.g. the scenarios' `obstacles[2]`).
pub fn locate(
    text: &str,
    e: &toml::de::Error,
    key_path: fn(&str, usize) -> Option<String>,
) -> TomlErrorAt {
    let offset = e.span().map_or(0, |s| s.start);
    let (line, col) = line_col(text, offset);
    let key_prefix = key_path(text, offset)
        .map(|k| format!("{k}: "))
        .unwrap_or_default();
    TomlErrorAt {
        line,
        col,
        key_prefix,
        message: e.message().trim().to_string(),
    }
}

/// 1-based line and column of a byte offset in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The dotted key path at a byte offset: the innermost `[table]` header above the offset
/// joined with the bare key that starts the offending line, e.g. `vehicle.mass_kgg`.
pub fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = text[line_start..line_end].trim();
    let key = line
        .split('=')
        .next()
        .map(str::trim)
        .filter(|k| !k.is_empty() && !k.starts_with('['))?;
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_path_names_table_and_key() {
        let text = "[vehicle]\nmass_kg = 1.0\n[mpc]\ndt_s = \"x\"\n";
        let at = text.find("dt_s").unwrap() + 7;
        assert_eq!(key_path_at(text, at).as_deref(), Some("mpc.dt_s"));
        assert_eq!(line_col(text, at), (4, 8));
    }

    #[test]
    fn checker_reports_path_value_and_rule() {
        let mut v = Vec::new();
        let positive: Range = range!(value(x > 0));
        Checker::new("vehicle", &mut v).check("mass_kg", &-1.8, &positive);
        assert_eq!(v[0].to_string(), "vehicle.mass_kg = -1.8: must be > 0");
    }
}
