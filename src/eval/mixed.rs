//! The `mixed` protocol: the three public datasets in one
//! library, searched with the words their names share.
//!
//! - **Data**: HDM05 (`hdm05/amc`), Bandai-Namco dataset-1 and dataset-2
//!   (`bandai-namco/dataset-{1,2}`) and CMU mocap6's labelled segments
//!   (`cmu-mocap6/amc` with `segments.tsv`), each through its dataset adapter.
//!   A take's performer becomes `SOURCE/PERFORMER` ([`performer_key`]): `hdm05/bd`,
//!   `bandai-namco/dataset-2/d2-g1`, `cmu-mocap6/13`. Its *collection* is the
//!   public dataset (the first component: `hdm05`, `bandai-namco`, `cmu-mocap6`).
//! - **Folds** ([`folds`]): by performer across all of them. Every (source,
//!   performer) group (5 HDM05 actors, 5 Bandai dataset-1 session groups, 3
//!   dataset-2 performer groups, 2 mocap6 subjects: 15) is held out whole in
//!   exactly one of [`FOLDS`] folds. The seed shuffles the groups within each
//!   source and picks the first fold; the groups are then dealt round-robin,
//!   source after source (HDM05, dataset-1, dataset-2, mocap6), the count
//!   running on, so each source's performers spread over different folds and
//!   every fold holds 3 groups.
//! - **Library**: per fold the default method is trained on the training
//!   performers' labelled motions; the held-out performers' motions (at least
//!   [`EvalParams::min_frames`] frames) are the ranked rows, imported either
//!   *without* labels (`names: None`, the subspace scores alone rank) or with
//!   their true names (the name tiers of [`crate::rank::names`]).
//! - **Queries**: every single word and every unordered word pair (both words in
//!   one name) that occurs in at least [`EvalParams::pair_count`] distinct
//!   training names of the fold (2 by default; a distinct name is a distinct set
//!   of normalised words), pure digits left out. Names are normalised as the
//!   model does ([`tokenize_with`] over the fold's vocabulary, [`distinct_words`]).
//!   A query's text is its words in alphabetical order.
//! - **Relevant**: the held-out motions whose true normalised name holds every
//!   query word (a word, not a substring: `bow` is not in `elbowToKnee`). A query
//!   with no relevant held-out motion is not asked.
//! - **Reported**: mean AP (queries, then folds), the other metrics, each
//!   query's AP (over the folds it was asked in), the [`WORST`] worst queries,
//!   and how many queries span at least two collections (their training names
//!   come from two or more public datasets). Two rows: `held_out: unlabelled`
//!   and `held_out: labelled`. Whole body, the shipped default method only.
//! - **Quick** (`--quick`, any method set but [`MethodSet::All`]): the first
//!   [`QUICK_FOLDS`] folds only.
//!
//! Held-out figures are reported over seeds 1-5; nothing is tuned on them.

use super::EvalError;
use super::clips::EvalSet;
use super::evaluate::MethodSet;
use super::methods::{self, MethodSpec};
use super::metrics::evaluate;
use super::protocols::{Fold, Protocol, pick};
use super::report::Report;
use super::run::{
    EvalParams, FeatureCache, FoldMetrics, FoldRows, QueryAp, ResultRow, Trained, aggregate,
    clip_input, clip_rows, rank_params,
};
use crate::features::Part;
use crate::ingest::{IngestError, datasets::Dataset};
use crate::rank::names::holds_all;
use crate::rank::{self, RankInput, RowNames, TrainingSet};
use crate::synth::rng::Rng;
use crate::words::{Synonyms, Vocabulary, distinct_words, tokenize_with};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Folds of the full protocol.
pub const FOLDS: usize = 5;
/// Folds run by `--quick` (the first of the [`FOLDS`]).
pub const QUICK_FOLDS: usize = 2;
/// Worst queries listed per row.
pub const WORST: usize = 5;
/// Tag of the folds' random stream (`"mixed"` in ASCII).
const MIXED_TAG: u64 = u64::from_be_bytes(*b"\0\0\0mixed");

/// The sources, in load and dealing order: (collection, source key, sub-folder
/// path from the data folder, adapter).
const SOURCES: [(&str, &str, &[&str], Dataset); 4] = [
    ("hdm05", "hdm05", &["hdm05", "amc"], Dataset::Hdm05),
    (
        "bandai-namco",
        "bandai-namco/dataset-1",
        &["bandai-namco", "dataset-1"],
        Dataset::Bandai,
    ),
    (
        "bandai-namco",
        "bandai-namco/dataset-2",
        &["bandai-namco", "dataset-2"],
        Dataset::Bandai,
    ),
    (
        "cmu-mocap6",
        "cmu-mocap6",
        &["cmu-mocap6", "amc"],
        Dataset::Mocap6,
    ),
];

