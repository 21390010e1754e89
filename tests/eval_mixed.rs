//! The `mixed` protocol on the real data sets, quick: HDM05,
//! Bandai and mocap6 in one library, folds by performer across them, the
//! held-out motions ranked without and with their labels. Skipped with a
//! reason when the shared data is absent; fails then when CI=true.

mod common;

use buyofu::eval::{EvalParams, MethodSet, Protocol, ResultRow, mixed};
use buyofu::features::Part;
use std::collections::BTreeSet;

#[test]
fn mixed_folds_are_by_performer_across_the_datasets() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let set = mixed::load(&d).unwrap();
    let performers: BTreeSet<&str> = set.takes.iter().map(|t| t.performer.as_str()).collect();
    let collections: BTreeSet<&str> = performers.iter().map(|p| mixed::collection_of(p)).collect();
    eprintln!(
        "mixed: {} clips, {} takes, {} performer groups {performers:?}",
        set.clips.len(),
        set.takes.len(),
        performers.len()
    );
    assert_eq!(
        collections,
        BTreeSet::from(["bandai-namco", "cmu-mocap6", "hdm05"])
    );
    // 5 HDM05 actors, 5 + 3 Bandai groups, 2 mocap6 subjects.
    assert_eq!(performers.len(), 15);
    for seed in 1..=5 {
        let folds = mixed::folds(&set, mixed::FOLDS, seed);
        assert_eq!(folds.len(), mixed::FOLDS);
        let mut held = BTreeSet::new();
        for f in &folds {
            assert_eq!(f.train.len() + f.test.len(), set.clips.len());
            let groups: BTreeSet<&str> = f
                .test
                .iter()
                .map(|&i| set.performer(&set.clips[i]))
                .collect();
            assert_eq!(groups.len(), 3, "seed {seed} fold {}", f.name);
            for &i in &f.train {
                assert!(!groups.contains(set.performer(&set.clips[i])));
            }
            for g in groups {
                assert!(held.insert(g), "{g} held out twice");
            }
        }
        assert_eq!(held.len(), 15);
    }
}

fn check_row(r: &ResultRow) {
    assert_eq!(r.method, "default");
    assert_eq!(r.part, "whole");
    assert!(r.ap > 0.0 && r.ap <= 1.0, "{}: AP {}", r.label, r.ap);
    assert!(r.queries > 20, "{}: {} queries", r.label, r.queries);
    assert_eq!(r.worst.len(), mixed::WORST, "{}", r.label);
    for w in r.worst.windows(2) {
        assert!(w[0].ap <= w[1].ap);
    }
    for w in &r.worst {
        assert_eq!(r.per_query_ap.get(&w.query), Some(&w.ap));
        assert!(r.per_query_ap.values().all(|&ap| ap >= r.worst[0].ap));
    }
    let spanning = r.cross_collection_queries.unwrap();
    assert!(spanning > 0 && spanning <= r.queries);
}

#[test]
fn mixed_protocol_quick_on_real_data() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let t0 = std::time::Instant::now();
    let params = EvalParams {
        parts: vec![Part::Whole],
        methods: MethodSet::Main,
        ..Default::default()
    };
    let report = buyofu::eval::run(Protocol::Mixed, Some(&d), &params).unwrap();
    eprintln!("{}", report.markdown());
    eprintln!("mixed --quick: {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(report.dataset, "mixed");
    assert_eq!(report.folds, mixed::QUICK_FOLDS);
    assert_eq!(report.results.len(), 2);
    let row = |held: &str| {
        report
            .results
            .iter()
            .find(|r| r.options["held_out"] == held)
            .unwrap()
    };
    let (u, l) = (row("unlabelled"), row("labelled"));
    check_row(u);
    check_row(l);
    assert_eq!(u.queries, l.queries);
    assert_eq!(
        u.per_query_ap.keys().collect::<Vec<_>>(),
        l.per_query_ap.keys().collect::<Vec<_>>()
    );
    // The labels only add: every motion the name says is relevant ranks first.
    assert!(l.ap >= u.ap - 0.02, "labelled {} unlabelled {}", l.ap, u.ap);
    // A query is a word of a training name, never a substring or a digit.
    for q in u.per_query_ap.keys() {
        assert!(
            !q.split(' ').any(|w| w.chars().all(|c| c.is_numeric())),
            "{q}"
        );
    }
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["results"][0]["worst"].as_array().unwrap().len(), 5);
    assert!(json["results"][0]["worst"][0]["query"].is_string());
    assert!(report.markdown().contains("Worst 5 queries"));
}
