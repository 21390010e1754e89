//! `buyofu import` end to end: JSON contract, bad inputs leave the database as it
//! was, and a crash part-way through an import loses nothing already stored.

mod common;

use common::*;
use std::path::{Path, PathBuf};

fn import(db: &Path, args: &[&str]) -> Cli {
    Cli::new().db(db).arg("import").args(args)
}

/// `dir/t.db` holding the `n` takes of `frames` frames written to `dir/folder`
/// (whose paths come back too), imported as a folder.
fn imported(dir: &Path, folder: &str, n: usize, frames: usize) -> (PathBuf, Vec<PathBuf>) {
    let takes = write_takes(&dir.join(folder), n, frames);
    let db = dir.join("t.db");
    import(&db, &[dir.join(folder).to_str().unwrap()]).ok();
    (db, takes)
}

#[test]
fn import_json_contract_and_list() {
    let dir = tempfile::tempdir().unwrap();
    let takes = write_takes(&dir.path().join("in"), 3, 40);
    let db = dir.path().join("t.db");
    let v = import(
        &db,
        &[
            "--json",
            "--collection",
            "c1",
            "--performer",
            "p1",
            takes[0].parent().unwrap().to_str().unwrap(),
        ],
    )
    .json();
    assert_eq!(v["collection"], "c1");
    assert_eq!(v["takes_added"], 3);
    assert_eq!(v["basic_motions_added"], 3);
    assert_eq!(v["frames_added"], 120);
    assert_eq!(v["take_ids"].as_array().unwrap().len(), 3);
    let v = Cli::new().db(&db).args(["list", "--json"]).json();
    assert_eq!(v["collections"][0]["name"], "c1");
    assert_eq!(v["collections"][0]["takes"], 3);
    assert_eq!(v["collections"][0]["frames"], 120);
    assert_eq!(v["collections"][0]["performers"][0], "p1");
    Cli::new().db(&db).args(["show", "1", "--json"]).ok();
    Cli::new().db(&db).args(["show", "999"]).fails(1);
    import(&db, &["--no-such-flag"]).fails(2);
}

#[test]
fn labels_file_cuts_named_motions() {
    let dir = tempfile::tempdir().unwrap();
    let takes = write_takes(&dir.path().join("in"), 1, 90);
    let labels = dir.path().join("labels.tsv");
    std::fs::write(&labels, "take_000\t0\t39\twhole\thikite -> chudan tsuki\ntake_000\t40\t89\tright-arm\tchudan tsuki -> jodan uke\n").unwrap();
    let db = dir.path().join("t.db");
    let v = import(
        &db,
        &[
            "--json",
            "--labels",
            labels.to_str().unwrap(),
            takes[0].to_str().unwrap(),
        ],
    )
    .json();
    assert_eq!(v["basic_motions_added"], 2);
    let v = Cli::new().db(&db).args(["show", "2", "--json"]).json();
    assert_eq!(v["motion"]["name"], "chudan tsuki -> jodan uke");
    assert_eq!(v["motion"]["part"], "right-arm");
    assert_eq!(v["motion"]["start_frame"], 40);
    // A label past the end of the take names the labels file and line.
    std::fs::write(
        &labels,
        "take_000\t0\t39\twhole\ta -> b\ntake_000\t50\t95\twhole\tb -> c\n",
    )
    .unwrap();
    let db2 = dir.path().join("t2.db");
    let err = import(
        &db2,
        &[
            "--labels",
            labels.to_str().unwrap(),
            takes[0].to_str().unwrap(),
        ],
    )
    .fails(1);
    assert!(
        err.contains("labels.tsv:2") && err.contains("90 frames"),
        "{err}"
    );
}

