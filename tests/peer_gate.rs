//! The peer tests' gate (tests/common/peer.rs): with `CI` set a missing peer fails the test,
//! without it the test is skipped with a note. Run on this test binary itself, so the
//! environment of the probe is exactly the one given.

#[path = "common/peer.rs"]
mod peer;

use std::process::Command;

#[test]
#[ignore = "a probe: missing_peer_fails_under_ci_and_skips_with_a_note_elsewhere runs it"]
fn probe_a_missing_peer() {
    peer::missing("the probe's peer");
}

fn probe(ci: Option<&str>) -> (bool, String) {
    let mut cmd = Command::new(std::env::current_exe().expect("test binary"));
    cmd.args([
        "--ignored",
        "--exact",
        "probe_a_missing_peer",
        "--nocapture",
    ]);
    match ci {
        Some(v) => cmd.env("CI", v),
        None => cmd.env_remove("CI"),
    };
    let out = cmd.output().expect("run the probe");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        text.contains("1 passed") || text.contains("1 failed"),
        "the probe did not run: {text}"
    );
    (out.status.success(), text)
}

#[test]
fn missing_peer_fails_under_ci_and_skips_with_a_note_elsewhere() {
    for ci in ["true", "1", "yes"] {
        let (ok, text) = probe(Some(ci));
        assert!(!ok, "CI={ci}: a missing peer passed: {text}");
        assert!(
            text.contains("the probe's peer is not available, and CI is set"),
            "{text}"
        );
    }
    for ci in [None, Some(""), Some("false"), Some("0")] {
        let (ok, text) = probe(ci);
        assert!(ok, "CI={ci:?}: {text}");
        assert!(
            text.contains("note: skipping: the probe's peer is not available"),
            "{text}"
        );
    }
}
