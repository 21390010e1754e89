//! Name tiers ([`buyofu::rank::names`]) against brute force: with the rows'
//! names, the ranking is the concatenation of the score-only rankings of each
//! tier's rows (named with every query word and most specific; named with
//! every word; unnamed rows and candidates outside labelled motions; other
//! names), a candidate folded into the labelled motion it lies within never
//! listed on its own. Seeded random models, labelled motions with names of
//! several lengths and without, candidates inside and outside them.

mod common;

use buyofu::features::Part;
use buyofu::index::Hit;
use buyofu::rank::{
    self, MotionSource, PartIndex, RankInput, RankParams, RowInfo, RowNames, RowSet, Scorer, Tier,
    TrainingSet,
};
use buyofu::words::{ClassMode, Synonyms, distinct_words, tokenize_with};
use common::random_model::random_model_rows;

const MANUAL: usize = 240;

const NAMES: [Option<&str>; 7] = [
    Some("walk left"),
    Some("kick"),
    Some("run punch"),
    Some("walk left arm"),
    Some("Kick_Leg"),
    None,
    Some("walk"),
];

fn rows(n: usize) -> Vec<RowInfo> {
    (0..n)
        .map(|r| {
            if r < MANUAL {
                // Twelve labelled motions a take, 60 frames each.
                let k = r % 12;
                RowInfo {
                    source: MotionSource::Manual,
                    take: (r / 12) as i64,
                    start: k * 60,
                    end: k * 60 + 59,
                    seconds: 2.0,
                }
            } else {
                let c = r - MANUAL;
                let start = (c % 90) * 9;
                RowInfo {
                    source: MotionSource::Auto,
                    // Takes 0..20 hold labelled motions too; 100.. do not.
                    take: if c.is_multiple_of(3) {
                        100 + (c / 90) as i64
                    } else {
                        ((c / 90) % 20) as i64
                    },
                    start,
                    end: start + 20 + c % 47,
                    seconds: 0.5 + (c % 13) as f64 * 0.2,
                }
            }
        })
        .collect()
}

fn name_of(r: usize) -> Option<&'static str> {
    if r < MANUAL {
        NAMES[r % NAMES.len()]
    } else {
        None
    }
}

/// The named labelled motion a candidate lies at least half within, written
/// out row by row.
fn container(rows: &[RowInfo], r: usize) -> Option<usize> {
    let c = &rows[r];
    if c.source != MotionSource::Auto {
        return None;
    }
    let len = c.end - c.start + 1;
    (0..MANUAL)
        .filter(|&m| name_of(m).is_some() && rows[m].take == c.take)
        .filter_map(|m| {
            let (lo, hi) = (rows[m].start.max(c.start), rows[m].end.min(c.end));
            (hi >= lo && 2 * (hi - lo + 1) >= len).then_some((hi - lo + 1, m))
        })
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
        .map(|b| b.1)
}

/// A seeded random model over `n` rows of [`rows`], with the rows' names.
struct Fixture {
    model: buyofu::index::Model,
    dict: buyofu::index::Dictionary,
    rows: Vec<RowInfo>,
    names: RowNames,
    synonyms: Synonyms,
    training: TrainingSet,
}

impl Fixture {
    fn new(seed: u64, n: usize) -> Fixture {
        let (model, dict, _) = random_model_rows(seed, true, ClassMode::Pairs, n);
        let rows = rows(n);
        let names = RowNames::new(&rows, (0..n).map(name_of), model.vocabulary());
        Fixture {
            model,
            dict,
            rows,
            names,
            synonyms: Synonyms::default(),
            training: TrainingSet::default(),
        }
    }

    /// The ranking's input over `allowed`, with the rows' names or without.
    fn input<'a>(&'a self, allowed: RowSet<'a>, with_names: bool) -> RankInput<'a> {
        RankInput {
            rows: &self.rows,
            allowed,
            index: None,
            scorer: Scorer::Clafic(vec![PartIndex {
                part: Part::Whole,
                model: &self.model,
                dict: &self.dict,
                rows: None,
                runs: None,
                bounds: None,
            }]),
            training: &self.training,
            synonyms: &self.synonyms,
            names: with_names.then_some(&self.names),
        }
    }
}

