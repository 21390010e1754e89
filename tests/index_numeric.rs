//! Hand-computed and property checks of the numeric core.

use buyofu::index::query::search;
use buyofu::index::{
    Config, Dictionary, IndexError, Model, QueryOptions, RowFilter, Weight, Weighting,
};
use buyofu::subspace::{ClaficParams, DimRule, Route, Scaling};
use buyofu::words::{ClassKey, ClassMode};

mod common;
use common::random_model::{Rng, random_model};

fn tiny(config: &Config) -> (Model, Dictionary) {
    // a+b: (1,0,0), (0,2,0); a+c: (0,0,3). Query row 3: (1,1,1).
    let names = ["a b", "a b", "a c"];
    let x = [1.0f32, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0];
    let model = Model::train(config, &names, &x, 3).unwrap();
    let probe = [
        1.0f32, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0, 1.0, 1.0, 1.0,
    ];
    let dict = Dictionary::compute(&model, &probe, 3).unwrap();
    (model, dict)
}

fn col(model: &Model, key: ClassKey) -> usize {
    model.class_index(&key).unwrap()
}

#[test]
fn eq9_and_eq11_by_hand_raw() {
    // Raw x, smallest d with a(d) >= 0.9: R_ab = diag(0.5, 2, 0), a(1) = 0.8 -> d = 2.
    let mut c = Config::paper();
    c.clafic = c.clafic.rule(DimRule::SmallestAbove);
    let (m, d) = tiny(&c);
    let ab = col(&m, ClassKey::Pair("a".into(), "b".into()));
    let ac = col(&m, ClassKey::Pair("a".into(), "c".into()));
    assert_eq!(m.classes()[ab].d, 2);
    assert!((d.column(ab)[3] - 2.0).abs() < 1e-6); // 1^2 + 1^2
    assert!((d.column(ac)[3] - 1.0).abs() < 1e-6);
    assert!((d.column(ab)[1] - 4.0).abs() < 1e-6); // (0,2,0): 2^2
    // eq 11: query "a b c" -> pairs a+b, a+c, (b+c unknown).
    let w = Weight::new(&m, "a b c", &QueryOptions::from_config(m.config()));
    assert_eq!(
        w.unknown_classes,
        vec![ClassKey::Pair("b".into(), "c".into())]
    );
    let want = 0.5 * (-(2.0f64 / 3.0).ln() * 2.0 + -(1.0f64 / 3.0).ln() * 1.0);
    let got = w.score_row(&d, 3).unwrap() as f64;
    assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    assert!((w.explain(&d, 3).unwrap().score - want).abs() < 1e-5);
    // Without weighting: mean of similarities.
    let w = Weight::new(
        &m,
        "a b c",
        &QueryOptions::from_config(m.config()).weighting(Weighting::None),
    );
    assert!((w.score_row(&d, 3).unwrap() - 1.5).abs() < 1e-5);
}

#[test]
fn eq9_by_hand_literal_rule_and_unit_length() {
    // The paper's rule keeps d = 1 here (a(1) = 0.8 <= 0.9 < a(2) = 1): only e2.
    let (m, d) = tiny(&Config::paper());
    let ab = col(&m, ClassKey::Pair("a".into(), "b".into()));
    assert_eq!(m.classes()[ab].d, 1);
    assert!((d.column(ab)[3] - 1.0).abs() < 1e-6);
    assert!(d.column(ab)[0].abs() < 1e-6);
    // Unit length: (1,1,1)/sqrt 3 -> S_ab = 2/3, S_ac = 1/3.
    let mut c = linear_v();
    c.zt_norm = false;
    let (m, d) = tiny(&c);
    let ab = col(&m, ClassKey::Pair("a".into(), "b".into()));
    let ac = col(&m, ClassKey::Pair("a".into(), "c".into()));
    assert!((d.column(ab)[3] - 2.0 / 3.0).abs() < 1e-6);
    assert!((d.column(ac)[3] - 1.0 / 3.0).abs() < 1e-6);
    assert!((d.column(ab)[1] - 1.0).abs() < 1e-6);
    // One-word query falls back to the single-word class.
    let w = Weight::new(&m, "c", &QueryOptions::from_config(m.config()));
    assert_eq!(w.classes.len(), 1);
    assert_eq!(w.classes[0].key, ClassKey::Word("c".into()));
    let hits = w.search(&d, 1, &RowFilter::All).unwrap();
    assert_eq!(hits[0].row, 2);
}

