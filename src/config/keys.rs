//! One place per key: the `section!` table that declares a config section, and the ranges and
//! value types it is built from.
//!
//! Each key is one line of a `section!` table: its doc, type, default and valid range,
//!
//! ```text
//! /// Total mass, kg.
//! mass_kg: f64 = 1.8, (x > 0);
//! ```
//!
//! and from that line come the struct field (its doc ends "Default `1.8`; > 0."), the
//! `Default` impl, the range check with its error message, and the key list the
//! `config/default.toml` test walks. Rules that relate two keys (thrust_min_n < thrust_max_n)
//! follow the table in its `rules` block.
//!
//! Ranges, with `x` the key's value (bounds are literals, `pi/2` is π/2; an integer key's
//! interval holds integers):
//!
//! | written | allowed |
//! |---|---|
//! | `(x > 0)`, `(x >= 0)` | finite and positive / non-negative |
//! | `(lo <= x <= hi)`, `(lo < x <= hi)`, `(lo < x < hi)` | [lo, hi], (lo, hi], (lo, hi) |
//! | `(each …)` | every component of an array key, e.g. `(each x > 0)` |
//! | `(not empty)` | a string with more than white space |
//! | `(any)` | every value of the type (flags, seeds, enums; cross-key rules aside) |

use super::ScanMode;

/// The set of values a key admits (see the module's table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    Any,
    Positive,
    NonNegative,
    /// Bounds and whether each end is open.
    Interval {
        lo: f64,
        lo_open: bool,
        hi: f64,
        hi_open: bool,
    },
    NonEmpty,
}

/// A key's valid range and how the docs and the error messages write it (`> 0`, `(0, 1]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Range {
    pub kind: Kind,
    /// As written in the docs, in error messages and in `config/default.toml`'s comments; empty
    /// for [`Kind::Any`].
    pub text: &'static str,
}

impl Range {
    fn admits(&self, v: f64) -> bool {
        match self.kind {
            Kind::Any => true,
            Kind::Positive => v.is_finite() && v > 0.0,
            Kind::NonNegative => v.is_finite() && v >= 0.0,
            // NaN fails every comparison; the bounds are finite, so an infinity fails too.
            Kind::Interval {
                lo,
                lo_open,
                hi,
                hi_open,
            } => {
                (if lo_open { v > lo } else { v >= lo }) && (if hi_open { v < hi } else { v <= hi })
            }
            // A number is never "not empty": a table that says so fails the defaults' check.
            Kind::NonEmpty => false,
        }
    }

    /// What the error says is allowed: `must be > 0`, `must be an integer in [2, 200]`.
    fn rule(&self, integer: bool) -> String {
        match self.kind {
            Kind::Interval { .. } if integer => format!("must be an integer in {}", self.text),
            Kind::Interval { .. } => format!("must be in {}", self.text),
            Kind::NonEmpty => "must not be empty".into(),
            Kind::Any | Kind::Positive | Kind::NonNegative => format!("must be {}", self.text),
        }
    }
}

/// A type a config key can have: how the table writes its default and how a range applies.
pub(super) trait KeyValue: Sized {
    /// The default as the table writes it (`&str` for a `String` key, else the type itself).
    type Written;
    /// The key's value from the table's default.
    fn from_written(w: Self::Written) -> Self;
    /// `None` when the value lies in `range`, else the value as the error prints it and the
    /// rule it breaks.
    fn outside(&self, range: &Range) -> Option<(String, String)>;
}

impl KeyValue for f64 {
    type Written = f64;
    fn from_written(w: f64) -> Self {
        w
    }
    fn outside(&self, range: &Range) -> Option<(String, String)> {
        (!range.admits(*self)).then(|| (self.to_string(), range.rule(false)))
    }
}

