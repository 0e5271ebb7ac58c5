//! The scenario worlds: the project's copies load, match the shared originals, and bad files
//! are rejected naming the file and the key or obstacle index.

use morphoplan::sim::{Shape, World};
use std::path::{Path, PathBuf};

const NAMES: [&str; 7] = [
    "cluttered_pillars",
    "convex_gap",
    "curved_passage",
    "forest_5",
    "inclined_passage",
    "narrow_window",
    "open_field",
];

fn project_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("config/scenarios/{name}.toml"))
}

/// The file names of a folder, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn the_project_has_every_scenario_named_here() {
    let ours = listing(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios"));
    let mut want: Vec<String> = NAMES.iter().map(|n| format!("{n}.toml")).collect();
    want.push("README.md".into());
    want.sort();
    assert_eq!(ours, want);
}

#[test]
fn copies_equal_the_shared_scenarios() {
    // The shared originals sit beside the repository on the development machine; a clone
    // elsewhere has none, and then says so (the copies themselves are checked by the other
    // tests here).
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenarios");
    if !shared.is_dir() {
        eprintln!(
            "note: skipping: {} is missing: the scenario copies are not compared",
            shared.display()
        );
        return;
    }
    // Every shared file has an identical copy, and the project has no file the shared
    // folder lacks.
    let theirs = listing(&shared);
    let ours = listing(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios"));
    assert_eq!(
        ours, theirs,
        "config/scenarios and the shared folder list different files"
    );
    let mut compared = 0;
    for name in &theirs {
        let a = std::fs::read(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("config/scenarios")
                .join(name),
        )
        .unwrap();
        let b = std::fs::read(shared.join(name)).unwrap();
        assert!(
            a == b,
            "config/scenarios/{name} differs from the shared copy"
        );
        compared += 1;
    }
    assert!(compared > NAMES.len(), "compared only {compared} files");
}

#[test]
fn all_load_with_their_geometry() {
    for name in NAMES {
        let w = World::load(&project_file(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.name, name);
        assert!(w.duration_s > 0.0 && !w.reference.waypoints_m.is_empty());
    }
    let pillars = World::load(&project_file("cluttered_pillars")).unwrap();
    assert_eq!(pillars.obstacles.len(), 8);
    assert_eq!(pillars.expect.reach_goal, Some(true));
    assert_eq!(pillars.expect.max_mean_deviation_m, Some(1.0));
    assert_eq!(pillars.expect.must_fold, None);
    let gap = World::load(&project_file("convex_gap")).unwrap();
    assert!(matches!(gap.obstacles[3].shape, Shape::Cylinder { radius_m, .. } if radius_m == 0.5));
    let forest = World::load(&project_file("forest_5")).unwrap();
    assert_eq!(forest.obstacles.len(), 14);
    assert_eq!(forest.expect.reach_goal, Some(true));
    let curved = World::load(&project_file("curved_passage")).unwrap();
    assert!(
        matches!(&curved.obstacles[0].shape, Shape::Polygon { vertices_m } if vertices_m.len() == 27)
    );
    assert!(curved.obstacles.iter().all(|o| o.known));
}

#[test]
fn narrow_window_slot_is_clear_in_the_middle_and_walls_are_solid() {
    let w = World::load(&project_file("narrow_window")).unwrap();
    // Slot between the inner pillars: east ±(0.2858 − 0.127) = ±0.1588 m, so the centre
    // line at the wall (north 1.4) is 0.1588 m from the nearest pillar.
    let d = w.distance_to_obstacles([1.4, 0.0], 1.2);
    assert!((d - 0.1588).abs() < 1e-9, "{d}");
    assert!(w.distance_to_obstacles([1.4, 0.2858], 1.2) < 0.0);
    // Above the wall (1.8796 m) nothing is there.
    assert_eq!(w.distance_to_obstacles([1.4, 0.2858], 2.0), f64::INFINITY);
}

fn err(text: &str) -> String {
    World::from_toml_str(text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string()
}

const HEAD: &str = "name = \"x\"\nduration_s = 5.0\n[start]\nposition_m = [0.0, 0.0]\n\
                    altitude_m = 1.0\nyaw_rad = 0.0\n[goal]\nposition_m = [1.0, 0.0]\n\
                    altitude_m = 1.0\ntolerance_m = 0.3\n[reference]\n\
                    waypoints_m = [[0.0, 0.0, 1.0]]\n";

const PILLAR: &str = "[[obstacles]]\nshape = \"box\"\ncenter_m = [1.0, 0.0]\nsize_m = [0.2, 0.2]\n\
                      height_m = [0.0, 2.0]\n";

#[test]
fn errors_name_the_file_and_the_obstacle_index() {
    let e = err(&format!("{HEAD}{PILLAR}{PILLAR}[[obstacles]]\nshape = \"cylinder\"\ncenter_m = [0.0, 0.0]\nradius_m = -1.0\nheight_m = [0.0, 1.0]\n"));
    assert_eq!(e, "bad.toml: obstacles[2].radius_m: must be finite and > 0");
    let e = err(&format!(
        "{HEAD}{PILLAR}[[obstacles]]\nshape = \"cone\"\nheight_m = [0.0, 1.0]\n"
    ));
    assert!(
        e.starts_with("bad.toml: obstacles[1].shape: unknown shape \"cone\""),
        "{e}"
    );
    let e = err(&format!("{HEAD}[[obstacles]]\nshape = \"box\"\ncenter_m = [0.0, 0.0]\nsize_m = [1.0, 1.0]\nradius_m = 1.0\nheight_m = [0.0, 1.0]\n"));
    assert_eq!(
        e,
        "bad.toml: obstacles[0].radius_m: does not apply to a box"
    );
    let e = err(&format!("{HEAD}{PILLAR}[[obstacles]]\nshape = \"box\"\nsize_m = [1.0, 1.0]\nheight_m = [0.0, 1.0]\n"));
    assert_eq!(e, "bad.toml: obstacles[1].center_m: is required");
    let e = err(&format!("{HEAD}{PILLAR}[[obstacles]]\nshape = \"box\"\ncenter_m = [0.0, 0.0]\nsize_m = [1.0, 1.0]\nheight_m = [2.0, 1.0]\n"));
    assert!(e.starts_with("bad.toml: obstacles[1].height_m:"), "{e}");
}

#[test]
fn bad_polygons_are_rejected() {
    let poly = |v: &str| {
        format!(
            "{HEAD}[[obstacles]]\nshape = \"polygon\"\nvertices_m = {v}\nheight_m = [0.0, 1.0]\n"
        )
    };
    let e = err(&poly("[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]"));
    assert!(
        e.starts_with("bad.toml: obstacles[0].vertices_m: is not simple"),
        "{e}"
    );
    let e = err(&poly("[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]"));
    assert!(e.contains("repeats the first"), "{e}");
    let e = err(&poly("[[0.0, 0.0], [1.0, 0.0]]"));
    assert!(e.contains("at least 3 vertices"), "{e}");
    let e = err(&poly("[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]"));
    assert!(e.contains("edges cross or overlap"), "{e}");
    let e = err(&poly("[[0.0, 0.0], [1.0, 0.0], [1e-12, 1e-12]]"));
    assert!(e.contains("zero area"), "{e}");
}

#[test]
fn toml_errors_name_line_and_key_path() {
    let e = err(&format!(
        "{HEAD}{PILLAR}{PILLAR}[[obstacles]]\nshape = \"box\"\ncentre_m = [0.0, 0.0]\n"
    ));
    assert!(
        e.starts_with("bad.toml:25:1: obstacles[2].centre_m: unknown field `centre_m`"),
        "{e}"
    );
    let e = err("name = \"x\"\nduration_s = \"long\"\n");
    assert!(
        e.starts_with("bad.toml:2:14: duration_s: invalid type"),
        "{e}"
    );
    let e = err("name = \"x\"\n");
    assert!(e.contains("missing field `duration_s`"), "{e}");
    let e = err(&format!("{HEAD}[expect]\nreach_gaol = true\n"));
    assert!(e.contains("expect.reach_gaol: unknown field"), "{e}");
    let e = World::load(Path::new("no/such/file.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("no/such/file.toml: cannot read"), "{e}");
}

#[test]
fn garbage_never_panics() {
    for text in [
        "",
        "[[[",
        "obstacles = 3",
        "\u{0}\u{1}",
        "name = 1\n[[obstacles]]\n",
    ] {
        assert!(World::from_toml_str(text, Path::new("g.toml")).is_err());
    }
}
