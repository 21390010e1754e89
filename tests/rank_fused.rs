//! The candidates' ranking in one fused pass ([`rank::rank`]) equals the
//! plain ranking written row by row: every row scored into vectors (each part, the other
//! part's rows gathered through its row map), summed, the duration prior
//! subtracted, each source standardised, sorted, suppressed. Checked on seeded
//! random models with labelled motions and candidates, a second part whose
//! rows are partly consecutive, partly scattered and partly missing, under
//! every kind of row filter, with and without a precomputed row index.

mod common;

use buyofu::features::Part;
use buyofu::index::duration::DurationPrior;
use buyofu::index::{BlockBounds, Dictionary, Hit, Model};
use buyofu::rank::block_skip::{SAMPLE_ROWS, in_sample, moment_stride};
use buyofu::rank::{
    self, MotionSource, PartIndex, RankInput, RankParams, RowIndex, RowInfo, RowSet, Scorer,
    TrainingSet, ValidRankParams,
};
use buyofu::segment::suppress_overlaps;
use buyofu::words::{ClassMode, Synonyms};
use common::random_model::random_model_rows;
use std::ops::Range;

const MANUAL: usize = 200;

fn rows(n: usize) -> Vec<RowInfo> {
    (0..n)
        .map(|r| {
            if r < MANUAL {
                RowInfo {
                    source: MotionSource::Manual,
                    take: (r / 20) as i64,
                    start: 0,
                    end: 50,
                    seconds: 0.5 + (r % 7) as f64 * 0.3,
                }
            } else {
                let c = r - MANUAL;
                let start = (c % 100) * 4;
                RowInfo {
                    source: MotionSource::Auto,
                    take: 100 + (c / 100) as i64,
                    start,
                    end: start + 10 + c % 31,
                    seconds: 0.2 + (c % 17) as f64 * 0.15,
                }
            }
        })
        .collect()
}

/// The legs part's row of each ranked row: mostly a shifted run, a scattered
/// stretch, and some rows not indexed there at all (among the first 3,000
/// rows; past them one long run, as a real library's candidates are).
fn legs_map(n: usize, legs_rows: usize) -> Vec<u32> {
    (0..n)
        .map(|r| match r {
            r if r % 97 == 3 && r < 3000 => u32::MAX,
            1000..1500 => ((r * 7919) % legs_rows) as u32,
            r => (r + 100) as u32,
        })
        .collect()
}

fn training() -> TrainingSet {
    let mut t = TrainingSet::default();
    for (i, name) in [
        "walk left",
        "kick",
        "run punch",
        "walk left arm",
        "kick leg",
    ]
    .iter()
    .cycle()
    .take(40)
    .enumerate()
    {
        t.push(name, 0.4 + (i % 9) as f64 * 0.2);
    }
    t
}

struct Fixture {
    whole: (Model, Dictionary),
    legs: (Model, Dictionary),
    map: Vec<u32>,
    rows: Vec<RowInfo>,
    training: TrainingSet,
}

fn fixture(seed: u64, n: usize) -> Fixture {
    let (wm, wd, _) = random_model_rows(seed, true, ClassMode::Pairs, n);
    let (lm, ld, _) = random_model_rows(seed + 1, true, ClassMode::Pairs, n + 200);
    Fixture {
        map: legs_map(n, ld.rows()),
        whole: (wm, wd),
        legs: (lm, ld),
        rows: rows(n),
        training: training(),
    }
}