fn random_class(rng: &mut Rng, n: usize, dim: usize, rank: usize) -> Vec<f32> {
    let basis: Vec<Vec<f64>> = (0..rank)
        .map(|_| (0..dim).map(|_| rng.gauss()).collect())
        .collect();
    let mut x = Vec::with_capacity(n * dim);
    for _ in 0..n {
        let coef: Vec<f64> = (0..rank).map(|k| rng.gauss() * (rank - k) as f64).collect();
        for e in 0..dim {
            let v: f64 =
                coef.iter().zip(&basis).map(|(c, b)| c * b[e]).sum::<f64>() + 0.05 * rng.gauss();
            x.push(v as f32);
        }
    }
    x
}

#[test]
fn gram_route_equals_direct_route() {
    // Same subspace: projectors U U^T agree to 1e-5 (bases are stored in f32);
    // eigenvalues agree to 1e-9 relative. Seeded data, n = 25 < dim = 60.
    let mut rng = Rng(7);
    let (n, dim) = (25, 60);
    let x = random_class(&mut rng, n, dim, 6);
    let members: Vec<usize> = (0..n).collect();
    for (rule, scaling, kappa) in [
        (DimRule::SmallestAbove, Scaling::UnitLength, 0.95),
        (DimRule::LargestBelow, Scaling::Raw, 0.9),
        (DimRule::SmallestAbove, Scaling::Raw, 0.999),
    ] {
        let p = ClaficParams::new()
            .rule(rule)
            .scaling(scaling)
            .kappa(kappa)
            .check()
            .unwrap();
        let g = p
            .fit_class_route(&x, dim, &members, Route::Gram, 0)
            .unwrap();
        let d = p
            .fit_class_route(&x, dim, &members, Route::Direct, 0)
            .unwrap();
        assert_eq!(g.d(), d.d());
        assert!(g.d() >= 1);
        let top = d.eigenvalues[0];
        for (a, b) in g.eigenvalues.iter().zip(&d.eigenvalues).take(n) {
            if *b > 1e-8 * top {
                assert!((a - b).abs() <= 1e-9 * top, "{a} {b}");
            }
        }
        let (pg, pd) = (g.projector(), d.projector());
        let err = pg
            .iter()
            .zip(&pd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-5, "projector difference {err}");
    }
}

#[test]
fn clafic_classifies_synthetic_classes() {
    let mut rng = Rng(42);
    let (dim, classes, n_train, n_test) = (80, 6, 30, 20);
    let mut train = Vec::new();
    let mut test = Vec::new();
    let mut lists = Vec::new();
    let mut test_labels = Vec::new();
    for c in 0..classes {
        let x = random_class(&mut rng, n_train + n_test, dim, 4);
        lists.push((c * n_train..(c + 1) * n_train).collect::<Vec<_>>());
        train.extend_from_slice(&x[..n_train * dim]);
        test.extend_from_slice(&x[n_train * dim..]);
        test_labels.extend(std::iter::repeat_n(c, n_test));
    }
    let subs = ClaficParams::new().fit(&train, dim, &lists).unwrap();
    let mut correct = 0;
    for (x, &label) in test.chunks_exact(dim).zip(&test_labels) {
        let best = (0..classes)
            .max_by(|&a, &b| {
                let sa = subs[a].similarity(x, Scaling::UnitLength).unwrap();
                let sb = subs[b].similarity(x, Scaling::UnitLength).unwrap();
                sa.total_cmp(&sb)
            })
            .unwrap();
        correct += (best == label) as usize;
    }
    assert!(
        correct as f64 >= 0.95 * test_labels.len() as f64,
        "{correct}"
    );

    // Through the model: query "wC xC" ranks class C's held-out motions first.
    let names: Vec<String> = (0..classes)
        .flat_map(|c| std::iter::repeat_n(format!("w{c} -> x{c} common"), n_train))
        .collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    for zt in [false, true] {
        let mut cfg = Config::default_v();
        cfg.zt_norm = zt;
        let model = Model::train(&cfg, &refs, &train, dim).unwrap();
        let dict = Dictionary::compute(&model, &test, dim).unwrap();
        let r = search(
            &model,
            &dict,
            "w3 x3",
            &QueryOptions::from_config(&cfg),
            n_test,
            &RowFilter::All,
        )
        .unwrap();
        let in_class = r
            .hits
            .iter()
            .filter(|h| test_labels[h.row as usize] == 3)
            .count();
        assert!(in_class >= n_test - 1, "zt={zt}: {in_class}");
    }
}

/// Seeds, ZT-norm and class modes of the random models the scan tests use.
const MODELS: [(u64, bool, ClassMode); 5] = [
    (1, true, ClassMode::Pairs),
    (2, false, ClassMode::Pairs),
    (3, true, ClassMode::Words),
    (4, true, ClassMode::DirectedPairs),
    (5, false, ClassMode::DirectedPairs),
];