/// Integer keys: checked exactly, as every bound in the tables is far below 2^53.
macro_rules! integer_key {
    ($($t:ty),*) => {$(
        impl KeyValue for $t {
            type Written = $t;
            fn from_written(w: $t) -> Self {
                w
            }
            fn outside(&self, range: &Range) -> Option<(String, String)> {
                (!range.admits(*self as f64)).then(|| (self.to_string(), range.rule(true)))
            }
        }
    )*};
}
integer_key!(usize, u32, u64);

impl KeyValue for [f64; 3] {
    type Written = [f64; 3];
    fn from_written(w: [f64; 3]) -> Self {
        w
    }
    fn outside(&self, range: &Range) -> Option<(String, String)> {
        let each = format!("each component {}", range.rule(false));
        (!self.iter().all(|&v| range.admits(v))).then(|| (format!("{self:?}"), each))
    }
}

impl KeyValue for String {
    type Written = &'static str;
    fn from_written(w: &'static str) -> Self {
        w.to_string()
    }
    fn outside(&self, range: &Range) -> Option<(String, String)> {
        let ok = match range.kind {
            Kind::Any => true,
            Kind::NonEmpty => !self.trim().is_empty(),
            _ => false,
        };
        (!ok).then(|| (format!("{self:?}"), range.rule(false)))
    }
}

/// Keys whose every value is valid (flags, enums): only `(any)` applies.
macro_rules! unranged_key {
    ($($t:ty),*) => {$(
        impl KeyValue for $t {
            type Written = $t;
            fn from_written(w: $t) -> Self {
                w
            }
            fn outside(&self, range: &Range) -> Option<(String, String)> {
                (range.kind != Kind::Any).then(|| (format!("{self:?}"), range.rule(false)))
            }
        }
    )*};
}
unranged_key!(bool, ScanMode);

/// One key of a section's table, for the test that holds `config/default.toml` to it.
#[cfg(test)]
#[derive(Debug)]
pub(super) struct Key {
    pub name: &'static str,
    pub range: Range,
}

/// A range as written in a `section!` table: `range!(text R)` is its text, `range!(doc R)` the
/// "; R" the field's doc appends (nothing for `(any)`), `range!(value R)` the [`Range`].
macro_rules! range {
    (@make text, $text:expr, $kind:expr) => { $text };
    (@make value, $text:expr, $kind:expr) => {
        $crate::config::keys::Range { kind: $kind, text: $text }
    };
    (doc (any)) => { "" };
    (doc $r:tt) => { concat!("; ", range!(text $r)) };
    // `each` only tells the reader; the array's check applies the range to every component.
    (text (each $($r:tt)+)) => { concat!("each ", range!(text ($($r)+))) };
    (value (each $($r:tt)+)) => { range!(value ($($r)+)) };
    ($m:ident (any)) => { range!(@make $m, "", $crate::config::keys::Kind::Any) };
    ($m:ident (x > 0)) => { range!(@make $m, "> 0", $crate::config::keys::Kind::Positive) };
    ($m:ident (x >= 0)) => { range!(@make $m, ">= 0", $crate::config::keys::Kind::NonNegative) };
    ($m:ident (not empty)) => {
        range!(@make $m, "not empty", $crate::config::keys::Kind::NonEmpty)
    };
    ($m:ident ($lo:literal <= x <= pi/2)) => {
        range!(@interval $m, "[", $lo, false, "pi/2", std::f64::consts::FRAC_PI_2, false, "]")
    };
    ($m:ident ($lo:literal < x <= pi/2)) => {
        range!(@interval $m, "(", $lo, true, "pi/2", std::f64::consts::FRAC_PI_2, false, "]")
    };
    ($m:ident ($lo:literal <= x <= $hi:literal)) => {
        range!(@interval $m, "[", $lo, false, stringify!($hi), $hi, false, "]")
    };
    ($m:ident ($lo:literal < x <= $hi:literal)) => {
        range!(@interval $m, "(", $lo, true, stringify!($hi), $hi, false, "]")
    };
    ($m:ident ($lo:literal < x < $hi:literal)) => {
        range!(@interval $m, "(", $lo, true, stringify!($hi), $hi, true, ")")
    };
    (@interval $m:ident, $open:literal, $lo:literal, $lo_open:expr, $hi_text:expr, $hi:expr,
        $hi_open:expr, $close:literal) => {
        range!(
            @make $m,
            concat!($open, stringify!($lo), ", ", $hi_text, $close),
            $crate::config::keys::Kind::Interval {
                lo: $lo as f64,
                lo_open: $lo_open,
                hi: $hi as f64,
                hi_open: $hi_open,
            }
        )
    };
}