/// The reference ranking, row by row, that the one-pass ranking must equal:
/// scores into vectors, fused, each source standardised (sequential f64 sums),
/// sorted, suppressed over the whole list.
fn reference(
    f: &Fixture,
    query: &str,
    allowed: &[u32],
    params: &ValidRankParams,
    top: usize,
) -> Vec<Hit> {
    let syn = Synonyms::default();
    let w = rank::parse_query(&f.whole.0, query, params, &syn);
    let cw = w.clone().without_rivals();
    let cl = rank::parse_query(&f.legs.0, query, params, &syn).without_rivals();
    let prior = DurationPrior::fit(query, &f.training.name_refs(), &f.training.seconds);
    let (mut manual, mut auto): (Vec<Hit>, Vec<Hit>) = (Vec::new(), Vec::new());
    for &r in allowed {
        let ri = &f.rows[r as usize];
        if ri.source == MotionSource::Manual {
            let score = w.score_row(&f.whole.1, r as usize).unwrap();
            manual.push(Hit { row: r, score });
            continue;
        }
        let sw = cw.score_row(&f.whole.1, r as usize).unwrap();
        let sl = match f.map[r as usize] {
            u32::MAX => 0.0,
            m => cl.score_row(&f.legs.1, m as usize).unwrap(),
        };
        let mut t = 0.0f32;
        t += 1.0 * sw;
        t += 0.5 * sl;
        if let Some(p) = prior {
            t -= 0.4 * p.penalty(ri.seconds) as f32;
        }
        auto.push(Hit { row: r, score: t });
    }
    if auto.is_empty() {
        manual.sort_by(order);
        manual.truncate(top);
        return manual;
    }
    if !manual.is_empty() {
        // The candidates' moments come from their sample (every row up to
        // 2 x MOMENT_SAMPLE), the labelled motions' from all of them.
        let stride = moment_stride(auto.len());
        let mut sample: Vec<Hit> = auto
            .iter()
            .filter(|h| in_sample(h.row as usize, stride))
            .copied()
            .collect();
        if sample.len() * 4 < auto.len() / stride {
            sample = auto.clone();
        }
        for (list, of) in [(&mut manual, None), (&mut auto, Some(&sample))] {
            let from: &[Hit] = of.map_or(&list[..], |s| &s[..]);
            let n = from.len() as f64;
            let sum: f64 = from.iter().map(|h| h.score as f64).sum();
            let sq: f64 = from.iter().map(|h| (h.score as f64).powi(2)).sum();
            let mean = sum / n;
            let sd = (sq / n - mean * mean).max(0.0).sqrt().max(1e-6);
            for h in list.iter_mut() {
                h.score = ((h.score as f64 - mean) / sd) as f32;
            }
        }
    }
    let mut all: Vec<Hit> = manual.into_iter().chain(auto).collect();
    all.sort_by(order);
    let spans: Vec<(i64, usize, usize)> = all
        .iter()
        .map(|h| {
            let r = &f.rows[h.row as usize];
            match r.source {
                MotionSource::Auto => (r.take, r.start, r.end),
                MotionSource::Manual => (i64::MIN + h.row as i64, 0, 0),
            }
        })
        .collect();
    suppress_overlaps(&spans, params.suppress.unwrap(), top)
        .into_iter()
        .map(|i| all[i])
        .collect()
}

/// The ranking's input over the fixture's rows (`bounds`: both parts' block
/// bounds, or none).
fn input<'a>(
    f: &'a Fixture,
    allowed: RowSet<'a>,
    index: Option<&'a RowIndex>,
    map: &'a [u32],
    runs: Option<&'a [u32]>,
    synonyms: &'a Synonyms,
    bounds: Option<&'a (BlockBounds, BlockBounds)>,
) -> RankInput<'a> {
    RankInput {
        rows: &f.rows,
        allowed,
        index,
        scorer: scorer(f, map, runs, bounds),
        training: &f.training,
        synonyms,
        names: None,
    }
}

/// Whole (the ranked rows) and legs (through `map`).
fn scorer<'a>(
    f: &'a Fixture,
    map: &'a [u32],
    runs: Option<&'a [u32]>,
    bounds: Option<&'a (BlockBounds, BlockBounds)>,
) -> Scorer<'a> {
    Scorer::Clafic(vec![
        PartIndex {
            part: Part::Whole,
            model: &f.whole.0,
            dict: &f.whole.1,
            rows: None,
            runs: None,
            bounds: bounds.map(|b| &b.0),
        },
        PartIndex {
            part: Part::Legs,
            model: &f.legs.0,
            dict: &f.legs.1,
            rows: Some(map),
            runs,
            bounds: bounds.map(|b| &b.1),
        },
    ])
}

fn order(a: &Hit, b: &Hit) -> std::cmp::Ordering {
    b.score.total_cmp(&a.score).then(a.row.cmp(&b.row))
}

fn ranges_of(rows: &[u32]) -> Vec<Range<u32>> {
    let mut out: Vec<Range<u32>> = Vec::new();
    for &r in rows {
        match out.last_mut() {
            Some(l) if l.end == r => l.end = r + 1,
            _ => out.push(r..r + 1),
        }
    }
    out
}