/// The mixed set's performer of a take of `source` (see the module docs).
pub fn performer_key(source: &str, performer: &str) -> String {
    format!("{source}/{performer}")
}

/// The collection (public dataset) of a mixed performer key.
pub fn collection_of(performer: &str) -> &str {
    performer.split('/').next().unwrap_or(performer)
}

/// The source (dealing stratum) of a mixed performer key: all but its last component.
fn source_of(performer: &str) -> &str {
    performer
        .rsplit_once('/')
        .map(|(s, _)| s)
        .unwrap_or(performer)
}

/// Loads the three datasets from a folder holding `hdm05/`, `bandai-namco/`
/// and `cmu-mocap6/` (like `shared/data`) into one set.
pub fn load(data: &Path) -> Result<EvalSet, IngestError> {
    let mut out = EvalSet::default();
    for (_, source, path, dataset) in SOURCES {
        let top = data.join(path[0]);
        if !top.is_dir() {
            return Err(IngestError::Adapter {
                file: top.display().to_string(),
                message: "the mixed protocol needs hdm05/, bandai-namco/ and cmu-mocap6/ \
                          in its data folder (like shared/data)"
                    .into(),
            });
        }
        let dir = path[1..].iter().fold(top, |d, s| pick(&d, s));
        let set = EvalSet::load(&[dir], Some(dataset))?;
        let offset = out.takes.len();
        out.takes.extend(set.takes.into_iter().map(|mut t| {
            t.performer = performer_key(source, &t.performer);
            t
        }));
        out.clips.extend(set.clips.into_iter().map(|mut c| {
            c.take += offset;
            c
        }));
    }
    Ok(out)
}

/// The folds by performer across every source (the dealing rule of the module
/// docs): `k` folds, `seed` shuffling the groups within each source and
/// choosing the first fold.
pub fn folds(set: &EvalSet, k: usize, seed: u64) -> Vec<Fold> {
    let of_clip: Vec<&str> = set.clips.iter().map(|c| set.performer(c)).collect();
    deal(&of_clip, k, seed)
}

/// [`folds`] over the clips' performer keys.
fn deal(of_clip: &[&str], k: usize, seed: u64) -> Vec<Fold> {
    let k = k.max(1);
    // Groups per source, in the sources' order, then any other source by name.
    let mut by_source: BTreeMap<(usize, &str), BTreeSet<&str>> = BTreeMap::new();
    for &p in of_clip {
        let src = source_of(p);
        let order = SOURCES
            .iter()
            .position(|s| s.1 == src)
            .unwrap_or(SOURCES.len());
        by_source.entry((order, src)).or_default().insert(p);
    }
    let mut rng = Rng::derive(seed, &[MIXED_TAG]);
    let mut next = rng.index(k);
    let mut fold_of: BTreeMap<&str, usize> = BTreeMap::new();
    for groups in by_source.into_values() {
        let mut g: Vec<&str> = groups.into_iter().collect();
        for i in (1..g.len()).rev() {
            let j = rng.index(i + 1);
            g.swap(i, j);
        }
        for p in g {
            fold_of.insert(p, next);
            next = (next + 1) % k;
        }
    }
    (0..k)
        .filter_map(|f| {
            let held: Vec<&str> = fold_of.iter().filter(|e| *e.1 == f).map(|e| *e.0).collect();
            Fold::held_out(held.join("+"), of_clip.len(), |i| {
                fold_of.get(of_clip[i]) == Some(&f)
            })
        })
        .collect()
}

/// A fold's queries: sorted query words -> the collections of the training
/// names that hold them.
pub fn queries(
    train_names: &[(&str, &str)],
    vocab: &Vocabulary,
    min_names: usize,
) -> BTreeMap<Vec<String>, BTreeSet<String>> {
    // Query words -> (distinct names holding them, their collections).
    type Seen = (BTreeSet<Vec<String>>, BTreeSet<String>);
    let mut seen: BTreeMap<Vec<String>, Seen> = BTreeMap::new();
    let mut done: BTreeSet<(&str, &str)> = BTreeSet::new();
    for &(name, collection) in train_names {
        if !done.insert((name, collection)) {
            continue;
        }
        let all = distinct_words(&tokenize_with(name, Some(vocab)));
        let words: Vec<&String> = all
            .iter()
            .filter(|w| !w.chars().all(|c| c.is_numeric()))
            .collect();
        let mut keys: Vec<Vec<String>> = words.iter().map(|w| vec![(*w).clone()]).collect();
        for i in 0..words.len() {
            for j in i + 1..words.len() {
                keys.push(vec![words[i].clone(), words[j].clone()]);
            }
        }
        for key in keys {
            let e = seen.entry(key).or_default();
            e.0.insert(all.clone());
            e.1.insert(collection.to_string());
        }
    }
    seen.into_iter()
        .filter(|(_, (names, _))| names.len() >= min_names.max(1))
        .map(|(k, (_, c))| (k, c))
        .collect()
}

