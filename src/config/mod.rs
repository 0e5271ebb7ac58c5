//! Typed, validated configuration (`config/default.toml` documents every key).
//!
//! Every key carries its unit in its name. Unknown keys and wrong types are rejected by serde
//! (`deny_unknown_fields`), out-of-range values by [`Config::validate`]; every error names the
//! file, the dotted key path and what is allowed. A missing key takes its default, so a user file
//! only needs the keys it changes.

pub(crate) mod check;
mod sections;

pub use check::Violation;
pub use sections::*;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The whole configuration, one struct per TOML section.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub vehicle: VehicleConfig,
    pub mpc: MpcConfig,
    pub cost: CostConfig,
    pub perception: PerceptionConfig,
    pub reference: ReferenceConfig,
    pub lidar: LidarConfig,
    pub link: LinkConfig,
    pub sim: SimConfig,
    pub safety: SafetyConfig,
    pub log: LogConfig,
}

/// Why a configuration could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The message carries the OS error itself (it is not chained as a source, so callers that
    /// print the chain do not repeat it).
    #[error("{file}: cannot read: {error}")]
    Io {
        file: PathBuf,
        error: std::io::Error,
    },
    /// Malformed TOML, an unknown key or a wrong type; `line`/`col` are 1-based.
    #[error("{file}:{line}:{col}: {key_prefix}{message}")]
    Parse {
        file: PathBuf,
        line: usize,
        col: usize,
        key_prefix: String,
        message: String,
    },
    /// Values parsed but out of range; every violation is listed.
    #[error("{file}: {}", list(violations))]
    Invalid {
        file: PathBuf,
        violations: Vec<Violation>,
    },
}

fn list(v: &[Violation]) -> String {
    v.iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

impl Config {
    /// Reads and validates a TOML file.
    ///
    /// # Errors
    /// [`ConfigError`] naming the file and, where it applies, line, column and key path.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Io {
            file: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates TOML text; `file` is only used in error messages.
    ///
    /// # Errors
    /// As [`Config::load`].
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| {
            let at = check::locate(text, &e, check::key_path_at);
            ConfigError::Parse {
                file: file.to_path_buf(),
                line: at.line,
                col: at.col,
                key_prefix: at.key_prefix,
                message: at.message,
            }
        })?;
        let violations = cfg.validate();
        if violations.is_empty() {
            Ok(cfg)
        } else {
            Err(ConfigError::Invalid {
                file: file.to_path_buf(),
                violations,
            })
        }
    }

    /// Every out-of-range value, including rules that span keys (thrust_min < thrust_max …).
    pub fn validate(&self) -> Vec<Violation> {
        let mut out = Vec::new();
        self.vehicle.validate(&mut out);
        self.mpc.validate(&mut out);
        self.cost.validate(&mut out);
        self.perception.validate(&mut out);
        self.reference.validate(&mut out);
        self.lidar.validate(&mut out);
        self.link.validate(&mut out);
        self.sim.validate(&mut out);
        self.safety.validate(&mut out);
        self.log.validate(&mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFAULT_TOML: &str = include_str!("../../config/default.toml");

    #[test]
    fn default_file_is_exactly_default_struct() {
        let cfg = Config::from_toml_str(DEFAULT_TOML, Path::new("config/default.toml")).unwrap();
        assert_eq!(cfg, Config::default());
    }

    #[test]
    fn default_struct_is_valid() {
        assert!(Config::default().validate().is_empty());
    }

    #[test]
    fn empty_file_gives_defaults() {
        let cfg = Config::from_toml_str("", Path::new("x.toml")).unwrap();
        assert_eq!(cfg, Config::default());
    }

    #[test]
    fn out_of_range_names_key_value_and_rule() {
        let e = Config::from_toml_str("[vehicle]\nmass_kg = -1.8\n", Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "f.toml: vehicle.mass_kg = -1.8: must be > 0");
    }

    #[test]
    fn unknown_key_names_path_and_position() {
        let e = Config::from_toml_str("[mpc]\nhorizon = 3\n", Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f.toml:2:1: mpc.horizon: unknown field `horizon`"),
            "{e}"
        );
    }

    #[test]
    fn wrong_type_names_path() {
        let e = Config::from_toml_str("[mpc]\ndt_s = \"fast\"\n", Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml:2:8: mpc.dt_s: invalid type"), "{e}");
    }

    #[test]
    fn cross_key_rule_thrust_bounds() {
        let toml = "[vehicle]\nthrust_min_n = 9.0\nthrust_max_n = 8.0\n";
        let e = Config::from_toml_str(toml, Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("vehicle.thrust_min_n = 9: must be < vehicle.thrust_max_n"),
            "{e}"
        );
    }

    #[test]
    fn lidar_scan_mode_and_baud_are_checked() {
        let cfg = Config::from_toml_str("[lidar]\nscan_mode = \"dense\"\n", Path::new("f.toml"));
        assert_eq!(cfg.unwrap().lidar.scan_mode, ScanMode::Dense);
        let e = Config::from_toml_str("[lidar]\nscan_mode = \"turbo\"\n", Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lidar.scan_mode: unknown variant `turbo`"),
            "{e}"
        );
        let e = Config::from_toml_str("[lidar]\nbaud = 1200\n", Path::new("f.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("lidar.baud = 1200"), "{e}");
    }
}