#[test]
fn fused_pass_equals_the_row_by_row_reference() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let mut compared = 0;
    // The last is more rows than one chunk of the parallel pass holds.
    for (seed, n) in [(11u64, 3000usize), (12, 3000), (13, 150_000)] {
        let f = fixture(seed, n);
        let index = RowIndex::new(&f.rows);
        let runs = rank::consecutive_runs(&f.map);
        let every: Vec<u32> = (0..n as u32).collect();
        let auto_only: Vec<u32> = (MANUAL as u32..n as u32).collect();
        let mixed: Vec<u32> = (0..n as u32)
            .filter(|r| r % 5 != 1 && !(700..900).contains(r))
            .collect();
        let manual_only: Vec<u32> = (0..MANUAL as u32).step_by(3).collect();
        for (name, list) in [
            ("every row", &every),
            ("candidates", &auto_only),
            ("mixed", &mixed),
            ("labelled", &manual_only),
        ] {
            let ranges = ranges_of(list);
            for q in ["walk left arm", "kick", "run punch leg"] {
                for top in [1usize, 10, 40] {
                    let want = reference(&f, q, list, &params, top);
                    let mut got_all: Vec<Vec<Hit>> = Vec::new();
                    for ix in [None, Some(&index)] {
                        for allowed in [RowSet::Rows(list), RowSet::Ranges(&ranges)] {
                            let allowed = if list.len() == n {
                                RowSet::All
                            } else {
                                allowed
                            };
                            // The map's runs known or not: the same bits.
                            for r in [None, Some(&runs[..])] {
                                let input = input(&f, allowed, ix, &f.map, r, &syn, None);
                                got_all.push(rank::rank(q, &input, &params, top).unwrap().hits);
                            }
                        }
                    }
                    let bits = |v: &[Hit]| {
                        v.iter()
                            .map(|h| (h.row, h.score.to_bits()))
                            .collect::<Vec<_>>()
                    };
                    for g in &got_all[1..] {
                        assert_eq!(bits(g), bits(&got_all[0]), "{name} {q} top {top}");
                    }
                    let got = &got_all[0];
                    let rows = |v: &[Hit]| v.iter().map(|h| h.row).collect::<Vec<_>>();
                    assert_eq!(rows(got), rows(&want), "{name} {q} top {top}");
                    let per_source = list.iter().any(|&r| (r as usize) < MANUAL)
                        && list.iter().any(|&r| r as usize >= MANUAL);
                    for (g, w) in got.iter().zip(&want) {
                        if per_source {
                            // Standardised: the moments are summed in another order.
                            assert!(
                                (g.score - w.score).abs() <= 1e-5 * w.score.abs().max(1.0),
                                "{name} {q}: {} vs {}",
                                g.score,
                                w.score
                            );
                        } else {
                            assert_eq!(g.score.to_bits(), w.score.to_bits(), "{name} {q}");
                        }
                    }
                    assert_eq!(got.len(), want.len());
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 3 * 4 * 3 * 3);
}

/// A row filter that is not ascending, a range past the end and a row map
/// pointing past its dictionary are errors, not panics.
#[test]
fn bad_filters_and_row_maps_are_errors() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let f = fixture(21, 3000);
    let mut bad_map = f.map.clone();
    bad_map[2500] = (f.legs.1.rows() + 5) as u32;
    let backwards = [5u32, 3];
    let past = [0..10u32, 3000..3001];
    let overlapping = [0..10u32, 5..12];
    for allowed in [
        RowSet::Rows(&backwards),
        RowSet::Ranges(&past),
        RowSet::Ranges(&overlapping),
    ] {
        let input = input(&f, allowed, None, &f.map, None, &syn, None);
        assert!(
            rank::rank("kick", &input, &params, 5).is_err(),
            "{allowed:?}"
        );
    }
    let input = input(&f, RowSet::All, None, &bad_map, None, &syn, None);
    assert!(rank::rank("kick", &input, &params, 5).is_err());
}

/// With both parts' block bounds the candidates' pass turns whole blocks away
/// unscored, and the ranking is the same bits: candidates alone (no moments
/// needed, so blocks are skipped), candidates with holes, labelled motions
/// with candidates (standardised per source: every row is scored up to
/// 32,768 candidates, above that the moments come from a sample and rows
/// outside it may be skipped) and every row of 150,000.
#[test]
fn block_bounds_skip_rows_and_keep_the_ranking() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let (mut skipping, mut compared) = (0, 0);
    for (seed, n) in [(31u64, 3000usize), (32, 150_000), (33, 150_000)] {
        let f = fixture(seed, n);
        let bounds = (
            BlockBounds::build(&f.whole.0, &f.whole.1),
            BlockBounds::build(&f.legs.0, &f.legs.1),
        );
        let index = RowIndex::new(&f.rows);
        let runs = rank::consecutive_runs(&f.map);
        let auto_only: Vec<u32> = (MANUAL as u32..n as u32).collect();
        let holes: Vec<u32> = (MANUAL as u32..n as u32)
            .filter(|r| r % 1000 < 700)
            .collect();
        let mixed: Vec<u32> = (0..n as u32).filter(|r| r % 5 != 1).collect();
        let every: Vec<u32> = (0..n as u32).collect();
        for (name, list) in [
            ("candidates", &auto_only),
            ("holes", &holes),
            ("mixed", &mixed),
            ("every row", &every),
        ] {
            let ranges = ranges_of(list);
            for q in ["walk left arm", "kick", "run punch leg", "walk left"] {
                for top in [1usize, 10, 40] {
                    let plain = input(
                        &f,
                        RowSet::Ranges(&ranges),
                        Some(&index),
                        &f.map,
                        Some(&runs),
                        &syn,
                        None,
                    );
                    let want = rank::rank(q, &plain, &params, top).unwrap();
                    let b = input(
                        &f,
                        RowSet::Ranges(&ranges),
                        Some(&index),
                        &f.map,
                        Some(&runs),
                        &syn,
                        Some(&bounds),
                    );
                    let got = rank::rank(q, &b, &params, top).unwrap();
                    let bits = |v: &[Hit]| {
                        v.iter()
                            .map(|h| (h.row, h.score.to_bits()))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&got.hits), bits(&want.hits), "{name} {q} top {top}");
                    assert!(got.scored <= want.scored, "{name} {q}");
                    let n_auto = list.iter().filter(|&&r| r as usize >= MANUAL).count();
                    if (name == "mixed" || name == "every row") && moment_stride(n_auto) == 1 {
                        // Standardised per source over every candidate's score.
                        assert_eq!(
                            got.scored, want.scored,
                            "{name} {q}: moments need every row"
                        );
                    } else if got.scored < want.scored {
                        skipping += 1;
                    }
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 3 * 4 * 4 * 3);
    // The bounds must actually turn blocks away somewhere.
    println!("{skipping} of {compared} rankings skipped blocks");
    assert!(skipping >= 8, "only {skipping} rankings skipped a block");
}

/// A filter of candidates that misses every group of the moments' sample
/// (from 32,768 candidates the sample is every `stride`-th group of
/// `SAMPLE_ROWS` rows):
/// the standardisation falls back to every row's moments, as the reference
/// computes them, instead of standardising by an empty sample.
#[test]
fn a_filter_that_misses_the_moments_sample_falls_back_to_every_row() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let n = 280_000;
    let f = fixture(41, n);
    let index = RowIndex::new(&f.rows);
    let runs = rank::consecutive_runs(&f.map);
    // Labelled motions, and the candidates of odd sample groups only.
    let list: Vec<u32> = (0..n as u32)
        .filter(|&r| (r as usize) < MANUAL || (r as usize / SAMPLE_ROWS) % 2 == 1)
        .collect();
    let n_auto = list.iter().filter(|&&r| r as usize >= MANUAL).count();
    let stride = moment_stride(n_auto);
    // An even stride samples even groups only.
    assert!(
        stride > 1 && stride.is_multiple_of(2),
        "{n_auto} candidates, stride {stride}"
    );
    assert!(
        list.iter()
            .all(|&r| (r as usize) < MANUAL || !in_sample(r as usize, stride))
    );
    let bounds = (
        BlockBounds::build(&f.whole.0, &f.whole.1),
        BlockBounds::build(&f.legs.0, &f.legs.1),
    );
    let ranges = ranges_of(&list);
    for q in ["walk left arm", "kick"] {
        let want = reference(&f, q, &list, &params, 10);
        for b in [None, Some(&bounds)] {
            let input = input(
                &f,
                RowSet::Ranges(&ranges),
                Some(&index),
                &f.map,
                Some(&runs),
                &syn,
                b,
            );
            let got = rank::rank(q, &input, &params, 10).unwrap().hits;
            let rows = |v: &[Hit]| v.iter().map(|h| h.row).collect::<Vec<_>>();
            assert_eq!(rows(&got), rows(&want), "{q}");
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g.score - w.score).abs() <= 1e-5 * w.score.abs().max(1.0),
                    "{q}: {} vs {}",
                    g.score,
                    w.score
                );
            }
        }
    }
}
