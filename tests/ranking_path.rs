//! One ranking path: for a fold of a candidates protocol, the ranking `eval`
//! measures and the hits `engine::search` returns are the same motions in the
//! same order (the shipped default: fused whole + legs, duration prior,
//! suppression).

mod common;

use buyofu::engine::{self, SearchOptions, SegmentOptions};
use buyofu::eval::candidates::{FoldIndex, fold_candidates, fold_sets};
use buyofu::eval::{EvalParams, Protocol, methods, protocols};
use buyofu::features::Part;
use buyofu::index::dictionary::Dictionary;
use buyofu::ingest::{ImportOptions, datasets::Dataset};
use buyofu::rank::training::TrainingInfo;
use buyofu::rank::{MotionSource, RankParams};
use buyofu::store::{OpenMode, Store, StoredIndex};

#[test]
fn eval_fold_ranking_equals_engine_search_on_mocap6() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let protocol = Protocol::Mocap6;
    let params = EvalParams::default();
    let set = protocols::load(protocol, &data).unwrap();
    let primary = params.rank.fusion.primary();
    let folds = fold_sets(
        protocol,
        &set,
        params.seed,
        &params.segment,
        primary,
        params.inside_min_frac,
    );
    let fold = &folds[0];
    let cands = fold_candidates(&folds[..1], primary, &params.segment);
    let spec = methods::default_method();
    let index = FoldIndex::build(fold, &cands[0], &spec, &params.rank.fusion.parts()).unwrap();
    let rp = params.rank.checked().unwrap();

    // The same held-out takes in a store, the fold's models installed, then
    // segmented and indexed by the engine.
    let held = {
        let mut p: Vec<&str> = set.takes.iter().map(|t| t.performer.as_str()).collect();
        p.sort();
        p[0].to_string()
    };
    let opts = ImportOptions {
        dataset: Some(Dataset::Mocap6),
        collection: "test".into(),
        ..Default::default()
    };
    let root = data.join("cmu-mocap6").join("amc");
    let prepared: Vec<_> = buyofu::ingest::prepare(&[root], &opts, &|| {})
        .unwrap()
        .into_iter()
        .filter(|t| t.performer.as_deref() == Some(held.as_str()))
        .collect();
    assert_eq!(prepared.len(), fold.test.len());
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("fold.db");
    let mut store = Store::open_with(&db, OpenMode::Create).unwrap();
    engine::register::import_prepared_and_index(&mut store, &prepared, &opts).unwrap();
    let indexes: Vec<StoredIndex> = index
        .models()
        .into_iter()
        .map(|(part, model)| StoredIndex {
            part,
            info: TrainingInfo {
                version: TrainingInfo::VERSION,
                features: spec.features.clone(),
                config: *model.config(),
                from: Vec::new(),
                training_motions: index.training.len(),
                units: index.training.clone(),
                pairs: 0,
                classes: model.classes().len(),
                words: model.vocabulary().len(),
                dim: 0,
                total_d: model.total_d(),
            },
            model: model.clone(),
            ids: Vec::new(),
            dictionary: Dictionary::empty(model),
        })
        .collect();
    assert_eq!(indexes.len(), 2, "whole and legs");
    store.replace_indexes(&indexes).unwrap();
    let seg = engine::segment(
        &mut store,
        &SegmentOptions {
            parts: vec![primary],
            params: params.segment.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(seg.candidates, index.rows.len());
    let take_ids: Vec<i64> = store.takes(&[]).unwrap().iter().map(|t| t.id).collect();

    let spans = index.spans();
    let mut queries: Vec<String> = fold.test[0].segments.iter().map(|s| s.2.clone()).collect();
    queries.sort();
    queries.dedup();
    assert!(queries.len() >= 3);
    let top = 200;
    let mut ranked = 0;
    for q in &queries {
        let eval_order: Vec<(usize, usize, usize)> = index
            .rank(q, &rp, top)
            .unwrap()
            .iter()
            .map(|&r| spans[r as usize])
            .collect();
        let out = engine::search(
            &store,
            q,
            &SearchOptions {
                part: Part::Whole,
                top,
                source: Some(MotionSource::Auto),
                rank: RankParams::default(),
                ..Default::default()
            },
        )
        .unwrap();
        let search_order: Vec<(usize, usize, usize)> = out
            .hits
            .iter()
            .map(|h| {
                let ti = take_ids.iter().position(|&t| t == h.take).unwrap();
                (ti, h.start_frame as usize, h.end_frame as usize)
            })
            .collect();
        if eval_order.is_empty() {
            // No word of the query is known to this fold's model: no hits,
            // here and in search alike.
            assert!(out.classes.is_empty(), "`{q}`: no ranking");
            assert!(search_order.is_empty(), "`{q}`: junk hits");
            continue;
        }
        ranked += 1;
        assert_eq!(
            eval_order, search_order,
            "`{q}`: eval and search rank differently"
        );
    }
    assert!(ranked >= 3, "{ranked} of {} queries ranked", queries.len());
}
