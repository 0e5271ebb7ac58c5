//! Typed, validated configuration (`config/default.toml` documents every key).
//!
//! Every key carries its unit in its name. Each is written once, as one line of its section's
//! table (`planning.rs`, `systems.rs`; the forms in `keys.rs`): doc, type, default and range.
//! Unknown keys and wrong types are rejected by serde (`deny_unknown_fields`), out-of-range
//! values by [`Config::validate`]; every error names the file, the dotted key path and what is
//! allowed. A missing key takes its default, so a user file only needs the keys it changes.

#[macro_use]
mod keys;
pub(crate) mod check;
#[cfg(test)]
mod default_file_tests;
mod planning;
mod systems;

pub use check::Violation;
pub use planning::{CostConfig, MpcConfig, PerceptionConfig, ReferenceConfig, VehicleConfig};
pub use systems::{LidarConfig, LinkConfig, LogConfig, SafetyConfig, ScanMode, SimConfig};

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The whole configuration, one struct per TOML section.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[vehicle]`: mass, geometry, inertia and actuator bounds of the MorphoCopter.
    pub vehicle: VehicleConfig,
    /// `[mpc]`: horizon, SQP and QP settings, clearance constraints.
    pub mpc: MpcConfig,
    /// `[cost]`: tracking weights and the obstacle cost.
    pub cost: CostConfig,
    /// `[perception]`: scan filtering, clustering, line fitting and merging.
    pub perception: PerceptionConfig,
    /// `[reference]`: travel speeds, the yaw and joint references.
    pub reference: ReferenceConfig,
    /// `[lidar]`: the sensor, its mount, the serial line and revolution integrity.
    pub lidar: LidarConfig,
    /// `[link]`: the setpoint stream and the offboard session with the autopilot.
    pub link: LinkConfig,
    /// `[sim]`: the simulated sensor, plant, follower and disturbances.
    pub sim: SimConfig,
    /// `[safety]`: fallback plans, clearance margin, scan timeout.
    pub safety: SafetyConfig,
    /// `[log]`: the `tracing` filter.
    pub log: LogConfig,
}

/// Why a configuration could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The message carries the OS error itself (it is not chained as a source, so callers that
    /// print the chain do not repeat it).
    #[error("{file}: cannot read: {error}")]
    Io {
        /// The file that could not be read.
        file: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// Malformed TOML, an unknown key or a wrong type; `line`/`col` are 1-based.
    #[error("{file}:{line}:{col}: {key_prefix}{message}")]
    Parse {
        /// The file being parsed.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        col: usize,
        /// The dotted key path followed by ": " (`mpc.horizon: `), or empty when unknown.
        key_prefix: String,
        /// The TOML parser's message.
        message: String,
    },
    /// Values parsed but out of range; every violation is listed.
    #[error("{file}: {}", list(violations))]
    Invalid {
        /// The file that was checked.
        file: PathBuf,
        /// Every value out of its range: section by section, each key in table order, then
        /// the section's cross-key rules.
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
    fn table_ranges_name_their_rule() {
        let e = |toml: &str| {
            Config::from_toml_str(toml, Path::new("f.toml"))
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e("[mpc]\ndt_s = 0.0\n"),
            "f.toml: mpc.dt_s = 0: must be in (0, 1]"
        );
        assert_eq!(
            e("[sim]\nfollower_kp = [1.0, -1.0, 1.0]\n"),
            "f.toml: sim.follower_kp = [1.0, -1.0, 1.0]: each component must be > 0"
        );
        assert_eq!(
            e("[sim]\nplant_rate_hz = 505.0\n"),
            "f.toml: sim.plant_rate_hz = 505: must be a multiple of the planner rate, 10 Hz"
        );
        assert_eq!(
            e("[log]\nlevel = \" \"\n"),
            "f.toml: log.level = \" \": must not be empty"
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
