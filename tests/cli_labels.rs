//! `buyofu label` and `buyofu labels export`: labels written without a labels
//! file, each one transaction; out-of-limit input a usage error naming the
//! field with nothing stored; a write meeting another process's write lock
//! refused whole; the export in the import format, round-tripping exactly.

mod common;

use common::*;
use std::path::{Path, PathBuf};

/// The database as a user sees it.
fn state(db: &Path) -> String {
    fingerprint_with_motions(db)
}

/// `dir/NAME.db` with `n` unlabelled takes of `frames` frames from `dir/in`.
fn unlabelled(dir: &Path, name: &str, n: usize, frames: usize) -> (PathBuf, Vec<PathBuf>) {
    let takes = write_takes(&dir.join("in"), n, frames);
    let db = dir.join(format!("{name}.db"));
    Cli::new()
        .db(&db)
        .args(["import", "--collection", "c"])
        .arg(dir.join("in"))
        .ok();
    (db, takes)
}

fn label(db: &Path, args: &[&str]) -> Cli {
    Cli::new().db(db).arg("label").args(args)
}

#[test]
fn label_adds_and_removes_and_refuses_out_of_limits() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = unlabelled(dir.path(), "t", 2, 60);
    let v = label(&db, &["1", "5", "30", "  hikite -> mae geri ", "--json"]).json();
    let m = &v["motion"];
    assert_eq!(m["take"], 1);
    assert_eq!(m["start_frame"], 5);
    assert_eq!(m["end_frame"], 30);
    assert_eq!(m["part"], "whole");
    assert_eq!(m["name"], "hikite -> mae geri", "stored trimmed");
    assert_eq!(m["source"], "manual");
    assert_eq!(m["words"], serde_json::json!(["hikite", "mae", "geri"]));
    let id = m["id"].as_i64().unwrap();
    let shown = Cli::new()
        .db(&db)
        .args(["show", &id.to_string(), "--json"])
        .json();
    assert_eq!(shown["motion"]["name"], "hikite -> mae geri");
    let v = label(
        &db,
        &["2", "0", "1", "legs: kick", "--part", "legs", "--json"],
    )
    .json();
    assert_eq!(v["motion"]["part"], "legs");

    let before = state(&db);
    let long = "a".repeat(201);
    let cases: &[(&[&str], &str)] = &[
        (&["1", "10", "10", "x"], "`end_frame`"),
        (&["1", "10", "9", "x"], "`end_frame`"),
        (&["1", "10", "60", "x"], "`end_frame`"),
        (&["1", "--", "-1", "5", "x"], "`start_frame`"),
        (&["1", "0", "5", "   "], "`name`"),
        (&["1", "0", "5", "tab\there"], "`name`"),
        (&["1", "0", "5", "line\nbreak"], "`name`"),
        (&["1", "0", "5", &long], "`name`"),
        (&["99", "0", "5", "x"], "`take`"),
        (&["1", "0", "5"], "TAKE START END NAME"),
        (&["1", "0", "5", "x", "--part", "tail"], "tail"),
    ];
    for (args, field) in cases {
        let err = label(&db, args).fails(2);
        assert!(err.contains(field), "{args:?}: {err}");
        assert_eq!(state(&db), before, "{args:?} changed the database");
    }
    // 200 characters (not bytes) is allowed.
    let wide = "ü".repeat(200);
    label(&db, &["1", "0", "5", &wide]).ok();
    let after_wide = state(&db);
    // A duplicate is refused (exit 1) and changes nothing.
    let err = label(&db, &["1", "5", "30", "hikite -> mae geri"]).fails(1);
    assert!(err.contains("already has the label"), "{err}");
    assert_eq!(state(&db), after_wide);
    // A candidate or an unknown motion is no label to remove.
    let err = label(&db, &["--remove", "999"]).fails(1);
    assert!(err.contains("999"), "{err}");
    assert_eq!(state(&db), after_wide);
    let v = label(&db, &["--remove", &id.to_string(), "--json"]).json();
    assert_eq!(v["removed"]["id"], id);
    assert!(
        Cli::new()
            .db(&db)
            .args(["show", &id.to_string()])
            .fails(1)
            .contains(&id.to_string())
    );
    // A missing database is not created.
    let none = dir.path().join("none.db");
    label(&none, &["1", "0", "5", "x"]).fails(1);
    assert!(!none.exists());
}