#[test]
fn scan_equals_brute_force_and_explain() {
    for (seed, zt, mode) in MODELS {
        let (model, dict, _) = random_model(seed, zt, mode);
        for q in [
            "walk left arm",
            "kick",
            "run -> punch leg right",
            "walk nosuchword",
        ] {
            let w = Weight::new(&model, q, &QueryOptions::from_config(model.config()));
            let hits = w.search(&dict, 10, &RowFilter::All).unwrap();
            if w.classes.is_empty() {
                // e.g. direction-aware pairs of an arrow-less query: nothing known.
                assert!(hits.is_empty() && !w.unknown_classes.is_empty());
                continue;
            }
            let mut all: Vec<(f32, u32)> = (0..dict.rows())
                .map(|i| (w.score_row(&dict, i).unwrap(), i as u32))
                .collect();
            all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            assert_eq!(hits.len(), 10.min(all.len()));
            for (h, a) in hits.iter().zip(&all) {
                assert_eq!((h.row, h.score.to_bits()), (a.1, a.0.to_bits()), "{q}");
                let e = w.explain(&dict, h.row as usize).unwrap();
                assert!(
                    (e.score - h.score as f64).abs() < 1e-3 * (1.0 + e.score.abs()),
                    "{q}: {} {}",
                    e.score,
                    h.score
                );
            }
            if q.contains("nosuchword") {
                assert_eq!(w.unknown_words, vec!["nosuchword".to_string()]);
            }
            // Filters: sorted ids and bitmap give the brute-force answer on the subset.
            let ids: Vec<u32> = (0..dict.rows() as u32).filter(|i| i % 3 == 1).collect();
            let mut bits = vec![0u64; dict.rows().div_ceil(64)];
            for &i in &ids {
                bits[i as usize / 64] |= 1 << (i % 64);
            }
            let want: Vec<(f32, u32)> = all
                .iter()
                .copied()
                .filter(|a| a.1 % 3 == 1)
                .take(5)
                .collect();
            for f in [RowFilter::Sorted(&ids), RowFilter::Bitmap(&bits)] {
                let got = w.search(&dict, 5, &f).unwrap();
                let got: Vec<(f32, u32)> = got.iter().map(|h| (h.score, h.row)).collect();
                assert_eq!(got, want);
            }
        }
    }
}

/// The ZT-normed score of `row` for `w` by its definition (method.md 12): each
/// class's Z-value, T-normed with the mean and population deviation of the row's
/// Z-values over `cohort`, weighted, averaged over the query's classes.
fn zt_by_definition(
    model: &Model,
    dict: &Dictionary,
    row: usize,
    cohort: &[usize],
    w: &Weight,
) -> f64 {
    let z = |j: usize| {
        let c = &model.classes()[j];
        (dict.column(j)[row] as f64 - c.z_mean as f64) / c.z_std as f64
    };
    let zs: Vec<f64> = cohort.iter().map(|&j| z(j)).collect();
    let m = zs.iter().sum::<f64>() / zs.len() as f64;
    let sd = (zs.iter().map(|v| (v - m).powi(2)).sum::<f64>() / zs.len() as f64).sqrt();
    w.classes
        .iter()
        .map(|c| c.weight as f64 * (z(c.column) - m) / sd)
        .sum::<f64>()
        / w.classes.len() as f64
}

#[test]
fn zt_norm_matches_definition() {
    // Recompute ZT by its definition from the dictionary row and the model's statistics.
    let (model, dict, _) = random_model(9, true, ClassMode::Pairs);
    // The ZT formula alone: without the sub-query penalty (tested in `specific`).
    let w = Weight::new(
        &model,
        "walk left arm",
        &QueryOptions::from_config(model.config()),
    )
    .without_rivals();
    let own: Vec<usize> = w.classes.iter().map(|c| c.column).collect();
    let cohort: Vec<usize> = model
        .classes()
        .iter()
        .enumerate()
        .filter(|(j, c)| c.key.mode() == ClassMode::Pairs && c.count >= 5 && !own.contains(j))
        .map(|(j, _)| j)
        .collect();
    assert!(cohort.len() > 3);
    for row in [0usize, 17, 999] {
        let want = zt_by_definition(&model, &dict, row, &cohort, &w);
        let got = w.score_row(&dict, row).unwrap() as f64;
        assert!(
            (got - want).abs() < 1e-3 * (1.0 + want.abs()),
            "{got} {want}"
        );
    }
}