/// Declares one config section from its table of keys: the struct (serde, unknown keys
/// denied, missing keys defaulted), each field's doc with its default and range appended,
/// `Default`, `validate` (every key's range, then the `rules` block, which binds the section
/// and the [`Checker`](super::check::Checker) to the two names it gives) and, for the tests,
/// `KEYS`.
macro_rules! section {
    (
        $(#[doc = $section_doc:literal])*
        pub struct $name:ident in $section:literal {
            $(
                $(#[doc = $doc:literal])*
                $key:ident : $ty:ty = $default:expr, $range:tt;
            )*
        }
        $(rules($s:ident, $c:ident) $rules:block)?
    ) => {
        $(#[doc = $section_doc])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = concat!(" Default `", stringify!($default), "`", range!(doc $range), ".")]
                pub $key: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                use $crate::config::keys::KeyValue;
                Self {
                    $($key: <$ty as KeyValue>::from_written($default),)*
                }
            }
        }

        impl $name {
            /// Every key of the section in table order, with its range.
            #[cfg(test)]
            pub(super) const KEYS: &'static [$crate::config::keys::Key] = &[
                $($crate::config::keys::Key {
                    name: stringify!($key),
                    range: range!(value $range),
                },)*
            ];

            pub(super) fn validate(&self, out: &mut Vec<$crate::config::check::Violation>) {
                let mut checker = $crate::config::check::Checker::new($section, out);
                $(checker.check(stringify!($key), &self.$key, &range!(value $range));)*
                $(
                    let $s = self;
                    let $c = &mut checker;
                    $rules
                )?
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_read_as_written() {
        // GIVEN each form of the table WHEN read THEN its text and the values it admits.
        let r: Range = range!(value (0 < x <= 1));
        assert_eq!(r.text, "(0, 1]");
        assert!(!r.admits(0.0) && r.admits(1.0) && !r.admits(f64::NAN));
        let r: Range = range!(value (-360 <= x <= 360));
        assert_eq!(r.text, "[-360, 360]");
        assert!(r.admits(-360.0) && !r.admits(f64::INFINITY));
        let r: Range = range!(value (0 < x < 180));
        assert!(!r.admits(180.0) && r.admits(179.9));
        let r: Range = range!(value (0 < x <= pi/2));
        assert_eq!(r.text, "(0, pi/2]");
        assert!(r.admits(std::f64::consts::FRAC_PI_2));
        let r: Range = range!(value(x > 0));
        assert!(!r.admits(f64::INFINITY) && !r.admits(0.0));
        assert_eq!(range!(text (each x > 0)), "each > 0");
        assert_eq!(range!(doc(any)), "");
    }

    #[test]
    fn values_name_the_rule_they_break() {
        let ints: Range = range!(value (2 <= x <= 200));
        assert_eq!(
            1usize.outside(&ints),
            Some(("1".into(), "must be an integer in [2, 200]".into()))
        );
        let each: Range = range!(value (each x > 0));
        assert_eq!(
            [1.0, 0.0, 2.0].outside(&each),
            Some((
                "[1.0, 0.0, 2.0]".into(),
                "each component must be > 0".into()
            ))
        );
        let text: Range = range!(value (not empty));
        assert_eq!(
            " ".to_string().outside(&text),
            Some(("\" \"".into(), "must not be empty".into()))
        );
        assert_eq!(true.outside(&range!(value(any))), None);
    }
}
