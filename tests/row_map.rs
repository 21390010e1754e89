//! Issue 12, disk target: a dictionary's row map is stored in 4 bytes a row
//! (u32) when every motion id fits, schema 2. Pins that a new library writes
//! narrow maps on both write paths (in memory and batch by batch), that a
//! schema-1 library (wide i64 maps) answers exactly as the same library with
//! narrow maps and is marked schema 2 on a writable open, and that a damaged
//! map length is a clear error, not a panic or a wrong ranking.

mod common;

use buyofu::engine::{self, SearchOptions, SegmentOptions, TrainOptions};
use buyofu::features::Part;
use buyofu::store::{OpenMode, Store};
use common::cli::Cli;

fn segmented(dir: &std::path::Path) -> std::path::PathBuf {
    let db = common::synth_db(dir, 3).0;
    let mut store = Store::open(&db).unwrap();
    engine::train(&mut store, &TrainOptions::default()).unwrap();
    engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    db
}

/// (part, rows, bytes of the map) of every stored row map.
fn maps(db: &std::path::Path) -> Vec<(String, i64, i64)> {
    let c = rusqlite::Connection::open(db).unwrap();
    let mut s = c
        .prepare("SELECT part, rows, length(ids) FROM dict_rows ORDER BY part")
        .unwrap();
    s.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
        .unwrap()
        .map(|r| r.unwrap())
        .collect()
}

fn hits(store: &Store, q: &str) -> Vec<(i64, u64)> {
    let opts = SearchOptions {
        top: 20,
        ..Default::default()
    };
    engine::search(store, q, &opts)
        .unwrap()
        .hits
        .iter()
        .map(|h| (h.motion, h.score.to_bits()))
        .collect()
}

/// Rewrites every row map as schema 1 wrote it (i64) and the version as 1.
fn make_schema_1(db: &std::path::Path) {
    let c = rusqlite::Connection::open(db).unwrap();
    let parts: Vec<String> = c
        .prepare("SELECT part FROM dict_rows")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    for part in parts {
        let ids = {
            let store = Store::open_with(db, OpenMode::ReadOnly).unwrap();
            store
                .dictionary_ids(Part::from_name(&part).unwrap())
                .unwrap()
        };
        let wide: Vec<u8> = ids.iter().flat_map(|x| x.to_le_bytes()).collect();
        c.execute(
            "UPDATE dict_rows SET ids = ?1 WHERE part = ?2",
            rusqlite::params![wide, part],
        )
        .unwrap();
    }
    c.execute(
        "UPDATE meta SET value = '1' WHERE key = 'schema_version'",
        [],
    )
    .unwrap();
}

fn schema_version(db: &std::path::Path) -> String {
    rusqlite::Connection::open(db)
        .unwrap()
        .query_row(
            "SELECT value FROM meta WHERE key = 'schema_version'",
            [],
            |r| r.get(0),
        )
        .unwrap()
}

#[test]
fn row_maps_are_stored_in_four_bytes_a_row() {
    let dir = tempfile::tempdir().unwrap();
    let db = segmented(dir.path());
    let m = maps(&db);
    assert!(m.iter().any(|(p, _, _)| p == "whole") && m.iter().any(|(p, _, _)| p == "legs"));
    for (part, rows, bytes) in &m {
        assert!(*rows > 100, "{part}: {rows} rows");
        assert_eq!(*bytes, rows * 4, "row map of part {part}");
    }
    assert_eq!(schema_version(&db), "2");
    // The in-memory write path (replace_indexes) writes narrow maps too.
    let mut store = Store::open(&db).unwrap();
    let (model, info) = store.model(Part::Whole).unwrap().unwrap();
    let (dictionary, ids) = store.dictionary(Part::Whole, &model, None).unwrap();
    store
        .replace_indexes(&[buyofu::store::index_tables::StoredIndex {
            part: Part::Whole,
            info,
            model,
            ids: ids.clone(),
            dictionary,
        }])
        .unwrap();
    let m = maps(&db);
    assert_eq!(
        m,
        vec![("whole".into(), ids.len() as i64, ids.len() as i64 * 4)]
    );
    assert_eq!(store.dictionary_ids(Part::Whole).unwrap(), ids);
}

