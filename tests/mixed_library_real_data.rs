//! A library of several vocabularies: the three public datasets imported as
//! three collections and trained together, searched with every single word and
//! word pair that two or more stored names hold. A motion is relevant when its
//! name holds the query's words (`kick` is in `kick normal` and in
//! `kickLFront1Reps`), so a word must find every motion named with it. Then
//! `segment`, and the labelled motions must still come first, once each.
//! Skipped with a reason when `../shared/data` is absent (fails under CI).

mod common;

use buyofu::engine::{self, SearchOptions, Searcher, TrainOptions};
use buyofu::ingest::{ImportOptions, datasets::Dataset, import};
use buyofu::store::{MotionSource, Store};
use buyofu::words::{Vocabulary, distinct_words, tokenize_with};
use std::collections::{BTreeMap, BTreeSet};

fn average_precision(relevant: &[bool], total: usize) -> f64 {
    if total == 0 {
        return 0.0;
    }
    let (mut hits, mut sum) = (0usize, 0.0);
    for (i, &r) in relevant.iter().enumerate() {
        if r {
            hits += 1;
            sum += hits as f64 / (i + 1) as f64;
        }
    }
    sum / total as f64
}

#[test]
fn every_motion_with_the_word_is_found_in_a_mixed_library() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("mixed.db");
    let mut store = Store::open(&db).unwrap();
    for (name, ds, path) in [
        ("bandai", Dataset::Bandai, d.join("bandai-namco")),
        ("hdm05", Dataset::Hdm05, d.join("hdm05/amc")),
        ("mocap6", Dataset::Mocap6, d.join("cmu-mocap6/amc")),
    ] {
        let opts = ImportOptions {
            collection: name.into(),
            dataset: Some(ds),
            ..Default::default()
        };
        import(&mut store, &[path], &opts, &|| {}).unwrap();
    }
    engine::train(&mut store, &TrainOptions::default()).unwrap();
    let motions = store.motions(&Default::default()).unwrap();
    let names: Vec<(i64, String)> = motions
        .iter()
        .filter_map(|m| Some((m.id, m.name.clone()?)))
        .collect();
    let vocab = Vocabulary::learn(names.iter().map(|(_, n)| n.as_str()));
    let words_of = |n: &str| distinct_words(&tokenize_with(n, Some(&vocab)));
    let by_id: BTreeMap<i64, Vec<String>> =
        names.iter().map(|(id, n)| (*id, words_of(n))).collect();
    // Queries: every word and word pair held by at least two distinct names
    // (digits are no motion words).
    let distinct: BTreeSet<Vec<String>> = by_id.values().cloned().collect();
    let mut counts: BTreeMap<Vec<String>, usize> = BTreeMap::new();
    for n in &distinct {
        let w: Vec<&String> = n
            .iter()
            .filter(|w| !w.chars().all(|c| c.is_ascii_digit()))
            .collect();
        for (i, a) in w.iter().enumerate() {
            *counts.entry(vec![(*a).clone()]).or_default() += 1;
            for b in &w[i + 1..] {
                *counts.entry(vec![(*a).clone(), (*b).clone()]).or_default() += 1;
            }
        }
    }
    let queries: Vec<Vec<String>> = counts
        .into_iter()
        .filter(|(_, c)| *c >= 2)
        .map(|(q, _)| q)
        .collect();
    assert!(queries.len() > 50, "{} queries", queries.len());
    let searcher = Searcher::load(&store).unwrap();
    let run = |searcher: &Searcher, every: usize| -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for q in queries.iter().step_by(every) {
            let text = q.join(" ");
            let opts = SearchOptions {
                top: names.len(),
                ..Default::default()
            };
            let res = searcher.search(&text, &opts).unwrap();
            let holds = |id: i64| {
                by_id
                    .get(&id)
                    .is_some_and(|w| q.iter().all(|x| w.contains(x)))
            };
            let total = by_id.keys().filter(|&&id| holds(id)).count();
            let rel: Vec<bool> = res.hits.iter().map(|h| holds(h.motion)).collect();
            // One motion, one row.
            let ids: BTreeSet<i64> = res.hits.iter().map(|h| h.motion).collect();
            assert_eq!(ids.len(), res.hits.len(), "`{text}` lists a motion twice");
            out.push((text, average_precision(&rel, total)));
        }
        out
    };
    let report = |what: &str, aps: &[(String, f64)]| -> f64 {
        let mean = aps.iter().map(|a| a.1).sum::<f64>() / aps.len() as f64;
        let mut worst = aps.to_vec();
        worst.sort_by(|a, b| a.1.total_cmp(&b.1));
        eprintln!(
            "mixed library, {what}: {} queries, mean AP {mean:.3}, worst {:?}",
            aps.len(),
            &worst[..5.min(worst.len())]
        );
        mean
    };
    let aps = run(&searcher, 1);
    let mean = report("labelled motions", &aps);
    assert!(mean >= 0.95, "mean AP {mean:.3}");
    for (q, ap) in &aps {
        assert!(*ap >= 0.80, "`{q}`: AP {ap:.3}");
    }
    // Only these checks of the candidates: `segment`, then the labelled motions
    // are listed first and once each (their candidates folded into them).
    engine::segment(&mut store, &Default::default()).unwrap();
    let searcher = Searcher::load(&store).unwrap();
    let res = searcher
        .search(
            "walk",
            &SearchOptions {
                top: 20,
                ..Default::default()
            },
        )
        .unwrap();
    assert!(
        res.hits.iter().all(|h| h.source == MotionSource::Manual
            && h.name
                .as_deref()
                .is_some_and(|n| n.to_lowercase().contains("walk"))),
        "{:?}",
        res.hits.iter().map(|h| &h.label).collect::<Vec<_>>()
    );
    assert!(res.hits.iter().any(|h| h.candidate.is_some()));
    let aps = run(&searcher, 5);
    let mean = report("labelled motions after segment (every 5th query)", &aps);
    assert!(mean >= 0.95, "after segment: mean AP {mean:.3}");
    // A query with no known word: no hits, even among candidates.
    let none = searcher
        .search("somersault", &SearchOptions::default())
        .unwrap();
    assert!(none.hits.is_empty() && none.classes.is_empty());
}