#[test]
fn model_bytes_round_trip_and_corruption() {
    let (model, dict, probe) = random_model(11, true, ClassMode::DirectedPairs);
    let bytes = model.to_bytes();
    let back = Model::from_bytes(&bytes).unwrap();
    assert_eq!(back, model);
    let d2 = Dictionary::compute(&back, &probe, model.dim()).unwrap();
    assert_eq!(d2, dict);
    // Every truncation and a spread of single-byte flips are rejected, never a panic.
    for cut in (0..bytes.len()).step_by(7) {
        assert!(Model::from_bytes(&bytes[..cut]).is_err());
    }
    for i in (0..bytes.len()).step_by(bytes.len() / 500 + 1) {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        assert!(matches!(Model::from_bytes(&b), Err(IndexError::Corrupt(_))));
    }
    let mut rng = Rng(3);
    for len in [0usize, 8, 20, 100, 5000] {
        let b: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        assert!(Model::from_bytes(&b).is_err());
    }
}

#[test]
fn bad_inputs_are_errors() {
    let c = linear_v();
    assert!(Model::train(&c, &[], &[], 3).is_err());
    assert!(Model::train(&c, &["a b"], &[1.0, f32::NAN, 0.0], 3).is_err());
    assert!(Model::train(&c, &["a b"], &[1.0, 2.0], 3).is_err());
    assert!(Model::train(&c, &["a b"], &[1.0, 2.0, 3.0], 0).is_err());
    assert!(Model::train(&c, &["a b", "c"], &[1.0, 2.0, 3.0], 3).is_err());
    assert!(Model::train(&c, &["", "->"], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 3).is_err());
    // A class made only of zero vectors cannot be learned.
    assert!(Model::train(&c, &["a b"], &[0.0, 0.0, 0.0], 3).is_err());
    let mut bad = c;
    bad.clafic.kappa = 1.5;
    assert!(Model::train(&bad, &["a b"], &[1.0, 2.0, 3.0], 3).is_err());
    let (m, d) = tiny(&c);
    assert!(Dictionary::compute(&m, &[1.0, f32::INFINITY, 0.0], 3).is_err());
    assert!(Dictionary::compute(&m, &[1.0, 0.0], 2).is_err());
    // A zero probe vector scores 0 with unit-length scaling.
    let z = Dictionary::compute(&m, &[0.0, 0.0, 0.0], 3).unwrap();
    assert!(z.row(0).unwrap().iter().all(|&v| v == 0.0));
    let w = Weight::new(&m, "zzz yyy", &QueryOptions::from_config(m.config()));
    assert!(w.search(&d, 5, &RowFilter::All).unwrap().is_empty());
    let w = Weight::new(&m, "a b", &QueryOptions::from_config(m.config()));
    assert!(w.search(&d, 5, &RowFilter::Sorted(&[2, 1])).is_err());
    assert!(w.search(&d, 5, &RowFilter::Sorted(&[99])).is_err());
    assert!(w.search(&d, 0, &RowFilter::All).unwrap().is_empty());
}

#[test]
fn factored_rows_equal_direct_similarities() {
    // 40 training motions in 300 dims with many pair classes: rows go through x^T B C.
    let mut rng = Rng(21);
    let dim = 300;
    let vocab = ["aa", "bb", "cc", "dd", "ee", "ff", "gg"];
    let names: Vec<String> = (0..40)
        .map(|i| {
            format!(
                "{} {} {}",
                vocab[i % 7],
                vocab[(i / 7) % 7],
                vocab[(i * 3 + 1) % 7]
            )
        })
        .collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let x: Vec<f32> = (0..40 * dim).map(|_| rng.gauss() as f32).collect();
    for cfg in [linear_v(), Config::paper()] {
        let model = Model::train(&cfg, &refs, &x, dim).unwrap();
        assert!(model.factor_rank().is_some(), "sum d = {}", model.total_d());
        let probe: Vec<f32> = (0..50 * dim).map(|_| rng.gauss() as f32).collect();
        let dict = Dictionary::compute(&model, &probe, dim).unwrap();
        for (i, p) in probe.chunks_exact(dim).enumerate().step_by(7) {
            let n2: f64 = p.iter().map(|&a| a as f64 * a as f64).sum();
            let scale = if cfg.clafic.scaling == Scaling::UnitLength {
                1.0 / n2
            } else {
                1.0
            };
            for j in 0..model.classes().len() {
                let want: f64 = model
                    .class_basis(j)
                    .chunks_exact(dim)
                    .map(|u| {
                        u.iter()
                            .zip(p)
                            .map(|(&a, &b)| a as f64 * b as f64)
                            .sum::<f64>()
                            .powi(2)
                    })
                    .sum::<f64>()
                    * scale;
                let got = dict.column(j)[i] as f64;
                assert!(
                    (got - want).abs() < 1e-4 * (1.0 + want.abs()),
                    "{got} {want}"
                );
            }
        }
        assert_eq!(Model::from_bytes(&model.to_bytes()).unwrap(), model);
    }
}