/// Malformed inputs: each must fail with exit 1, name the file and say what was
/// expected, and leave the database exactly as before.
#[test]
fn bad_inputs_leave_database_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let (db, good) = imported(dir.path(), "good", 2, 30);
    let before = fingerprint(&db);
    let valid = humanoid_bvh(5, 0.0);
    let motion_at = valid.find("MOTION").unwrap();
    let mut cases: Vec<(&str, String)> = vec![
        ("empty", String::new()),
        ("no_motion", valid[..motion_at].to_string()),
        ("truncated_hierarchy", valid[..200].to_string()),
        (
            "bad_channel",
            valid.replacen(
                "Zrotation Xrotation Yrotation",
                "Zrotation Xrotation Wrotation",
                1,
            ),
        ),
        ("nan_value", valid.replacen("92.0000", "NaN", 1)),
        ("inf_value", valid.replacen("92.0000", "inf", 1)),
        ("word_value", valid.replacen("92.0000", "abc", 1)),
        (
            "frames_mismatch",
            valid.replacen("Frames: 5", "Frames: 7", 1),
        ),
        (
            "hostile_frames",
            valid.replacen("Frames: 5", "Frames: 999999999", 1),
        ),
        (
            "negative_frame_time",
            valid.replacen("Frame Time: 0.0333333", "Frame Time: -1", 1),
        ),
        (
            "zero_frame_time",
            valid.replacen("Frame Time: 0.0333333", "Frame Time: 0", 1),
        ),
        ("missing_brace", valid.replacen("}\n", "\n", 1)),
        ("short_frame_line", {
            let mut v = valid.trim_end().to_string();
            let cut = v.rfind(' ').unwrap();
            v.truncate(cut);
            v + "\n"
        }),
        (
            "binary_garbage",
            String::from_utf8_lossy(&[0u8, 159, 146, 150, 1, 2, 3, 255]).into_owned(),
        ),
        (
            "offset_missing_value",
            valid.replacen("OFFSET 0 92 0", "OFFSET 0 92", 1),
        ),
        (
            "channels_count_wrong",
            valid.replacen("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation", 1),
        ),
        ("no_root", valid.replacen("ROOT Hips", "JOINT Hips", 1)),
        (
            "frames_not_number",
            valid.replacen("Frames: 5", "Frames: five", 1),
        ),
        (
            "unmappable_skeleton",
            // Renamed joints alone map structurally, so the legs also point
            // up: no body is found.
            valid
                .replace("Hand_L", "Paw_L")
                .replace("UpperLeg_R", "Thigh_R")
                .replace("OFFSET 0 -42 0", "OFFSET 0 42 0"),
        ),
    ];
    // A hierarchy claiming a million joints (generated, not stored).
    let mut big = String::from(
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n",
    );
    for i in 0..1_000_000 {
        let _ = std::fmt::Write::write_fmt(
            &mut big,
            format_args!("JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n"),
        );
    }
    cases.push(("million_joints", big));
    assert!(cases.len() >= 20);
    for (name, text) in &cases {
        let p = dir.path().join(format!("{name}.bvh"));
        std::fs::write(&p, text).unwrap();
        // The bad file travels with a good one: nothing of either may be stored.
        let fresh = write_takes(&dir.path().join(format!("ok_{name}")), 1, 20);
        let err = import(&db, &[fresh[0].to_str().unwrap(), p.to_str().unwrap()])
            .note(*name)
            .fails(1);
        assert!(
            err.contains(&format!("{name}.bvh")),
            "{name}: error does not name the file: {err}"
        );
        assert!(
            err.len() < 2000 || *name == "unmappable_skeleton",
            "{name}: error too long"
        );
        assert_eq!(fingerprint(&db), before, "{name}: database changed");
        eprintln!(
            "{name}: {}",
            err.trim().chars().take(200).collect::<String>()
        );
    }
    // Line numbers where the problem is on a line.
    for name in ["nan_value", "bad_channel", "word_value", "short_frame_line"] {
        let p = dir.path().join(format!("{name}.bvh"));
        let err = import(&db, &[p.to_str().unwrap()])
            .run()
            .stderr_text()
            .to_lowercase();
        assert!(err.contains("line"), "{name}: no line in {err}");
    }
    // A non-buyofu SQLite file is refused, not overwritten.
    let foreign = dir.path().join("foreign.db");
    {
        let c = rusqlite::Connection::open(&foreign).unwrap();
        c.execute_batch("CREATE TABLE x(a); INSERT INTO x VALUES (1);")
            .unwrap();
    }
    let err = import(&foreign, &[good[0].to_str().unwrap()]).fails(1);
    assert!(err.contains("not a buyofu database"), "{err}");
}

#[test]
fn newer_schema_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = imported(dir.path(), "good", 1, 20);
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute(
            "UPDATE meta SET value = '99' WHERE key = 'schema_version'",
            [],
        )
        .unwrap();
    }
    let err = Cli::new().db(&db).arg("list").fails(1);
    assert!(err.contains("newer buyofu (schema 99)"), "{err}");
}