#[test]
fn a_schema_1_library_with_wide_row_maps_answers_the_same_and_is_marked_2() {
    let dir = tempfile::tempdir().unwrap();
    let db = segmented(dir.path());
    let queries = ["mae geri", "jodan uke", "gedan barai kamae"];
    let (narrow_hits, narrow_ids) = {
        let store = Store::open_with(&db, OpenMode::ReadOnly).unwrap();
        let h: Vec<_> = queries.iter().map(|q| hits(&store, q)).collect();
        (h, store.dictionary_ids(Part::Legs).unwrap())
    };
    assert!(narrow_hits.iter().all(|h| !h.is_empty()));
    make_schema_1(&db);
    assert!(maps(&db).iter().all(|(_, rows, bytes)| *bytes == rows * 8));
    {
        // Read-only (as `serve` opens it): read as it is, nothing written.
        let store = Store::open_with(&db, OpenMode::ReadOnly).unwrap();
        let h: Vec<_> = queries.iter().map(|q| hits(&store, q)).collect();
        assert_eq!(h, narrow_hits);
        assert_eq!(store.dictionary_ids(Part::Legs).unwrap(), narrow_ids);
        // The cold CLI path reads the maps' prefixes: the same answer.
        let cli = Cli::new()
            .db(&db)
            .args(["search", "mae geri", "--json", "--top", "20"])
            .json();
        let ids: Vec<i64> = cli["hits"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["motion"].as_i64().unwrap())
            .collect();
        let want: Vec<i64> = narrow_hits[0].iter().map(|h| h.0).collect();
        assert_eq!(ids, want);
    }
    assert_eq!(schema_version(&db), "1");
    drop(Store::open(&db).unwrap());
    assert_eq!(schema_version(&db), "2", "a writable open marks schema 2");
    // Re-training writes narrow maps again, and the answers stay.
    let mut store = Store::open(&db).unwrap();
    engine::train(&mut store, &TrainOptions::default()).unwrap();
    assert!(maps(&db).iter().all(|(_, rows, bytes)| *bytes == rows * 4));
    let h: Vec<_> = queries.iter().map(|q| hits(&store, q)).collect();
    assert_eq!(h, narrow_hits);
}

#[test]
fn a_row_map_of_a_damaged_length_is_an_error_naming_the_part() {
    let dir = tempfile::tempdir().unwrap();
    let db = segmented(dir.path());
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute(
            "UPDATE dict_rows SET ids = substr(ids, 1, length(ids) - 2) WHERE part = 'legs'",
            [],
        )
        .unwrap();
    }
    let store = Store::open_with(&db, OpenMode::ReadOnly).unwrap();
    let e = store.dictionary_ids(Part::Legs).unwrap_err().to_string();
    assert!(e.contains("legs") && e.contains("bytes a row"), "{e}");
    let err = Cli::new().db(&db).args(["search", "mae geri"]).fails(1);
    assert!(err.contains("legs"), "{err}");
}

/// `train --landmarks N` caps the RBF map's landmarks (the cost guard of training at scale);
/// the default cap is 256.
#[test]
fn train_landmarks_caps_the_kernel_map() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 3).0;
    let m = |db: &std::path::Path| {
        let store = Store::open_with(db, OpenMode::ReadOnly).unwrap();
        let (model, _) = store.model(Part::Whole).unwrap().unwrap();
        model.kernel().map(|k| k.m)
    };
    Cli::new()
        .db(&db)
        .args(["train", "--part", "whole", "--landmarks", "40"])
        .ok();
    assert_eq!(m(&db), Some(40));
    let t = Cli::new()
        .db(&db)
        .args(["train", "--part", "whole", "--json"])
        .json();
    let rows = t["training_motions"].as_u64().unwrap() as usize;
    assert!(rows > 40, "{t}");
    assert_eq!(m(&db), Some(rows.min(256)), "{rows} training motions");
    assert_eq!(t["landmarks"].as_u64(), Some(rows.min(256) as u64), "{t}");
    let t = Cli::new()
        .db(&db)
        .args(["train", "--part", "whole", "--kernel", "linear", "--json"])
        .json();
    assert_eq!(m(&db), None);
    assert!(t.get("landmarks").is_none(), "{t}");
}