#[test]
fn name_tiers_are_the_score_rankings_of_each_tier_concatenated() {
    let params = RankParams::default().check().unwrap();
    let mut compared = 0;
    for (seed, n) in [(31u64, 2000usize), (32, 6000)] {
        let f = Fixture::new(seed, n);
        let (model, rows) = (&f.model, &f.rows);
        let words = |r: usize| {
            name_of(r).map(|t| distinct_words(&tokenize_with(t, Some(model.vocabulary()))))
        };
        let input = |query: &str, allowed: RowSet<'_>, with_names: bool| -> Vec<Hit> {
            rank::rank(query, &f.input(allowed, with_names), &params, TOP)
                .unwrap()
                .hits
        };
        for query in ["walk", "walk left", "kick", "punch run", "leg"] {
            let mut q: Vec<String> =
                distinct_words(&tokenize_with(query, Some(model.vocabulary())));
            q.sort();
            let holds = |r: usize| words(r).is_some_and(|w| q.iter().all(|x| w.contains(x)));
            // The most specific holders: no other holder's words a strict subset.
            let holder_names: Vec<Vec<String>> = (0..MANUAL)
                .filter(|&r| holds(r))
                .filter_map(words)
                .collect();
            let specific = |r: usize| {
                let w = words(r).unwrap();
                !holder_names
                    .iter()
                    .any(|h| h.len() < w.len() && h.iter().all(|x| w.contains(x)))
            };
            let tier_rows: Vec<Vec<u32>> = Tier::ALL
                .iter()
                .map(|t| {
                    (0..n)
                        .filter(|&r| match t {
                            Tier::Specific => r < MANUAL && holds(r) && specific(r),
                            Tier::Holds => r < MANUAL && holds(r) && !specific(r),
                            Tier::Unnamed => {
                                if r < MANUAL {
                                    name_of(r).is_none()
                                } else {
                                    container(rows, r).is_none()
                                }
                            }
                            Tier::Other => r < MANUAL && name_of(r).is_some() && !holds(r),
                        })
                        .map(|r| r as u32)
                        .collect()
                })
                .collect();
            let mut want: Vec<Hit> = Vec::new();
            for t in &tier_rows {
                if want.len() >= TOP || t.is_empty() {
                    continue;
                }
                let got = input(query, RowSet::Rows(t), false);
                want.extend(got.into_iter().take(TOP - want.len()));
            }
            let got = input(query, RowSet::All, true);
            assert_eq!(got, want, "seed {seed}, query `{query}`");
            assert!(
                got.iter()
                    .all(|h| h.row < MANUAL as u32 || container(rows, h.row as usize).is_none()),
                "a folded candidate was listed on its own"
            );
            compared += got.len();
        }
    }
    assert!(compared > 300, "{compared}");
}

/// Candidates that fold into a labelled motion still rank when only the
/// candidates are asked for (their motions cannot be returned).
#[test]
fn candidates_alone_rank_as_without_names() {
    let params = RankParams::default().check().unwrap();
    let n = 3000;
    let f = Fixture::new(41, n);
    let auto: Vec<u32> = (MANUAL as u32..n as u32).collect();
    let run = |with: bool| {
        let ri = f.input(RowSet::Rows(&auto), with);
        rank::rank("walk left", &ri, &params, 50).unwrap().hits
    };
    let with = run(true);
    assert_eq!(with.len(), 50);
    assert_eq!(with, run(false));
}

/// A query none of whose words is known returns no hits, with or without
/// names (`search jump` on a library without jumps listed every candidate
/// at score 0.00).
#[test]
fn unknown_words_only_return_no_hits() {
    let params = RankParams::default().check().unwrap();
    let f = Fixture::new(43, 1500);
    for with in [false, true] {
        let ri = f.input(RowSet::All, with);
        let r = rank::rank("somersault", &ri, &params, 10).unwrap();
        assert!(r.hits.is_empty(), "with names {with}: {:?}", r.hits);
        assert!(
            !rank::rank("kick", &ri, &params, 10)
                .unwrap()
                .hits
                .is_empty()
        );
    }
}

const TOP: usize = 40;
