//! Power cuts and kills during an import. While an import of many takes runs
//! (paused a little after each take so that its transaction stays open), the
//! database and its `-wal` / `-shm` files are copied again and again: each copy
//! is what a power cut at that moment could leave. Every copy must open with
//! integrity ok, hold the import whole or not at all, pass `buyofu check`, and
//! answer a search. Then imports are killed (SIGKILL) at seeded moments and the
//! same is asserted of the database itself.

mod common;

use buyofu::synth::rng::Rng;
use common::*;
use std::path::{Path, PathBuf};

fn takes_in(db: &Path) -> i64 {
    let c = rusqlite::Connection::open(db).unwrap();
    c.query_row("SELECT COUNT(*) FROM takes", [], |r| r.get(0))
        .unwrap()
}

fn base_db(dir: &Path) -> PathBuf {
    trained_db_named(dir, "base", &["walk left", "raise right"], 40)
}

/// Asserts what a surviving database must be: sound, the import whole or
/// absent, consistent with its index, searchable.
fn assert_whole_or_absent(db: &Path, base_takes: i64, added: i64, what: &str) {
    assert_eq!(integrity(db), "ok", "{what}");
    let n = takes_in(db);
    assert!(
        n == base_takes || n == base_takes + added,
        "{what}: {n} takes, expected {base_takes} or {}",
        base_takes + added
    );
    Cli::new().db(db).arg("check").note(what).ok();
    Cli::new()
        .db(db)
        .args(["search", "walk left", "--json"])
        .note(what)
        .ok();
}

fn copy_image(db: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    // Main file first, then the WAL: the WAL is never reset while its frames
    // are still needed, so this order never loses a committed page.
    for suffix in ["", "-wal", "-shm"] {
        let from = PathBuf::from(format!("{}{suffix}", db.display()));
        if let Ok(bytes) = std::fs::read(&from) {
            std::fs::write(to.join(format!("image.db{suffix}")), bytes).unwrap();
        }
    }
}

#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn crash_images_during_an_import_are_whole_or_absent() {
    let dir = tempfile::tempdir().unwrap();
    let db = base_db(dir.path());
    let base_takes = takes_in(&db);
    let more = write_takes(&dir.path().join("more"), 30, 60);
    let folder = more[0].parent().unwrap().to_path_buf();
    let mut child = Cli::new()
        .db(&db)
        .args(["import", "--collection", "more"])
        .arg(&folder)
        .env("BUYOFU_PAUSE", "import-take=20")
        .spawn_quiet();
    let mut images = Vec::new();
    let mut after_exit = 0;
    loop {
        let done = child.try_wait().unwrap().is_some();
        let to = dir.path().join(format!("image{}", images.len()));
        copy_image(&db, &to);
        images.push(to);
        if done {
            after_exit += 1;
            if after_exit > 3 {
                break;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(12));
    }
    assert!(child.wait().unwrap().success());
    println!(
        "crash images: {} copies taken during and after one import",
        images.len()
    );
    assert!(images.len() >= 20, "only {} images", images.len());
    let mut with = 0;
    for (i, img) in images.iter().enumerate() {
        let copy = img.join("image.db");
        assert_whole_or_absent(&copy, base_takes, 30, &format!("image {i}"));
        if takes_in(&copy) > base_takes {
            with += 1;
        }
    }
    println!(
        "crash images: {} without the import, {with} with all of it",
        images.len() - with
    );
    assert!(with >= 1, "the last images must hold the finished import");
}

#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn kills_during_imports_and_segmentation_lose_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = base_db(dir.path());
    let more = write_takes(&dir.path().join("more"), 20, 60);
    let folder = more[0].parent().unwrap().to_path_buf();
    let mut rng = Rng::new(7);
    let kills = 12;
    for k in 0..kills {
        let base_takes = takes_in(&db);
        let collection = format!("k{k}");
        let child = Cli::new()
            .db(&db)
            .args(["import", "--collection", &collection])
            .arg(&folder)
            .env("BUYOFU_PAUSE", "import-take=5")
            .spawn_quiet();
        kill_after(child, rng.index(250) as u64);
        assert_whole_or_absent(&db, base_takes, 20, &format!("kill {k}"));
    }
    // Segmentation killed part-way: candidates and dictionary together or not.
    for k in 0..4 {
        let child = Cli::new().db(&db).arg("segment").spawn_quiet();
        kill_after(child, rng.index(400) as u64);
        let t = takes_in(&db);
        assert_whole_or_absent(&db, t, 0, &format!("segment kill {k}"));
    }
    println!("kills: {kills} imports and 4 segmentations killed, database whole after each");
}
