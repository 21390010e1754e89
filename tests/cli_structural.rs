//! The CLI on skeletons the structural mapper reads: folders list every
//! failing file, `--skip-bad`, JSON errors, `body-map`, `--up`, frame-row
//! slack, and `show --json` reporting up axis and units. Fixtures are
//! generated (`synth::families`).

mod common;

use buyofu::formats::bvh_write::write_bvh;
use buyofu::synth::families::{families, family_take, non_human_takes};
use common::*;
use std::path::{Path, PathBuf};

fn write(path: &Path, t: &buyofu::skeleton::Take) {
    let f = std::fs::File::create(path).unwrap();
    write_bvh(t, f).unwrap();
}

fn family_file(dir: &Path, name: &str) -> PathBuf {
    let f = families().into_iter().find(|f| f.name == name).unwrap();
    let p = dir.join(format!("{name}.bvh"));
    write(&p, &family_take(&f, 30, 0.1));
    p
}

fn cli(db: &Path, args: &[&str]) -> Cli {
    Cli::new().db(db).args(args)
}

#[test]
fn folder_lists_every_failing_file_once_and_skip_bad_imports_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let inp = dir.path().join("in");
    std::fs::create_dir_all(&inp).unwrap();
    family_file(&inp, "daz_poser");
    family_file(&inp, "xsens_mvn");
    for (name, t) in non_human_takes(12).into_iter().take(2) {
        write(&inp.join(format!("{name}.bvh")), &t);
    }
    let db = dir.path().join("t.db");
    let err = cli(&db, &["import", inp.to_str().unwrap()]).fails(1);
    assert!(err.contains("2 of 4 files"), "{err}");
    assert!(
        err.contains("hand.bvh") && err.contains("head_and_arms.bvh"),
        "{err}"
    );
    // Regression: the unmappable message is printed once per file, not twice.
    assert_eq!(err.matches("no human body found").count(), 2, "{err}");
    assert!(err.contains("buyofu body-map"), "{err}");
    // Nothing was imported.
    let out = cli(&db, &["list", "--json"]).run();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_default();
    assert!(
        v["collections"].as_array().is_none_or(|c| c.is_empty()),
        "{v}"
    );
    // --json failure: JSON on stdout.
    let out = cli(&db, &["import", "--json", inp.to_str().unwrap()]).run();
    assert_eq!(out.code(), 1, "{}", out.report());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["failures"].as_array().unwrap().len(), 2);
    assert!(v["error"].as_str().unwrap().contains("--skip-bad"));
    // --skip-bad imports the readable ones and lists the rest.
    let out = cli(
        &db,
        &["import", "--json", "--skip-bad", inp.to_str().unwrap()],
    )
    .run();
    let err = out.stderr_text();
    let v = out.json();
    assert_eq!(v["takes_added"], 2);
    assert_eq!(v["skipped"].as_array().unwrap().len(), 2);
    assert!(err.contains("skipped"), "{err}");
}

#[test]
fn show_reports_up_axis_and_units_and_up_forces() {
    let dir = tempfile::tempdir().unwrap();
    let p = family_file(dir.path(), "makehuman");
    let db = dir.path().join("t.db");
    cli(&db, &["import", p.to_str().unwrap()]).ok();
    let v = cli(&db, &["show", "1", "--json"]).json();
    assert_eq!(v["take"]["up_axis"], "+z");
    assert_eq!(v["take"]["units"], "dm");
    assert_eq!(v["take"]["body_map"], "structural");
    let leg = v["take"]["own_leg_m"].as_f64().unwrap();
    assert!((0.7..1.1).contains(&leg), "{leg}");
    // --up forces the axis (here wrongly: the body then lies along z).
    let db2 = dir.path().join("t2.db");
    cli(&db2, &["import", "--up", "+y", p.to_str().unwrap()]).ok();
    let v = cli(&db2, &["show", "1", "--json"]).json();
    assert_eq!(v["take"]["up_axis"], "+y");
    // A bad --up is a usage error.
    let err = cli(&db2, &["import", "--up", "sideways", p.to_str().unwrap()]).fails(2);
    assert!(err.contains("--up"), "{err}");
}

#[test]
fn body_map_command_writes_an_editable_map_that_imports() {
    let dir = tempfile::tempdir().unwrap();
    let p = family_file(dir.path(), "mixamo_lr_prefix");
    let toml = Cli::new().args(["body-map", p.to_str().unwrap()]).ok();
    assert!(
        toml.contains("[points]") && toml.contains("l_wrist = \"L_Hand\""),
        "{toml}"
    );
    // Regression: points left out of a user map come from the detected map,
    // not from the best built-in map (which puts rhand on the wrist and leaves
    // the waist unplaced).
    let map = dir.path().join("map.toml");
    std::fs::write(
        &map,
        "[points]\nl_hand = { extend = \"L_Hand\", metres = 0.07 }\n",
    )
    .unwrap();
    let import_with_map = |db: &str| {
        let args = [
            "import",
            "--body-map",
            map.to_str().unwrap(),
            p.to_str().unwrap(),
        ];
        cli(&dir.path().join(db), &args).ok();
    };
    import_with_map("t.db");
    // The full guessed map imports too.
    std::fs::write(&map, &toml).unwrap();
    import_with_map("t2.db");
    // A non-human file: unplaced points marked, reason given.
    let (_, hand) = non_human_takes(5).into_iter().next().unwrap();
    let h = dir.path().join("hand.bvh");
    write(&h, &hand);
    let toml = Cli::new().args(["body-map", h.to_str().unwrap()]).ok();
    assert!(toml.contains("UNPLACED") && toml.contains("legs"), "{toml}");
}

#[test]
fn frame_rows_beyond_the_declared_count_warn_and_fewer_name_lenient() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.bvh");
    // Regression: one frame row beyond the declared count (3,069 declared,
    // 3,070 rows) must be accepted, not refused.
    let src = humanoid_bvh(11, 0.0).replace("Frames: 11", "Frames: 10");
    std::fs::write(&p, &src).unwrap();
    let db = dir.path().join("t.db");
    let out = cli(&db, &["import", "--json", p.to_str().unwrap()]).run();
    let err = out.stderr_text();
    let v = out.json();
    assert_eq!(v["frames_added"], 10);
    assert!(err.contains("1 frame row(s)"), "{err}");
    let src = humanoid_bvh(9, 0.0).replace("Frames: 9", "Frames: 10");
    std::fs::write(&p, &src).unwrap();
    let db2 = dir.path().join("t2.db");
    let err = cli(&db2, &["import", p.to_str().unwrap()]).fails(1);
    assert!(err.contains("--lenient"), "{err}");
}