/// Both rows of one method: held-out motions without their labels, then with them.
fn run_method(
    set: &EvalSet,
    folds: &[Fold],
    spec: &MethodSpec,
    params: &EvalParams,
    cache: &mut FeatureCache,
) -> Result<[ResultRow; 2], EvalError> {
    let part = Part::Whole;
    let rp = rank_params(spec, &params.rank).check()?;
    let min_names = params.pair_count(Protocol::Mixed);
    let (all, dim) = cache.get(set, part, spec);
    let mut per_fold: [Vec<FoldMetrics>; 2] = [Vec::new(), Vec::new()];
    let mut spanning = [0usize; 2];
    let collection = |i: usize| collection_of(set.performer(&set.clips[i]));
    for fold in folds {
        let fr = FoldRows::of(set, fold, all, dim, params.min_frames);
        let (names, train, test_idx, test) = (fr.names, fr.train, fr.test_idx, fr.test);
        let mut fms = [FoldMetrics::default(), FoldMetrics::default()];
        if test_idx.is_empty() {
            for (p, fm) in per_fold.iter_mut().zip(fms) {
                p.push(fm);
            }
            continue;
        }
        let trained = Trained::train(&spec.algo, &names, &train, dim)?;
        let learned;
        let vocab = match &trained {
            Trained::Clafic(m) => m.vocabulary(),
            Trained::Baseline(_) => {
                learned = Vocabulary::learn(names.iter().copied());
                &learned
            }
        };
        let labelled: Vec<(&str, &str)> = fold
            .train
            .iter()
            .map(|&i| (set.clips[i].name.as_str(), collection(i)))
            .collect();
        let asked = queries(&labelled, vocab, min_names);
        let held: Vec<Vec<String>> = test_idx
            .iter()
            .map(|&i| distinct_words(&tokenize_with(&set.clips[i].name, Some(vocab))))
            .collect();
        let dict = trained.index(&test, dim)?;
        let Some(scorer) = trained.scorer(part, dict.as_ref(), &test, dim) else {
            for (p, fm) in per_fold.iter_mut().zip(fms) {
                p.push(fm);
            }
            continue;
        };
        let rows = clip_rows(set, &test_idx);
        let row_names = RowNames::new(
            &rows,
            test_idx.iter().map(|&i| Some(set.clips[i].name.as_str())),
            vocab,
        );
        let training = TrainingSet::default();
        let synonyms = Synonyms::default();
        let unlabelled = clip_input(&rows, scorer, &training, &synonyms);
        let labelled = RankInput {
            names: Some(&row_names),
            ..unlabelled.clone()
        };
        for (words, collections) in &asked {
            let relevant: Vec<bool> = held.iter().map(|n| holds_all(n, words)).collect();
            let n_rel = relevant.iter().filter(|&&r| r).count();
            if n_rel == 0 {
                continue;
            }
            let text = words.join(" ");
            for (k, input) in [&unlabelled, &labelled].into_iter().enumerate() {
                let flags: Vec<bool> = rank::rank(&text, input, &rp, test_idx.len())?
                    .hits
                    .iter()
                    .map(|h| relevant[h.row as usize])
                    .collect();
                if let Some(m) = evaluate(&flags, n_rel) {
                    fms[k].queries.push(m);
                    fms[k].relevant.push(n_rel);
                    fms[k].names.push(text.clone());
                    spanning[k] += usize::from(collections.len() >= 2);
                }
            }
        }
        for (p, fm) in per_fold.iter_mut().zip(fms) {
            p.push(fm);
        }
    }
    let row = |k: usize, held_out: &str| {
        let mut r = aggregate(spec, part, &per_fold[k]);
        r.label = format!("{}, held-out {held_out}", spec.label);
        if let serde_json::Value::Object(o) = &mut r.options {
            o.insert("held_out".into(), held_out.into());
        } else {
            r.options = serde_json::json!({ "held_out": held_out });
        }
        r.worst = worst(&r.per_query_ap, WORST);
        r.cross_collection_queries = Some(spanning[k]);
        r
    };
    Ok([row(0, "unlabelled"), row(1, "labelled")])
}

