//! `morphoplan forest` from the outside: the scenario it writes loads as a world with the
//! pillars asked for, the same seed writes the same file, and bad input exits 2 naming the flag.

use morphoplan::sim::{Shape, World};
use std::path::Path;
use std::process::Command;

fn forest(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .arg("forest")
        .args(args)
        .output()
        .expect("run morphoplan");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_forest_written_to_a_file_loads_with_the_pillars_asked_for() {
    let dir = std::env::temp_dir().join(format!("morphoplan-forest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("f.toml");
    let (code, _, err) = forest(&[
        "--seed",
        "7",
        "--pillars",
        "9",
        "--min-gap",
        "0.4",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let w = World::load(&file).expect("a valid scenario");
    assert_eq!(w.name, "forest_7");
    let radii: Vec<f64> = w
        .obstacles
        .iter()
        .map(|o| match o.shape {
            Shape::Cylinder { radius_m, .. } => radius_m,
            ref s => panic!("{s:?}"),
        })
        .collect();
    assert_eq!(radii.len(), 9);
    assert!(radii.iter().all(|r| (0.08..=0.2).contains(r)), "{radii:?}");
    // The same seed on stdout is the same file.
    let (code, out, _) = forest(&["--seed", "7", "--pillars", "9", "--min-gap", "0.4"]);
    assert_eq!(code, 0);
    assert_eq!(
        out.trim_end(),
        std::fs::read_to_string(&file).unwrap().trim_end()
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(World::from_toml_str(&out, Path::new("stdout")).is_ok());
}

#[test]
fn bad_input_exits_2_naming_what_is_wrong() {
    for (args, says) in [
        (&["--radius", "0.1"][..], "--radius"),
        (&["--radius", "0.3,0.1"][..], "radius range"),
        (&["--pillars", "0"][..], "pillars"),
        (&["--pillars", "200", "--min-gap", "1"][..], "fit"),
    ] {
        let (code, out, err) = forest(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty() && err.contains(says), "{args:?}: {err}");
    }
}
