//! Issue 12 (peak memory bounded independently of N): `train`, `segment` and
//! `import` write each part's dictionary batch by batch into the store
//! (`engine::register::index_part`), never holding every row at once. These
//! tests pin that the stored dictionaries are exactly the in-memory ones
//! (`engine::register::build_dictionary`, the reference), bit for bit, with
//! batches small enough that a small library is indexed in many pieces; that a
//! second segmentation (which copies the labelled rows instead of recomputing
//! them) gives the same bytes; and that a kill between batches loses nothing.

mod common;

use buyofu::engine::register::{build_dictionary, dictionary_motions};
use buyofu::engine::{self, SegmentOptions, TrainOptions};
use buyofu::features::Part;
use buyofu::ingest::ImportOptions;
use buyofu::ingest::datasets::Dataset;
use buyofu::store::{MotionFilter, Store};
use buyofu::synth::{SynthParams, generate, write_set};
use common::cli::Cli;

fn synth_db(dir: &std::path::Path) -> std::path::PathBuf {
    common::synth_db(dir, 5).0
}

/// Every trained part's stored dictionary equals the in-memory reference over
/// the same motions, bit for bit (values, statistics, row map).
fn assert_stored_equals_reference(store: &Store) {
    let all = store.motions(&MotionFilter::default()).unwrap();
    let parts = store.indexed_parts().unwrap();
    assert!(!parts.is_empty());
    for part in parts {
        let (model, info) = store.model(part).unwrap().unwrap();
        let motions = dictionary_motions(&all, part);
        let (want, want_ids) =
            build_dictionary(store, &model, &motions, part, &info.features).unwrap();
        let (got, got_ids) = store.dictionary(part, &model, None).unwrap();
        assert_eq!(got_ids, want_ids, "row map of part {part}");
        assert_eq!(got.rows(), want.rows(), "rows of part {part}");
        let bits = |d: &buyofu::index::dictionary::Dictionary| -> Vec<Vec<u32>> {
            d.to_blobs()
                .into_iter()
                .map(|(_, b)| {
                    b.chunks(4)
                        .map(|c| u32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
                        .collect()
                })
                .collect()
        };
        assert_eq!(bits(&got), bits(&want), "blobs of part {part}");
    }
}

#[test]
fn streamed_dictionaries_equal_the_in_memory_ones_in_small_batches() {
    // Every test of this process indexes in batches of 700 candidates.
    engine::register::set_batch_rows(700);
    let dir = tempfile::tempdir().unwrap();
    let db = synth_db(dir.path());
    let mut store = Store::open(&db).unwrap();
    engine::train(
        &mut store,
        &TrainOptions {
            parts: vec![Part::Whole, Part::Legs, Part::RightArm],
            ..Default::default()
        },
    )
    .unwrap();
    assert_stored_equals_reference(&store);
    let s = engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert!(
        s.candidates > 3 * 700,
        "{} candidates: too few for several batches",
        s.candidates
    );
    assert_stored_equals_reference(&store);
    // Again: the labelled rows are copied from the stored dictionary this time.
    let before = store.dictionary_ids(Part::Legs).unwrap();
    let again = engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert_eq!(again.candidates, s.candidates);
    assert_eq!(
        store.dictionary_ids(Part::Legs).unwrap().len(),
        before.len()
    );
    assert_stored_equals_reference(&store);
    // Re-training with candidates present re-indexes them all, batch by batch.
    engine::train(&mut store, &TrainOptions::default()).unwrap();
    assert_stored_equals_reference(&store);
    // So does an import into the segmented, trained library.
    let more = dir.path().join("more");
    let set = generate(&SynthParams {
        seed: 6,
        performers: 1,
        ..Default::default()
    });
    write_set(&set, &more).unwrap();
    let opts = ImportOptions {
        collection: "more".into(),
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    engine::register::import_and_index(&mut store, &[more], &opts, &|| {}).unwrap();
    assert_stored_equals_reference(&store);
}

/// A kill between two batches of the indexing (the failpoint `index-batch`
/// aborts like kill -9) leaves the database as it was; the retry completes.
#[test]
#[cfg_attr(not(feature = "failpoints"), ignore = "needs --features failpoints")]
fn a_kill_between_index_batches_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = synth_db(dir.path());
    Cli::new().db(&db).args(["train"]).ok();
    Cli::new().db(&db).args(["segment"]).ok();
    let fingerprint = || {
        let s = Store::open(&db).unwrap();
        let ids = s.dictionary_ids(Part::Whole).unwrap();
        let (model, _) = s.model(Part::Whole).unwrap().unwrap();
        let (d, _) = s.dictionary(Part::Whole, &model, None).unwrap();
        let n = s.motions(&MotionFilter::default()).unwrap().len();
        (ids, d.to_blobs(), n)
    };
    let before = fingerprint();
    let o = Cli::new()
        .db(&db)
        .args(["segment"])
        .env("BUYOFU_INDEX_BATCH_ROWS", "500")
        .env("BUYOFU_FAILPOINT", "index-batch=2")
        .run();
    assert!(!o.status.success(), "the failpoint should have killed it");
    assert!(
        fingerprint() == before,
        "a killed segment changed the database"
    );
    Cli::new()
        .db(&db)
        .args(["segment"])
        .env("BUYOFU_INDEX_BATCH_ROWS", "500")
        .ok();
    assert!(fingerprint() == before, "the same segmentation again");
    Cli::new().db(&db).args(["check"]).ok();
}
