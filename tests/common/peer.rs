//! What a test does when the independent peer it needs (a Python package of
//! hil/requirements.txt) is missing. Included with `#[path = "common/peer.rs"] mod peer;`.
#![allow(dead_code)] // each test binary uses a different subset

/// True when the `CI` variable says this is a CI run (set, and not empty, `0` or `false`).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"))
}

/// The peer `what` is missing: under CI that fails the test, since a peer that silently
/// does not run is a broken install and not a pass; elsewhere it prints a note (the caller
/// then returns, skipping the test).
///
/// # Panics
/// When [`in_ci`].
pub fn missing(what: &str) {
    let fix = "pip install -r hil/requirements.txt";
    assert!(
        !in_ci(),
        "{what} is not available, and CI is set: this peer test must run ({fix})"
    );
    eprintln!("note: skipping: {what} is not available ({fix}); with CI set this fails");
}