/// `score_rows` (runs of consecutive rows scored a chunk at a time, the rest
/// row by row) gives the scan's score of every listed row, bit for bit.
#[test]
fn score_rows_equals_score_row_bit_for_bit() {
    for (seed, zt, mode) in MODELS {
        let (model, dict, _) = random_model(seed + 10, zt, mode);
        let n = dict.rows() as u32;
        // Long runs, short runs, single rows, unsorted, repeated, the last row.
        let mut lists: Vec<Vec<u32>> = vec![(0..n).collect(), (5..n - 3).step_by(2).collect()];
        lists.push(
            (0..40)
                .chain(100..101)
                .chain(200..297)
                .chain([n - 1, 3, 3])
                .collect(),
        );
        lists.push(vec![]);
        for q in ["walk left arm", "kick", "run -> punch leg right"] {
            for rivals in [true, false] {
                let w = Weight::new(&model, q, &QueryOptions::from_config(model.config()));
                let w = if rivals { w } else { w.without_rivals() };
                for rows in &lists {
                    let got = w.score_rows(&dict, rows).unwrap();
                    assert_eq!(got.len(), rows.len());
                    for (&r, g) in rows.iter().zip(&got) {
                        let want = w.score_row(&dict, r as usize).unwrap();
                        assert_eq!(g.to_bits(), want.to_bits(), "{q} row {r}");
                    }
                }
                assert!(w.score_rows(&dict, &[n]).is_err());
            }
        }
    }
}

/// Regression (parity with the numpy reference): a one-word query in a pairs
/// model falls back to its single-word class and must still be T-normed against
/// the training pairs (>= 5 members), as method.md 12 says, not against the
/// other single words.
#[test]
fn a_one_word_query_is_t_normed_against_the_pairs_cohort() {
    let (model, dict, _) = random_model(9, true, ClassMode::Pairs);
    let w =
        Weight::new(&model, "kick", &QueryOptions::from_config(model.config())).without_rivals();
    assert_eq!(w.modes(), vec![ClassMode::Pairs]);
    assert_eq!(w.classes.len(), 1, "the word's own class");
    assert!(matches!(w.classes[0].key, ClassKey::Word(_)));
    let cohort: Vec<usize> = model
        .classes()
        .iter()
        .enumerate()
        .filter(|(_, c)| c.key.mode() == ClassMode::Pairs && c.count >= 5)
        .map(|(j, _)| j)
        .collect();
    assert!(cohort.len() > 3);
    for row in [0usize, 17, 999] {
        let want = zt_by_definition(&model, &dict, row, &cohort, &w);
        let got = w.score_row(&dict, row).unwrap() as f64;
        assert!(
            (got - want).abs() < 1e-3 * (1.0 + want.abs()),
            "row {row}: {got} against {want}"
        );
    }
}

/// Configuration V with linear CLAFIC: these tests check eq 9 on the features
/// themselves (`tests/kernel_clafic.rs` checks the RBF kernel's map).
fn linear_v() -> Config {
    Config {
        kernel: None,
        ..Config::default_v()
    }
}

/// A query parsed without rivals is the query parsed with them, rivals then
/// dropped: the candidates' parts skip building name kernels they never read.
#[test]
fn a_query_parsed_without_rivals_equals_one_whose_rivals_are_dropped() {
    let syn = buyofu::words::Synonyms::default();
    for (seed, mode) in [(21u64, ClassMode::Pairs), (22, ClassMode::DirectedPairs)] {
        let (model, _, _) = random_model(seed, true, mode);
        let opts = QueryOptions::from_config(model.config());
        let words: Vec<String> = model
            .vocabulary()
            .iter()
            .take(3)
            .map(|(w, _)| w.to_string())
            .collect();
        for text in [
            words.join(" "),
            format!("{} nosuchword", words[0]),
            String::new(),
        ] {
            let full = Weight::with_synonyms(&model, &text, &opts, &syn);
            let plain = Weight::with_synonyms_no_rivals(&model, &text, &opts, &syn);
            assert_eq!(plain, full.clone().without_rivals(), "{text:?}");
            if !full.classes.is_empty() && words.len() > 1 {
                assert!(full.columns().len() >= plain.columns().len());
            }
        }
    }
}
