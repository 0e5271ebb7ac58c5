//! `morphoplan check-config` from the outside: exit codes and messages.

use std::process::Command;

fn check(file: &str) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .args(["check-config", file])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run morphoplan");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn default_config_is_accepted_with_a_summary() {
    let (code, out, _) = check("config/default.toml");
    assert_eq!(code, 0);
    assert!(out.contains("config/default.toml: ok"), "{out}");
    assert!(
        out.contains("width 0.482 m unfolded / 0.160 m folded"),
        "{out}"
    );
}

#[test]
fn negative_mass_is_rejected_naming_the_key() {
    let (code, _, err) = check("tests/data/bad_negative_mass.toml");
    assert_eq!(code, 2);
    assert!(
        err.contains("tests/data/bad_negative_mass.toml: vehicle.mass_kg = -1.8: must be > 0"),
        "{err}"
    );
}

#[test]
fn unknown_key_is_rejected_with_line_and_allowed_keys() {
    let (code, _, err) = check("tests/data/bad_unknown_key.toml");
    assert_eq!(code, 2);
    assert!(
        err.contains("bad_unknown_key.toml:3:1: mpc.horizon: unknown field `horizon`"),
        "{err}"
    );
    assert!(err.contains("horizon_steps"), "{err}");
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let (code, _, err) = check("tests/data/bad_malformed.toml");
    assert_eq!(code, 2);
    assert!(err.contains("bad_malformed.toml:3:18:"), "{err}");
}

#[test]
fn missing_file_is_an_error_naming_it() {
    let (code, _, err) = check("tests/data/does_not_exist.toml");
    assert_eq!(code, 2);
    assert!(
        err.contains("tests/data/does_not_exist.toml: cannot read"),
        "{err}"
    );
    assert_eq!(
        err.matches("os error").count(),
        1,
        "the OS error once: {err}"
    );
}