/// A crash inside the import transaction (failpoint abort, like kill -9) leaves
/// the earlier import whole and nothing of the interrupted one.
#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn crash_during_import_keeps_earlier_takes() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = imported(dir.path(), "first", 2, 30);
    let before = fingerprint(&db);
    let second = write_takes(&dir.path().join("second"), 6, 30);
    let out = import(&db, &[])
        .arg(second[0].parent().unwrap())
        .env("BUYOFU_FAILPOINT", "import-take=3")
        .run();
    assert!(!out.status.success(), "the failpoint should abort");
    assert_eq!(integrity(&db), "ok");
    assert_eq!(fingerprint(&db), before);
    let earlier = earlier_rows(&db);
    assert!(earlier.lines().count() >= 2);
    // A real SIGKILL at some point of a larger import: all or nothing.
    let many = write_takes(&dir.path().join("many"), 80, 1500);
    for delay_ms in [20u64, 80, 250, 800] {
        let child = import(&db, &["--collection", &format!("k{delay_ms}")])
            .arg(many[0].parent().unwrap())
            .spawn();
        kill_after(child, delay_ms);
        assert_eq!(integrity(&db), "ok");
        let fp = fingerprint(&db);
        let conn = rusqlite::Connection::open(&db).unwrap();
        let n: i64 = conn
            .query_row("SELECT COUNT(*) FROM takes t JOIN collections c ON c.id = t.collection_id WHERE c.name = ?1", [format!("k{delay_ms}")], |r| r.get(0))
            .unwrap();
        assert!(
            n == 0 || n == 80,
            "partial import of {n} takes after kill at {delay_ms} ms"
        );
        // The earlier import's rows are untouched whether the killed import
        // committed (n == 80, on a fast machine) or not (then the whole file is).
        assert_eq!(earlier_rows(&db), earlier, "earlier takes changed");
        if n == 0 {
            assert!(
                fp.contains(&before[before.find("1:").unwrap()..]),
                "a killed import left something behind"
            );
        }
    }
}

/// The takes and motions of the first import (collection `default`), as text.
fn earlier_rows(db: &std::path::Path) -> String {
    let conn = rusqlite::Connection::open(db).unwrap();
    let mut out = String::new();
    let mut q = conn
        .prepare(
            "SELECT t.id, t.source_path, t.frames, m.id, m.start_frame, m.end_frame, COALESCE(m.name, '')
             FROM takes t JOIN collections c ON c.id = t.collection_id
             LEFT JOIN motions m ON m.take_id = t.id
             WHERE c.name = 'default' ORDER BY t.id, m.id",
        )
        .unwrap();
    let rows = q
        .query_map([], |r| {
            Ok(format!(
                "{}|{}|{}|{:?}|{:?}|{:?}|{}\n",
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, i64>(2)?,
                r.get::<_, Option<i64>>(3)?,
                r.get::<_, Option<i64>>(4)?,
                r.get::<_, Option<i64>>(5)?,
                r.get::<_, String>(6)?
            ))
        })
        .unwrap();
    for r in rows {
        out.push_str(&r.unwrap());
    }
    out
}

/// Re-importing a folder after adding files to it refused the whole folder
/// (its first file was already stored). With `--skip-existing` the new files
/// come in, the stored ones are listed as skipped, and without it the refusal
/// names the flag.
#[test]
fn reimporting_a_folder_with_skip_existing_imports_only_the_new_files() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("takes");
    let first = write_takes(&folder, 2, 40);
    let db = dir.path().join("r.db");
    Cli::new().db(&db).arg("import").arg(&folder).ok();
    // Two more files beside the first two.
    let more = write_takes(&dir.path().join("more"), 4, 40);
    for (i, f) in more.iter().enumerate().skip(2) {
        std::fs::copy(f, folder.join(format!("added_{i}.bvh"))).unwrap();
    }
    let err = Cli::new().db(&db).arg("import").arg(&folder).fails(1);
    assert!(err.contains("--skip-existing"), "{err}");
    let v = Cli::new()
        .db(&db)
        .args(["import", "--skip-existing", "--json"])
        .arg(&folder)
        .json();
    assert_eq!(v["takes_added"], 2, "{v}");
    let skipped = v["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), first.len(), "{v}");
    assert!(skipped.iter().all(|s| {
        s["reason"]
            .as_str()
            .unwrap()
            .contains("already in collection")
    }));
    let v = Cli::new().db(&db).args(["list", "--json"]).json();
    assert_eq!(v["collections"][0]["takes"], 4);
}