#[test]
fn labels_in_a_trained_database_are_indexed_and_train_searchable() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db_named(
        dir.path(),
        "t",
        &["walk left", "raise right", "walk right", "raise left"],
        60,
    );
    let v = label(&db, &["1", "10", "40", "spin around", "--json"]).json();
    let id = v["motion"]["id"].as_i64().unwrap();
    // Indexed at once: every trained part's dictionary holds its row.
    let c = Cli::new().db(&db).args(["check", "--json"]).json();
    assert_eq!(c["ok"], true, "{c}");
    label(&db, &["--remove", &id.to_string()]).ok();
    let c = Cli::new().db(&db).args(["check", "--json"]).json();
    assert_eq!(c["ok"], true, "{c}");
    let v = label(&db, &["1", "10", "40", "spin around", "--json"]).json();
    let id = v["motion"]["id"].as_i64().unwrap();
    Cli::new().db(&db).arg("train").ok();
    let s = Cli::new()
        .db(&db)
        .args(["search", "spin around", "--json"])
        .json();
    assert_eq!(s["hits"][0]["motion"], id, "{s}");
}

#[test]
fn a_label_meeting_another_write_is_refused_whole() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = unlabelled(dir.path(), "t", 1, 40);
    let before = state(&db);
    let conn = rusqlite::Connection::open(&db).unwrap();
    conn.execute_batch("BEGIN IMMEDIATE").unwrap();
    let err = label(&db, &["1", "0", "20", "kick"])
        .env("BUYOFU_BUSY_TIMEOUT_MS", "300")
        .fails(1);
    assert!(err.contains("busy"), "{err}");
    conn.execute_batch("ROLLBACK").unwrap();
    drop(conn);
    assert_eq!(state(&db), before);
    label(&db, &["1", "0", "20", "kick"]).ok();
}

/// `motions --json` without ids: what a label is, wherever it is stored.
fn labelled(db: &Path) -> Vec<String> {
    let v = Cli::new().db(db).args(["motions", "--json"]).json();
    let mut out: Vec<String> = v["motions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| !m["name"].is_null())
        .map(|m| {
            format!(
                "{}|{}|{}|{}|{}|{}",
                m["take_path"], m["start_frame"], m["end_frame"], m["part"], m["name"], m["source"]
            )
        })
        .collect();
    out.sort();
    out
}

fn export(db: &Path, to: &Path) {
    Cli::new().db(db).args(["labels", "export"]).arg(to).ok();
}

#[test]
fn labels_export_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = unlabelled(dir.path(), "a", 3, 80);
    label(&db, &["3", "0", "39", "hikite -> mae geri"]).ok();
    label(&db, &["1", "40", "79", "mae geri -> kamae"]).ok();
    label(&db, &["1", "0", "39", "kamae -> hikite"]).ok();
    label(
        &db,
        &["1", "0", "39", "right arm: age uke", "--part", "right-arm"],
    )
    .ok();
    label(&db, &["2", "10", "11", "Übergang — 回し蹴り"]).ok();
    let out1 = dir.path().join("one.tsv");
    export(&db, &out1);
    let text = std::fs::read_to_string(&out1).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "take\tstart_frame\tend_frame\tpart\tname");
    assert_eq!(lines.len(), 6, "{text}");
    assert!(
        lines.iter().skip(1).all(|l| l.split('\t').count() == 5),
        "{text}"
    );
    // The file is the import's labels format: a fresh database from it.
    let fresh = dir.path().join("b.db");
    Cli::new()
        .db(&fresh)
        .args(["import", "--collection", "c", "--labels"])
        .arg(&out1)
        .arg(dir.path().join("in"))
        .ok();
    let out2 = dir.path().join("two.tsv");
    export(&fresh, &out2);
    assert_eq!(std::fs::read(&out1).unwrap(), std::fs::read(&out2).unwrap());
    assert_eq!(labelled(&db), labelled(&fresh));
    assert_eq!(labelled(&db).len(), 5);
    // An existing file only with --force; the database never.
    let err = Cli::new()
        .db(&db)
        .args(["labels", "export"])
        .arg(&out1)
        .fails(1);
    assert!(err.contains("--force"), "{err}");
    Cli::new()
        .db(&db)
        .args(["labels", "export", "--force"])
        .arg(&out1)
        .ok();
    let before = state(&db);
    Cli::new()
        .db(&db)
        .args(["labels", "export", "--force"])
        .arg(&db)
        .fails(1);
    assert_eq!(state(&db), before);
    // One collection: an unknown one is an error naming the known ones.
    let err = Cli::new()
        .db(&db)
        .args(["labels", "export", "--collection", "nope"])
        .arg(dir.path().join("x.tsv"))
        .fails(1);
    assert!(err.contains("nope") && err.contains("c"), "{err}");
}