/// The `n` lowest per-query APs, lowest first (ties: by query text).
pub fn worst(per_query_ap: &BTreeMap<String, f64>, n: usize) -> Vec<QueryAp> {
    let mut v: Vec<QueryAp> = per_query_ap
        .iter()
        .map(|(q, &ap)| QueryAp {
            query: q.clone(),
            ap,
        })
        .collect();
    v.sort_by(|a, b| a.ap.total_cmp(&b.ap).then_with(|| a.query.cmp(&b.query)));
    v.truncate(n);
    v
}

/// Runs the protocol over `data` (a folder holding the three datasets).
pub fn run(data: &Path, params: &EvalParams) -> Result<Report, EvalError> {
    if !params.parts.contains(&Part::Whole) {
        return Err(EvalError::Unsupported {
            protocol: Protocol::Mixed.name(),
            message: "the mixed protocol evaluates the whole body only (--part whole)",
        });
    }
    let set = load(data).map_err(|source| EvalError::Load {
        protocol: Protocol::Mixed.name(),
        source: Box::new(source),
    })?;
    let mut folds = folds(&set, FOLDS, params.seed);
    if params.methods != MethodSet::All {
        folds.truncate(QUICK_FOLDS);
    }
    let spec = methods::default_method();
    let mut cache = FeatureCache::default();
    let results = run_method(&set, &folds, &spec, params, &mut cache)?.to_vec();
    Ok(Report {
        dataset: Protocol::Mixed.name().into(),
        folds: folds.len(),
        results,
        seconds: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_hold_each_performer_once_and_spread_each_source() {
        let p = [
            "hdm05/bd",
            "hdm05/bk",
            "hdm05/dg",
            "hdm05/mm",
            "hdm05/tr",
            "bandai-namco/dataset-2/d2-g1",
            "bandai-namco/dataset-2/d2-g2",
            "bandai-namco/dataset-2/d2-g3",
            "cmu-mocap6/13",
            "cmu-mocap6/14",
        ];
        for seed in 1..=5 {
            let f = deal(&p, FOLDS, seed);
            assert_eq!(f.len(), FOLDS);
            let mut held: Vec<usize> = f.iter().flat_map(|f| f.test.clone()).collect();
            held.sort();
            assert_eq!(held, (0..p.len()).collect::<Vec<_>>());
            for fold in &f {
                assert_eq!(fold.test.len(), 2, "{}", fold.name);
                assert_eq!(fold.train.len() + fold.test.len(), p.len());
                let srcs: BTreeSet<&str> = fold.test.iter().map(|&i| source_of(p[i])).collect();
                assert_eq!(srcs.len(), fold.test.len(), "one group per source");
            }
        }
        assert_ne!(deal(&p, FOLDS, 1), deal(&p, FOLDS, 2));
        assert_eq!(deal(&p, FOLDS, 3), deal(&p, FOLDS, 3));
    }

    #[test]
    fn queries_need_two_distinct_names_and_skip_digits() {
        let names = [
            ("kickLFront1Reps", "hdm05"),
            ("kickLFront1Reps", "hdm05"),
            ("kick normal", "bandai-namco"),
            ("walk normal", "bandai-namco"),
            ("walk-turn-left normal", "bandai-namco"),
            ("elbowToKnee1Reps", "hdm05"),
        ];
        let vocab = Vocabulary::learn(names.iter().map(|n| n.0));
        let q = queries(&names, &vocab, 2);
        let key = |w: &[&str]| w.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(q[&key(&["kick"])].len(), 2, "kick spans both collections");
        assert!(q.contains_key(&key(&["normal", "walk"])));
        assert!(
            !q.contains_key(&key(&["left", "kick"])),
            "one distinct name only"
        );
        assert!(q.contains_key(&key(&["rep"])) || q.contains_key(&key(&["reps"])));
        assert!(!q.contains_key(&key(&["1"])), "pure digits are no query");
        assert!(!q.contains_key(&key(&["front"])), "one distinct name only");
        assert!(!q.contains_key(&key(&["bow"])));
    }

    #[test]
    fn worst_lists_the_lowest_first() {
        let m: BTreeMap<String, f64> = [("a", 0.5), ("b", 0.1), ("c", 0.9), ("d", 0.1)]
            .into_iter()
            .map(|(q, ap)| (q.to_string(), ap))
            .collect();
        let w: Vec<String> = worst(&m, 3).into_iter().map(|q| q.query).collect();
        assert_eq!(w, ["b", "d", "a"]);
    }
}
