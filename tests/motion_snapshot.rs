//! Issue 12 (cold query): readers load the motions' metadata from one
//! snapshot blob (`store::motion_snapshot`) instead of a million SQL rows.
//! The blob is a cache: after every write that changes `motions` it must
//! equal the table, a rolled-back write must leave it matching the table as
//! it was, and a snapshot that is stale, damaged or missing must never be
//! used (the table is read instead).

mod common;

use buyofu::engine::{self, SegmentOptions, TrainOptions};
use buyofu::features::Part;
use buyofu::store::{MotionSpan, Store, StoreError};

type Key = (
    i64,
    i64,
    (i64, i64),
    Part,
    Option<String>,
    buyofu::rank::MotionSource,
);

fn key(m: MotionSpan) -> Key {
    (m.id, m.take, m.frames, m.part, m.name, m.source)
}

/// What readers get, and what the table holds.
fn read_both(store: &Store) -> (Vec<Key>, Vec<Key>) {
    let mut read = Vec::new();
    store.for_each_motion_span(|m| read.push(key(m))).unwrap();
    let mut table = Vec::new();
    store
        .for_each_motion_span_in_table(|m| table.push(key(m)))
        .unwrap();
    (read, table)
}

fn assert_current_and_equal(store: &Store, when: &str) {
    assert!(
        store.motion_snapshot_is_current().unwrap(),
        "{when}: the snapshot is not current"
    );
    let (read, table) = read_both(store);
    assert!(!table.is_empty(), "{when}: no motions");
    assert_eq!(read, table, "{when}: snapshot and table differ");
    assert!(
        store.motion_snapshot_problems().unwrap().is_empty(),
        "{when}"
    );
}

#[test]
fn motion_snapshot_follows_import_segment_and_remove() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 3).0;
    let mut store = Store::open(&db).unwrap();
    assert_current_and_equal(&store, "after import");
    engine::train(
        &mut store,
        &TrainOptions {
            parts: vec![Part::Whole, Part::Legs],
            ..Default::default()
        },
    )
    .unwrap();
    assert_current_and_equal(&store, "after train");
    let s = engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert!(s.candidates > 0);
    assert_current_and_equal(&store, "after segment");
    engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert_current_and_equal(&store, "after a second segment");
    let take = store.takes(&[]).unwrap()[1].id;
    store
        .atomically(|s| s.remove_takes(&[take]).map(|_| ()))
        .unwrap();
    assert_current_and_equal(&store, "after remove");
    // A fresh read-only connection sees the same.
    drop(store);
    let ro = Store::open_with(&db, buyofu::store::OpenMode::ReadOnly).unwrap();
    assert_current_and_equal(&ro, "read-only reopen");
}

#[test]
fn motion_snapshot_of_a_rolled_back_write_is_the_one_before() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 4).0;
    let mut store = Store::open(&db).unwrap();
    let (before, _) = read_both(&store);
    let take = store.takes(&[]).unwrap()[0].id;
    let out: Result<(), StoreError> = store.atomically(|s| {
        s.insert_auto_motions(&[(take, 0, 5, Part::Whole)])?;
        s.delete_auto_motions(&[take])?;
        s.insert_auto_motions(&[(take, 1, 6, Part::Whole)])?;
        Err(StoreError::Corrupt("rolled back on purpose".into()))
    });
    assert!(out.is_err());
    assert_current_and_equal(&store, "after the rollback");
    assert_eq!(read_both(&store).0, before);
    // Many writes in one transaction: one snapshot at the commit, equal to the table.
    store
        .atomically(|s| {
            s.insert_auto_motions(&[(take, 0, 5, Part::Whole)])?;
            s.insert_auto_motions(&[(take, 2, 9, Part::Legs)])?;
            Ok::<(), StoreError>(())
        })
        .unwrap();
    assert_current_and_equal(&store, "after two inserts in one transaction");
    assert_eq!(read_both(&store).0.len(), before.len() + 2);
    // Outside `atomically`, each write is its own transaction and snapshot.
    store
        .insert_auto_motions(&[(take, 3, 7, Part::Whole)])
        .unwrap();
    assert_current_and_equal(&store, "after a lone insert");
}

