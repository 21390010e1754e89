//! The loaded searcher (every column in memory, what the server keeps) answers
//! exactly what a cold `engine::search` answers: the same hits in the same order
//! with the same scores, for labelled motions, candidates and both, with and
//! without filters.

use buyofu::engine::{self, SearchOptions, Searcher, SegmentOptions, TrainOptions};
use buyofu::features::Part;
use buyofu::ingest::{ImportOptions, datasets::Dataset};
use buyofu::store::{MotionSource, Store};
use buyofu::synth::{SynthParams, generate, write_set};

fn segmented_db(dir: &std::path::Path) -> std::path::PathBuf {
    let params = SynthParams {
        seed: 5,
        performers: 3,
        takes_per_performer: 4,
        ..Default::default()
    };
    write_set(&generate(&params), &dir.join("data")).unwrap();
    let db = dir.join("s.db");
    let mut store = Store::open(&db).unwrap();
    let synth = ImportOptions {
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    buyofu::import(&mut store, &[dir.join("data")], &synth).unwrap();
    engine::train(&mut store, &TrainOptions::default()).unwrap();
    engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    db
}

#[test]
fn loaded_searcher_equals_cold_search() {
    let dir = tempfile::tempdir().unwrap();
    let db = segmented_db(dir.path());
    let store = Store::open(&db).unwrap();
    assert_cold_equals_loaded(&store, &["default"]);
}

/// Labelled motions imported after the candidates lie at the end of the
/// dictionaries: the cold search, which loads the rival names' columns only up
/// to the last labelled row, must still answer as the loaded searcher.
#[test]
fn loaded_searcher_equals_cold_search_with_labelled_rows_after_candidates() {
    let dir = tempfile::tempdir().unwrap();
    let db = segmented_db(dir.path());
    let mut store = Store::open(&db).unwrap();
    let more = ImportOptions {
        dataset: Some(Dataset::Synth),
        collection: "more".into(),
        ..Default::default()
    };
    buyofu::import(&mut store, &[dir.path().join("data")], &more).unwrap();
    assert_cold_equals_loaded(&store, &["default", "more"]);
}

fn assert_cold_equals_loaded(store: &Store, collections_to_try: &[&str]) {
    let hot = Searcher::load(store).unwrap();
    assert!(hot.parts().contains(&Part::Whole) && hot.parts().contains(&Part::Legs));
    assert!(hot.rows(Part::Whole) > 100, "{}", hot.rows(Part::Whole));
    let mut checked = 0;
    for q in ["mae geri", "jodan uke", "gedan barai kamae", "xyzzy"] {
        for source in [None, Some(MotionSource::Auto), Some(MotionSource::Manual)] {
            let filters = std::iter::once(vec![])
                .chain(collections_to_try.iter().map(|c| vec![c.to_string()]));
            for collections in filters {
                for explain in [false, true] {
                    let opts = SearchOptions {
                        top: 15,
                        source,
                        collections: collections.clone(),
                        explain,
                        ..Default::default()
                    };
                    let cold = engine::search(store, q, &opts).unwrap();
                    let warm = hot.search(q, &opts).unwrap();
                    let key = |o: &engine::SearchOutput| {
                        o.hits
                            .iter()
                            .map(|h| (h.motion, h.score.to_bits(), h.label.clone()))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(key(&cold), key(&warm), "{q} {source:?} {collections:?}");
                    assert_eq!(cold.hits, warm.hits);
                    assert_eq!(cold.fused_parts, warm.fused_parts);
                    assert_eq!(cold.duration_prior, warm.duration_prior);
                    assert_eq!(cold.score_scale, warm.score_scale);
                    assert_eq!(cold.pairs, warm.pairs);
                    checked += cold.hits.len();
                }
            }
        }
    }
    assert!(checked > 100, "{checked}");
    // The part filter and errors match too.
    let arms = SearchOptions {
        part: Part::RightArm,
        ..Default::default()
    };
    assert_eq!(
        engine::search(store, "jodan uke", &arms).unwrap().hits,
        hot.search("jodan uke", &arms).unwrap().hits
    );
    let unknown = SearchOptions {
        collections: vec!["nope".into()],
        ..Default::default()
    };
    assert_eq!(
        engine::search(store, "mae geri", &unknown)
            .unwrap_err()
            .to_string(),
        hot.search("mae geri", &unknown).unwrap_err().to_string()
    );
}
