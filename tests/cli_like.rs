//! `buyofu search --like`: a stored motion or a clip file as the query,
//! the example left out of its hits, the hit JSON of word search plus `like`,
//! explanations, auto candidates, and clear errors for bad input.

mod common;

use common::*;
use std::path::{Path, PathBuf};

const NAMES: &[&str] = &[
    "wave left arm",
    "wave left arm",
    "kick right leg",
    "kick right leg",
    "raise left arm",
    "raise left arm",
    "walk",
    "walk",
];

fn db(dir: &Path) -> PathBuf {
    trained_db_named(dir, "like", NAMES, 90)
}

fn run(db: &Path, args: &[&str]) -> Cli {
    Cli::new().db(db).args(args)
}

fn json_ok(db: &Path, args: &[&str]) -> serde_json::Value {
    run(db, args).json()
}

/// Motion ids of the base takes in take order.
fn motion_ids(db: &Path) -> Vec<(i64, String)> {
    let v = json_ok(db, &["motions", "--json"]);
    v["motions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["motion"].as_i64().unwrap(),
                m["take_stem"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

#[test]
fn like_a_stored_motion_leaves_it_out_and_reports_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = db(dir.path());
    let ids = motion_ids(&db);
    let (id, _) = ids[2].clone();
    let v = json_ok(
        &db,
        &["search", "--like", &id.to_string(), "--json", "--top", "5"],
    );
    assert_eq!(v["like"], serde_json::json!({"motion": id}));
    let hits = v["hits"].as_array().unwrap();
    assert_eq!(hits.len(), 5);
    assert!(hits.iter().all(|h| h["motion"].as_i64() != Some(id)));
    // The same hit shape as word search.
    let word = json_ok(&db, &["search", "kick right", "--json", "--top", "1"]);
    let keys = |h: &serde_json::Value| {
        let mut k: Vec<String> = h.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&hits[0]), keys(&word["hits"][0]));
    assert!(word.get("like").is_none(), "word search has no `like`");
    let scores: Vec<f64> = hits.iter().map(|h| h["score"].as_f64().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");
    // Ranks are 1..=5.
    let ranks: Vec<i64> = hits.iter().map(|h| h["rank"].as_i64().unwrap()).collect();
    assert_eq!(ranks, vec![1, 2, 3, 4, 5]);
    // Text mode says what was asked.
    let text = run(&db, &["search", "--like", &id.to_string()]).ok();
    assert!(text.contains(&format!("like motion {id}")), "{text}");
}

#[test]
fn like_a_file_finds_its_stored_copy_first() {
    let dir = tempfile::tempdir().unwrap();
    let db = db(dir.path());
    let ids = motion_ids(&db);
    // A copy of take 5 outside the store: not stored, found first.
    let copy = dir.path().join("example.bvh");
    std::fs::copy(dir.path().join("base/take_005.bvh"), &copy).unwrap();
    let before = fingerprint(&db);
    let v = json_ok(&db, &["search", "--like", copy.to_str().unwrap(), "--json"]);
    assert_eq!(fingerprint(&db), before, "the example is not stored");
    assert_eq!(v["like"]["file"], copy.display().to_string());
    assert_eq!(v["like"]["start_frame"], 0);
    assert_eq!(v["like"]["end_frame"], 89);
    assert_eq!(v["hits"][0]["take_stem"], "take_005");
    assert_eq!(v["hits"].as_array().unwrap().len(), ids.len().min(10));
    // The scan's best hits were re-ordered by DTW: every hit has its cost, the
    // stored copy costs nothing, and the others cost more.
    assert_eq!(v["refine"]["how"], "sum", "{v}");
    assert_eq!(v["refine"]["top"], 100);
    let costs = v["refine"]["dtw_costs"].as_object().unwrap();
    let cost = |h: &serde_json::Value| costs[&h["motion"].to_string()].as_f64().unwrap();
    let hits = v["hits"].as_array().unwrap();
    assert_eq!(costs.len(), hits.len(), "{v}");
    assert!(cost(&hits[0]) < 1e-6, "{v}");
    assert!(hits[1..].iter().all(|h| cost(h) > cost(&hits[0])), "{v}");
    // A frame range is used and reported.
    let v = json_ok(
        &db,
        &[
            "search",
            "--like",
            copy.to_str().unwrap(),
            "--frames",
            "10..60",
            "--json",
        ],
    );
    assert_eq!(v["like"]["start_frame"], 10);
    assert_eq!(v["like"]["end_frame"], 60);
}

#[test]
fn like_explains_the_word_pairs_shared_most() {
    let dir = tempfile::tempdir().unwrap();
    let db = db(dir.path());
    let id = motion_ids(&db)[0].0;
    let v = json_ok(
        &db,
        &["search", "--like", &id.to_string(), "--explain", "--json"],
    );
    // The shipped ranking is by dictionary rows: the explanation lists classes
    // (word pairs of the training names), largest share of the correlation first.
    let ex = v["hits"][0]["explain"].as_array().unwrap();
    assert!(!ex.is_empty(), "{v}");
    let words = json_ok(&db, &["words", "--json"]);
    let known: Vec<String> = words["words"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["word"].as_str().unwrap().to_string())
        .collect();
    for e in ex {
        for w in e["pair"].as_array().unwrap() {
            assert!(known.contains(&w.as_str().unwrap().to_string()), "{e}");
        }
    }
    let shares: Vec<f64> = ex.iter().map(|e| e["weight"].as_f64().unwrap()).collect();
    assert!(shares.windows(2).all(|w| w[0] >= w[1]), "{shares:?}");
}

#[test]
fn like_over_auto_candidates_skips_the_examples_own_frames() {
    let dir = tempfile::tempdir().unwrap();
    let db = db(dir.path());
    run(&db, &["segment"]).ok();
    let ids = motion_ids(&db);
    let (id, stem) = ids[0].clone();
    let v = json_ok(
        &db,
        &[
            "search",
            "--like",
            &id.to_string(),
            "--source",
            "auto",
            "--top",
            "50",
            "--json",
        ],
    );
    let hits = v["hits"].as_array().unwrap();
    assert!(!hits.is_empty());
    assert!(hits.iter().all(|h| h["source"] == "auto"));
    // No candidate of the example's own take agrees with it (0..89) by more than 0.5.
    for h in hits.iter().filter(|h| h["take_stem"] == stem.as_str()) {
        let (s, e) = (
            h["start_frame"].as_f64().unwrap(),
            h["end_frame"].as_f64().unwrap(),
        );
        let agree = 2.0 * (e.min(89.0) - s.max(0.0)) / (e - s + 89.0);
        assert!(agree <= 0.5, "{h}");
    }
    // Suppression: no two hits of one take agree by more than 0.5.
    for (i, a) in hits.iter().enumerate() {
        for b in &hits[i + 1..] {
            if a["take"] != b["take"] {
                continue;
            }
            let f = |h: &serde_json::Value, k: &str| h[k].as_f64().unwrap();
            let (a1, a2, b1, b2) = (
                f(a, "start_frame"),
                f(a, "end_frame"),
                f(b, "start_frame"),
                f(b, "end_frame"),
            );
            let agree = 2.0 * (a2.min(b2) - a1.max(b1)) / (a2 - a1 + b2 - b1);
            assert!(agree <= 0.5, "{a} {b}");
        }
    }
}

#[test]
fn like_bad_inputs_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let db = db(dir.path());
    let id = motion_ids(&db)[0].0.to_string();
    let copy = dir.path().join("base/take_001.bvh");
    let copy = copy.to_str().unwrap();
    let check = |args: &[&str], code: i32, needle: &str| {
        let err = run(&db, args).fails(code);
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    check(
        &["search", "--like", "999999"],
        1,
        "no basic motion with id 999999",
    );
    let missing = dir.path().join("nope.bvh");
    check(
        &["search", "--like", missing.to_str().unwrap()],
        1,
        "nope.bvh",
    );
    let garbage = dir.path().join("garbage.bvh");
    std::fs::write(&garbage, "HIERARCHY\nROOT Hips\n{\n").unwrap();
    check(
        &["search", "--like", garbage.to_str().unwrap()],
        1,
        "garbage.bvh",
    );
    check(
        &["search", "--like", copy, "--frames", "0..5000"],
        1,
        "out of range",
    );
    check(&["search", "--like", copy, "--frames", "12"], 2, "A..B");
    check(&["search", "--like", copy, "--frames", "9..3"], 2, "A..B");
    check(&["search", "walk", "--like", &id], 2, "cannot be used with");
    check(
        &["search", "--like", &id, "--frames", "0..10"],
        2,
        "--like FILE",
    );
    check(&["search"], 2, "required");
    // Under --json the error is one JSON object on stderr.
    let err = run(&db, &["search", "--like", "999999", "--json"]).fails(1);
    let e: serde_json::Value = serde_json::from_str(&err).unwrap();
    assert!(e["error"].as_str().unwrap().contains("999999"));
}