/// Opens `db` afresh: its snapshot is not current, and readers get the table.
fn assert_table_is_read(db: &std::path::Path) {
    let store = Store::open(db).unwrap();
    assert!(!store.motion_snapshot_is_current().unwrap());
    let (read, table) = read_both(&store);
    assert_eq!(read, table);
}

#[test]
fn stale_damaged_or_missing_motion_snapshot_is_not_used() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 5).0;
    let raw = |sql: &str| {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute_batch(sql).unwrap();
    };
    // Another program deletes the last motion behind buyofu's back: the
    // largest id no longer matches the stamp.
    raw("DELETE FROM motions WHERE id = (SELECT MAX(id) FROM motions)");
    assert_table_is_read(&db);
    // The generation moved on (as a write of this build does) without a
    // new blob: stale.
    let mut store = Store::open(&db).unwrap();
    let take = store.takes(&[]).unwrap()[0].id;
    store
        .insert_auto_motions(&[(take, 0, 3, Part::Whole)])
        .unwrap();
    assert_current_and_equal(&store, "after a write");
    drop(store);
    raw("UPDATE meta SET value = '999' WHERE key = 'motions_generation'");
    assert_table_is_read(&db);
    // Damaged bytes with a current stamp.
    raw("UPDATE motion_snapshot SET generation = 999, bytes = x'42594D530105'");
    assert_table_is_read(&db);
    // No table at all (a file from before it), read-only.
    raw("DROP TABLE motion_snapshot");
    let ro = Store::open_with(&db, buyofu::store::OpenMode::ReadOnly).unwrap();
    assert!(!ro.motion_snapshot_is_current().unwrap());
    let (read, table) = read_both(&ro);
    assert_eq!(read, table);
    assert!(ro.motion_snapshot_problems().unwrap().is_empty());
}

/// `buyofu check` names a current snapshot that disagrees with the table
/// (a program that changed a motion without bumping the generation).
#[test]
fn check_reports_a_motion_snapshot_that_differs_from_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 6).0;
    let c = rusqlite::Connection::open(&db).unwrap();
    c.execute_batch(
        "UPDATE motions SET end_frame = end_frame - 1 WHERE id = (SELECT MIN(id) FROM motions)",
    )
    .unwrap();
    drop(c);
    let store = Store::open(&db).unwrap();
    let report = engine::maintenance::check(&store).unwrap();
    assert!(!report.ok);
    assert!(
        report.problems.iter().any(|p| p.contains("snapshot")),
        "{:?}",
        report.problems
    );
}

/// A blob whose header is sound but whose spans break off part-way: the
/// one-pass reader has handed some spans over when it finds out, and must
/// start over from the table (the catalogue of a search does), not keep them.
#[test]
fn motion_snapshot_damaged_part_way_restarts_from_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::synth_db(dir.path(), 7).0;
    let clean = {
        let store = Store::open(&db).unwrap();
        engine::train(&mut Store::open(&db).unwrap(), &TrainOptions::default()).unwrap();
        engine::search(&store, "mae geri", &Default::default()).unwrap()
    };
    let c = rusqlite::Connection::open(&db).unwrap();
    c.execute_batch("UPDATE motion_snapshot SET bytes = substr(bytes, 1, length(bytes) - 3)")
        .unwrap();
    drop(c);
    let store = Store::open(&db).unwrap();
    let got = std::cell::RefCell::new(Vec::new());
    let mut starts = Vec::new();
    store
        .for_each_motion_span_restartable(
            |n| {
                starts.push(n);
                got.borrow_mut().clear();
            },
            |m| got.borrow_mut().push(key(m)),
        )
        .unwrap();
    let (_, table) = read_both(&store);
    assert_eq!(got.into_inner(), table);
    assert_eq!(starts.len(), 2, "one attempt on the blob, one on the table");
    assert_eq!(starts[1], None);
    let again = engine::search(&store, "mae geri", &Default::default()).unwrap();
    assert_eq!(again.hits, clean.hits);
}