#[test]
fn names_from_files_name_each_whole_take() {
    let dir = tempfile::tempdir().unwrap();
    let src = write_takes(&dir.path().join("raw"), 4, 50);
    let folder = dir.path().join("named");
    std::fs::create_dir_all(&folder).unwrap();
    let names = ["walk_normal", "walk_happy", "run_normal", "kick-left_angry"];
    for (i, (s, n)) in src.iter().zip(names).enumerate() {
        std::fs::copy(s, folder.join(format!("ds-1_{n}_{i:03}.bvh"))).unwrap();
    }
    let db = dir.path().join("n.db");
    let pattern = "{_}_{content}_{style}_{_}";
    Cli::new()
        .db(&db)
        .args(["import", "--names-from-files", pattern])
        .arg(&folder)
        .ok();
    let mut got: Vec<String> = labelled(&db)
        .iter()
        .map(|l| l.split('|').nth(4).unwrap().trim_matches('"').to_string())
        .collect();
    got.sort();
    assert_eq!(
        got,
        ["kick-left angry", "run normal", "walk happy", "walk normal"]
    );
    Cli::new().db(&db).arg("train").ok();
    let s = Cli::new().db(&db).args(["search", "run", "--json"]).json();
    assert_eq!(s["hits"][0]["name"], "run normal", "{s}");
    // A file the pattern does not fit fails the import naming it; nothing is stored.
    let before = state(&db);
    let odd = dir.path().join("odd");
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::copy(&src[0], odd.join("ds-1_walk_normal_004.bvh")).unwrap();
    std::fs::copy(&src[1], odd.join("oddname.bvh")).unwrap();
    let err = Cli::new()
        .db(&db)
        .args([
            "import",
            "--collection",
            "more",
            "--names-from-files",
            pattern,
        ])
        .arg(&odd)
        .fails(1);
    assert!(err.contains("oddname") && err.contains(pattern), "{err}");
    assert_eq!(state(&db), before);
    // A pattern that cannot name anything is a usage error.
    for bad in ["{a}{b}", "{_}_{_}", "{open"] {
        Cli::new()
            .db(&db)
            .args(["import", "--names-from-files", bad])
            .arg(&odd)
            .fails(2);
    }
    assert_eq!(state(&db), before);
}

#[test]
fn names_from_files_name_bandai_takes() {
    let Some(data) = shared_data() else {
        return;
    };
    let folder = data.join("bandai-namco/dataset-2/data");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    files.truncate(6);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("b.db");
    Cli::new()
        .db(&db)
        .args(["import", "--names-from-files", "{_}_{content}_{style}_{_}"])
        .args(&files)
        .ok();
    let got = labelled(&db);
    assert_eq!(got.len(), 6, "{got:?}");
    for (f, l) in files.iter().zip(&got) {
        let stem = f.file_stem().unwrap().to_str().unwrap();
        let mut parts = stem.split('_');
        let (content, style) = (parts.nth(1).unwrap(), parts.next().unwrap());
        assert!(l.contains(&format!("\"{content} {style}\"")), "{stem}: {l}");
    }
}

/// `buyofu suggest TAKE START END`: the trained names that fit a span best. On a
/// trained synthetic library the name a labelled motion carries is among the
/// three offered for its own span; a span outside the take is a usage error, an
/// unknown take or an untrained part an error.
#[test]
fn suggest_offers_the_trained_name_of_a_labelled_span() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = synth_db(dir.path(), 3);
    Cli::new().db(&db).args(["train"]).ok();
    let out = Cli::new().db(&db).args(["motions", "--json"]).ok();
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let motions = v["motions"].as_array().unwrap();
    let labelled: Vec<&serde_json::Value> = motions
        .iter()
        .filter(|m| m["source"] == "manual" && m["name"].is_string())
        .step_by(5)
        .take(30)
        .collect();
    assert!(labelled.len() >= 20, "{} labelled motions", labelled.len());
    let mut found = 0;
    for m in &labelled {
        let span = |k: &str| m[k].as_i64().unwrap().to_string();
        let out = Cli::new()
            .db(&db)
            .args([
                "suggest",
                &span("take"),
                &span("start_frame"),
                &span("end_frame"),
            ])
            .arg("--json")
            .ok();
        let s: serde_json::Value = serde_json::from_str(&out).unwrap();
        let names: Vec<&str> = s["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n["name"].as_str().unwrap())
            .collect();
        assert!(names.len() <= 3, "{names:?}");
        if names.contains(&m["name"].as_str().unwrap()) {
            found += 1;
        }
    }
    eprintln!(
        "suggest: {found} of {} labelled spans offered their own name",
        labelled.len()
    );
    assert!(
        found * 10 >= labelled.len() * 9,
        "{found} of {}",
        labelled.len()
    );
    let take = labelled[0]["take"].as_i64().unwrap().to_string();
    Cli::new()
        .db(&db)
        .args(["suggest", &take, "10", "5"])
        .fails(2);
    Cli::new()
        .db(&db)
        .args(["suggest", "999999", "0", "10"])
        .fails(1);
    let (untrained, _) = unlabelled(dir.path(), "u", 1, 60);
    Cli::new()
        .db(&untrained)
        .args(["suggest", "1", "0", "10"])
        .fails(1);
}
