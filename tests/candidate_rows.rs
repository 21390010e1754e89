//! Candidate rows from per-frame projections equal `Dictionary::compute` on cut vectors.

mod common;

use buyofu::features::{FeatureParams, Part, PartFrames};
use buyofu::index::candidate_rows::plan_rows;
use buyofu::index::{
    CandidatePlan, CandidateScratch, Config, Dictionary, Model, Route, candidate_columns,
};
use buyofu::segment::{Candidate, SegmentParams, segment_take};
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::{SynthParams, SynthSet, generate};

fn set() -> (SynthSet, Vec<StandardisedTake>) {
    let set = generate(&SynthParams {
        seed: 7,
        performers: 2,
        takes_per_performer: 3,
        motions_per_take: 5,
        unlabelled_takes_per_performer: 1,
        motions_per_unlabelled_take: 10,
        ..Default::default()
    });
    let st = set
        .takes
        .iter()
        .map(|t| standardise(&t.take, &StandardiseParams::default(), None).unwrap())
        .collect();
    (set, st)
}

/// Largest |a - b| relative to the row's largest similarity (columns of `n` rows).
fn worst(a: &[f32], b: &[f32], n: usize, cols: usize) -> f32 {
    let mut w = 0.0f32;
    for i in 0..n {
        let scale = (0..cols)
            .map(|j| b[j * n + i].abs())
            .fold(1e-6f32, f32::max);
        for j in 0..cols {
            w = w.max((a[j * n + i] - b[j * n + i]).abs() / scale);
        }
    }
    w
}

#[test]
fn candidate_rows_equal_dictionary_rows_for_every_part() {
    let (set, st) = set();
    let no_norm = FeatureParams {
        normalise: false,
        ..FeatureParams::default()
    };
    let configs = [
        ("v", Config::default_v(), FeatureParams::default()),
        ("paper", Config::paper(), FeatureParams::paper()),
        (
            "v-raw-arc",
            Config {
                clafic: Config::paper().clafic,
                kernel: None,
                ..Config::default_v()
            },
            FeatureParams::default(),
        ),
        (
            "paper-unit-nonorm",
            Config {
                clafic: Config::default_v().clafic,
                ..Config::paper()
            },
            no_norm,
        ),
        // Linear CLAFIC (the default is the RBF kernel's map).
        (
            "v-linear",
            Config {
                kernel: None,
                ..Config::default_v()
            },
            FeatureParams::default(),
        ),
        // Exact factor: the direct route projects on U itself.
        (
            "v-exact",
            Config {
                factor_tol: 0.0,
                ..Config::default_v()
            },
            FeatureParams::default(),
        ),
    ];
    for part in Part::ALL {
        for (label, cfg, params) in &configs {
            let frames: Vec<PartFrames> = st
                .iter()
                .map(|t| PartFrames::new(t, part, params))
                .collect();
            let dim = frames[0].dim();
            let (names, x) = common::synth_rows::labelled_rows(&set, &frames);
            let model = Model::train(cfg, &names, &x, dim).unwrap();
            let cols = model.classes().len();
            for (ti, t) in set.takes.iter().enumerate().filter(|(_, t)| !t.labelled) {
                let mut cands = segment_take(&st[ti], part, &SegmentParams::default());
                // Also the take's first frame and a one-frame candidate.
                cands.push(Candidate { start: 0, end: 40 });
                cands.push(Candidate { start: 7, end: 7 });
                cands.truncate(700);
                let n = cands.len();
                let mut feats = vec![0.0f32; n * dim];
                for (c, o) in cands.iter().zip(feats.chunks_exact_mut(dim)) {
                    frames[ti].vector_into(c.start, c.end, o).unwrap();
                }
                let dict = Dictionary::compute(&model, &feats, dim).unwrap();
                // The RBF map divides by sqrt(lambda) of the landmarks' kernel matrix, so
                // the two routes' f32 rounding of x.l (per-frame projections against cut
                // vectors) grows by up to 1 / sqrt(lambda_min): a wider tolerance.
                let tol = if model.kernel().is_some() { 5e-4 } else { 5e-5 };
                let mut want = vec![0.0f32; n * cols];
                for j in 0..cols {
                    want[j * n..(j + 1) * n].copy_from_slice(dict.column(j));
                }
                for route in [Route::Direct, Route::Factored, Route::Auto] {
                    let plan = CandidatePlan::new(&model, &frames[ti], route).unwrap();
                    let mut got = vec![0.0f32; n * cols];
                    plan_rows(
                        &plan,
                        &model,
                        &frames[ti],
                        &cands,
                        &mut got,
                        &mut CandidateScratch::new(),
                    )
                    .unwrap();
                    let w = worst(&got, &want, n, cols);
                    assert!(
                        w < tol,
                        "{part} {label} {} {route:?} (factored {}): relative error {w}",
                        t.name,
                        plan.is_factored()
                    );
                }
                let columns =
                    candidate_columns(&model, &[(&frames[ti], &cands[..])], Route::Auto).unwrap();
                let got: Vec<f32> = columns.concat();
                let w = worst(&got, &want, n, cols);
                assert!(w < tol, "{part} {label} parallel: relative error {w}");
            }
        }
    }
}

#[test]
fn candidates_outside_the_take_are_rejected() {
    let (set, st) = set();
    let params = FeatureParams::default();
    let f = PartFrames::new(&st[0], Part::RightArm, &params);
    let dim = f.dim();
    let mut x = vec![0.0; dim * 2];
    f.vector_into(0, 30, &mut x[..dim]).unwrap();
    f.vector_into(30, 60, &mut x[dim..]).unwrap();
    let model = Model::train(
        &Config::default_v(),
        &["yoi -> kamae", "kamae -> yoi"],
        &x,
        dim,
    )
    .unwrap();
    let bad = [Candidate {
        start: 0,
        end: st[0].n_frames,
    }];
    let mut out = vec![0.0; model.classes().len()];
    assert!(
        buyofu::index::candidate_rows(&model, &f, &bad, &mut out, &mut CandidateScratch::new())
            .is_err()
    );
    let _ = set;
}
