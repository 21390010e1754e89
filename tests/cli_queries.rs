//! Queries people type: inflections, typos, compounds, synonyms and the
//! single-word fallback, each reported in the JSON and in the terminal line; the
//! `words`, `motions` and `synonyms` commands; the hint for `--source auto` before
//! `segment`.

mod common;

use common::*;
use std::path::{Path, PathBuf};

const NAMES: &[&str] = &[
    "kick front",
    "walk",
    "walk turn left",
    "walk turn right",
    "wave right hand",
    "raise hands",
    "bye",
    "byebye",
    "jump jack",
    "run",
];

/// A database with two takes of every name in `NAMES`, trained on the whole body.
fn trained_db(dir: &Path) -> PathBuf {
    let takes = write_takes(&dir.join("in"), 2 * NAMES.len(), 60);
    let mut labels = String::new();
    for (i, _) in takes.iter().enumerate() {
        labels.push_str(&format!("take_{i:03}\t0\t59\twhole\t{}\n", NAMES[i / 2]));
    }
    let lf = dir.join("labels.tsv");
    std::fs::write(&lf, labels).unwrap();
    let db = dir.join("q.db");
    let run = |args: &[&str]| Cli::new().db(&db).args(args).ok();
    run(&[
        "import",
        "--labels",
        lf.to_str().unwrap(),
        dir.join("in").to_str().unwrap(),
    ]);
    run(&["train", "--part", "whole"]);
    db
}

fn search(db: &Path, q: &str, extra: &[&str]) -> serde_json::Value {
    Cli::new()
        .db(db)
        .args(["search", q, "--json"])
        .args(extra)
        .json()
}

fn words(v: &serde_json::Value) -> Vec<String> {
    v["words"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect()
}

fn reasons(v: &serde_json::Value) -> Vec<String> {
    v["corrections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["reason"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn inflections_typos_compounds_and_fallback() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    // Inflections: stemmed to the trained word, reported, hits returned.
    for (q, w) in [
        ("kicks", vec!["kick"]),
        ("waving", vec!["wave"]),
        ("walking", vec!["walk"]),
        ("runs", vec!["run"]),
        ("raised hands", vec!["raise", "hand"]),
    ] {
        let v = search(&db, q, &[]);
        assert_eq!(words(&v), w, "{q}");
        assert!(reasons(&v).contains(&"inflection".to_string()), "{q}: {v}");
        assert!(!v["hits"].as_array().unwrap().is_empty(), "{q}");
        assert!(v["unknown_words"].as_array().unwrap().is_empty(), "{q}");
    }
    // A typo with one close word is corrected; a far one gets nothing.
    let v = search(&db, "wlak", &[]);
    assert_eq!(words(&v), ["walk"]);
    assert_eq!(reasons(&v), ["typo"]);
    let v = search(&db, "qqqqqq", &[]);
    assert_eq!(v["unknown_words"][0], "qqqqqq");
    assert!(v["hits"].as_array().unwrap().is_empty());
    // Ambiguous typo: suggestions, not a correction.
    let v = search(&db, "wale", &[]);
    assert!(v["suggestions"]["wale"].as_array().is_some(), "{v}");
    // Compounds: joined against the vocabulary, or inflected parts.
    let v = search(&db, "bye bye", &[]);
    assert_eq!(words(&v), ["byebye"]);
    assert_eq!(reasons(&v), ["joined"]);
    assert_eq!(search(&db, "bye", &[])["words"][0], "bye");
    assert_eq!(words(&search(&db, "jumping jacks", &[])), ["jump", "jack"]);
    // Fallback: known words in no trained pair still count as single words.
    let v = search(&db, "kick right", &[]);
    let classes = v["classes"].as_array().unwrap();
    assert_eq!(classes.len(), 2, "{v}");
    assert!(classes.iter().all(|c| c["kind"] == "word"));
    assert!(!v["hits"].as_array().unwrap().is_empty());
    let v = search(&db, "run fast", &[]);
    assert_eq!(v["classes"][0]["words"][0], "run");
    assert_eq!(v["unknown_words"][0], "fast");
    assert!(!v["hits"].as_array().unwrap().is_empty());
    // The terminal says it in one line, before the hits.
    let text = Cli::new().db(&db).args(["search", "kicks rihgt"]).ok();
    let first = text.lines().next().unwrap();
    assert!(
        first.contains("kicks -> kick") && first.contains("rihgt -> right"),
        "{text}"
    );
    assert!(first.contains("single words"), "{text}");
    assert!(
        text.lines().skip(1).all(|l| l.chars().count() <= 100),
        "{text}"
    );
    assert!(
        !text.contains(dir.path().to_str().unwrap()),
        "paths only with --verbose"
    );
}

#[test]
fn synonyms_words_motions_and_the_auto_hint() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let syn = dir.path().join("syn.toml");
    std::fs::write(&syn, "stroll = \"walk\"\n").unwrap();
    let cli = |args: &[&str]| Cli::new().db(&db).args(args);
    let ok = |args: &[&str]| cli(args).ok();
    ok(&["synonyms", "set", syn.to_str().unwrap()]);
    let v = search(&db, "strolling", &[]);
    assert_eq!(words(&v), ["walk"]);
    assert_eq!(reasons(&v), ["synonym"]);
    let w = cli(&["words", "--json"]).json();
    assert_eq!(w["synonyms"]["stroll"], "walk");
    assert!(
        w["words"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["word"] == "walk" && x["count"] == 6)
    );
    assert!(
        w["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["pair"][0] == "left")
    );
    let m = cli(&["motions", "--name", "TURN", "--json"]).json();
    assert_eq!(m["motions"].as_array().unwrap().len(), 4);
    assert!(ok(&["motions"]).contains("walk turn left"));
    // A bad synonyms file is refused with exit 1 and the store keeps the old ones.
    std::fs::write(&syn, "stroll = 3\n").unwrap();
    cli(&["synonyms", "set", syn.to_str().unwrap()]).fails(1);
    assert!(ok(&["synonyms", "show"]).contains("stroll"));
    // Before `segment`, --source auto says why there is nothing.
    let text = ok(&["search", "walk", "--source", "auto"]);
    assert!(text.contains("buyofu segment"), "{text}");
}

/// Sub-query ranking: a plain `walk` comes before the turns for `walk`, and the
/// left turns before the right turns for `walk turn left` (real Bandai data).
#[test]
fn sub_queries_rank_the_plain_motion_first_on_real_data() {
    let Some(d) = shared_data() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("b.db");
    let run = |args: &[&str]| Cli::new().db(&db).args(args).ok();
    let ds2 = d.join("bandai-namco/dataset-2");
    run(&[
        "import",
        "--dataset",
        "bandai",
        "--collection",
        "b",
        ds2.to_str().unwrap(),
    ]);
    run(&["train", "--part", "whole"]);
    let names = |q: &str| -> Vec<String> {
        search(&db, q, &["--top", "10"])["hits"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["name"].as_str().unwrap().to_string())
            .collect()
    };
    let walk = names("walk");
    assert!(walk.iter().all(|n| n.starts_with("walk ")), "{walk:?}");
    let left = names("walk turn left");
    assert!(
        left.iter().all(|n| n.starts_with("walk-turn-left")),
        "{left:?}"
    );
}

/// A query with no known word lists nothing (it listed every motion at score
/// 0.00), exits 0 and says that no motion is named with it.
#[test]
fn a_query_of_unknown_words_lists_no_hits() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let v = search(&db, "somersault", &[]);
    assert_eq!(v["hits"].as_array().unwrap().len(), 0);
    assert_eq!(v["classes"].as_array().unwrap().len(), 0);
    let out = Cli::new().db(&db).args(["search", "somersault"]).ok();
    assert!(out.contains("no motion is named `somersault`"), "{out}");
    assert!(out.contains("no hits"), "{out}");
}

/// `jump` is a word of `jump jack`, not a typo of it; `hop` is no typo of
/// `up`-like words but offers `jump` by meaning.
#[test]
fn an_unknown_real_word_offers_words_of_its_meaning() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let v = search(&db, "leap", &[]);
    assert_eq!(v["hits"].as_array().unwrap().len(), 0);
    assert_eq!(v["related"]["leap"][0], "jump", "{}", v["related"]);
    assert!(
        v["suggestions"].get("leap").is_none(),
        "{}",
        v["suggestions"]
    );
}

