//! Candidates per second: segmentation candidates of synthetic long takes -> dictionary
//! rows through the shared per-frame projections (`index::candidate_rows`), compared with
//! cutting every vector and `Dictionary::compute`, and with linear CLAFIC (the peer of the
//! RBF kernel's map). Model: `Config::default_v()` trained on
//! the synthetic labelled segments (names from the synth set), `FeatureParams::default()`.
use buyofu::features::{FeatureParams, Part, PartFrames};
use buyofu::index::{Config, Dictionary, Model, Route, candidate_columns};
use buyofu::segment::{Candidate, SegmentParams, segment_take};
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::{SynthParams, generate};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;

mod common;

fn bench(c: &mut Criterion) {
    let set = generate(&SynthParams {
        performers: 4,
        takes_per_performer: 6,
        motions_per_take: 5,
        unlabelled_takes_per_performer: 2,
        motions_per_unlabelled_take: 40,
        ..Default::default()
    });
    let st: Vec<StandardisedTake> = set
        .takes
        .iter()
        .map(|t| standardise(&t.take, &StandardiseParams::default(), None).unwrap())
        .collect();
    let params = FeatureParams::default();
    let seg = SegmentParams::default();
    let long: Vec<usize> = (0..set.takes.len())
        .filter(|&i| !set.takes[i].labelled)
        .collect();
    let mut g = c.benchmark_group("candidates");
    g.sample_size(10);
    for part in [Part::RightArm, Part::Whole] {
        let frames: Vec<PartFrames> = st
            .iter()
            .map(|t| PartFrames::new(t, part, &params))
            .collect();
        let dim = frames[0].dim();
        let (names, x) = common::synth_rows::labelled_rows(&set, &frames);
        let model = Model::train(&Config::default_v(), &names, &x, dim).unwrap();
        // The peer in the same run: linear CLAFIC (`train --kernel linear`).
        let linear_cfg = Config {
            kernel: None,
            ..Config::default_v()
        };
        let linear = Model::train(&linear_cfg, &names, &x, dim).unwrap();
        let cands: Vec<Vec<Candidate>> = long
            .iter()
            .map(|&i| segment_take(&st[i], part, &seg))
            .collect();
        let n: usize = cands.iter().map(|c| c.len()).sum();
        let takes: Vec<(&PartFrames, &[Candidate])> = long
            .iter()
            .zip(&cands)
            .map(|(&i, c)| (&frames[i], &c[..]))
            .collect();
        let frames_total: usize = long.iter().map(|&i| st[i].n_frames).sum();
        // Everything from the standardised take: per-frame channels, segmentation, rows.
        let pipeline = || {
            let per: Vec<(PartFrames, Vec<Candidate>)> = long
                .par_iter()
                .map(|&i| {
                    (
                        PartFrames::new(&st[i], part, &params),
                        segment_take(&st[i], part, &seg),
                    )
                })
                .collect();
            let t: Vec<(&PartFrames, &[Candidate])> =
                per.iter().map(|(f, c)| (f, &c[..])).collect();
            candidate_columns(&model, &t, Route::Auto).unwrap()
        };
        let old = || {
            let mut feats = vec![0.0f32; n * dim];
            let mut o = feats.chunks_exact_mut(dim);
            for (&(f, cs), _) in takes.iter().zip(0..) {
                for c in cs {
                    f.vector_into(c.start, c.end, o.next().unwrap()).unwrap();
                }
            }
            Dictionary::compute(&model, &feats, dim).unwrap()
        };
        let runs = 15;
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        let t_rows = common::median_s(runs, || {
            drop(candidate_columns(&model, &takes, Route::Auto).unwrap())
        });
        let t_direct = common::median_s(runs, || {
            drop(candidate_columns(&model, &takes, Route::Direct).unwrap())
        });
        let t_fact = common::median_s(runs, || {
            drop(candidate_columns(&model, &takes, Route::Factored).unwrap())
        });
        let t_linear = common::median_s(runs, || {
            drop(candidate_columns(&linear, &takes, Route::Auto).unwrap())
        });
        let t_pipe = common::median_s(runs, || drop(pipeline()));
        let t_old = common::median_s(5, || drop(old()));
        eprintln!(
            "candidates[{part}]: {} takes, {frames_total} frames, {n} candidates, dim {dim}, {} classes, kernel landmarks {:?}, space dim {}, sum d {}, factor rank {:?}",
            long.len(),
            model.classes().len(),
            model.kernel().map(|k| k.m),
            model.space_dim(),
            model.total_d(),
            model.factor_rank()
        );
        eprintln!(
            "  rows (auto) against linear CLAFIC in the same run: {:.0}/s against {:.0}/s = {:.2}x the time",
            n as f64 / t_rows,
            n as f64 / t_linear,
            t_rows / t_linear
        );
        eprintln!(
            "  medians of {runs}: rows (auto) {:.0}/s, direct {:.0}/s, factored {:.0}/s; frames+segmentation+rows {:.0}/s; cut vectors + Dictionary::compute {:.0}/s; loadavg {}",
            n as f64 / t_rows,
            n as f64 / t_direct,
            n as f64 / t_fact,
            n as f64 / t_pipe,
            n as f64 / t_old,
            load.trim()
        );
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("rows_{part}"), |b| {
            b.iter(|| candidate_columns(&model, &takes, Route::Auto).unwrap())
        });
        g.bench_function(format!("pipeline_{part}"), |b| b.iter(pipeline));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