/// Result lines show each hit's motion id (what `show`, `export` and
/// `--like` take), and `--collection` / `--limit` are accepted for `--in`
/// and `--top`.
#[test]
fn result_lines_show_motion_ids_and_flags_have_their_other_spellings() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let v = search(&db, "walk", &["--collection", "default", "--limit", "3"]);
    let hits = v["hits"].as_array().unwrap();
    assert_eq!(hits.len(), 3);
    let out = Cli::new()
        .db(&db)
        .args(["search", "walk", "--top", "3"])
        .ok();
    let first = out
        .lines()
        .find(|l| l.trim_start().starts_with("1 "))
        .unwrap();
    let id = hits[0]["motion"].as_i64().unwrap().to_string();
    assert!(
        first.split_whitespace().nth(1) == Some(id.as_str()),
        "{first}"
    );
    // Every hit holds the query word first: the name tiers.
    assert!(
        hits.iter()
            .all(|h| h["name"].as_str().unwrap().contains("walk"))
    );
    assert!(hits.iter().all(|h| h["strength"].as_f64().is_some()));
}

/// A query of 2,000 unknown words, or of one 100,000-letter word, answers
/// quickly with no hits (every pair of the 2,000 words was formed, and every
/// cut of the long word looked up: seconds to minutes).
#[test]
fn long_queries_of_unknown_words_answer_without_hits() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let mut words = Vec::new();
    let mut s = 7u64;
    for _ in 0..2000 {
        let w: String = (0..6)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (b'a' + ((s >> 33) % 26) as u8) as char
            })
            .collect();
        words.push(w);
    }
    for q in [words.join(" "), "q".repeat(100_000)] {
        let run = Cli::new()
            .db(&db)
            .args(["search", &q, "--json"])
            .run_with_deadline(60)
            .expect("the query finished within 60 s");
        assert_eq!(run.code(), 0);
        let v: serde_json::Value = serde_json::from_str(&run.stdout_text()).unwrap();
        assert_eq!(v["hits"].as_array().unwrap().len(), 0);
    }
}

/// `search ""` exited 0 with ten arbitrary hits, and `motions --collection
/// nosuch` exited 0 while `list` exits 1: an empty query is a usage error
/// (2), an unknown collection a failed command (1) naming the known ones.
#[test]
fn an_empty_query_and_an_unknown_collection_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let db = trained_db(dir.path());
    let err = Cli::new().db(&db).args(["search", ""]).fails(2);
    assert!(err.contains("empty"), "{err}");
    Cli::new().db(&db).args(["search", "   "]).fails(2);
    let err = Cli::new()
        .db(&db)
        .args(["motions", "--collection", "nosuch"])
        .fails(1);
    assert!(err.contains("nosuch") && err.contains("default"), "{err}");
}
