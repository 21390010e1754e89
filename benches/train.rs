//! CLAFIC training: all subspaces for ~250 motions, whole body and part sizes; and every
//! subspace of the real HDM05 four-performer fold (skipped when the data is absent).
use buyofu::features::{FeatureParams, Part};
use buyofu::index::{Config, Model};
use buyofu::words::{ClassMode, classes_of, tokenize};
use criterion::{Criterion, criterion_group, criterion_main};
use std::collections::BTreeMap;

mod common;

fn class_lists(names: &[String], mode: ClassMode) -> Vec<Vec<usize>> {
    let mut m: BTreeMap<_, Vec<usize>> = BTreeMap::new();
    for (i, n) in names.iter().enumerate() {
        for k in classes_of(&tokenize(n), mode) {
            m.entry(k).or_default().push(i);
        }
    }
    m.into_values().collect()
}

fn hdm05(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    let Some((set, fold)) = common::hdm05_first_fold("train") else {
        return;
    };
    let train: Vec<_> = fold.train.iter().map(|&i| set.clips[i].clone()).collect();
    let names: Vec<String> = train.iter().map(|c| c.name.clone()).collect();
    for (label, cfg, params) in [
        ("v", Config::default_v(), FeatureParams::default()),
        ("paper", Config::paper(), FeatureParams::paper()),
    ] {
        let (x, dim) = set.features(&train, Part::Whole, &params);
        let mut all = class_lists(&names, ClassMode::Pairs);
        all.extend(class_lists(&names, ClassMode::Words));
        let subs = cfg.clafic.fit(&x, dim, &all).unwrap();
        let td: usize = subs.iter().map(|s| s.d()).sum();
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        eprintln!(
            "train[hdm05 {label}]: fold without {}, {} clips, dim {dim}, {} classes, sum d = {td}; loadavg {}",
            fold.name,
            train.len(),
            all.len(),
            load.trim()
        );
        g.bench_function(format!("hdm05_subspaces_all_{label}"), |b| {
            b.iter(|| cfg.clafic.fit(&x, dim, &all).unwrap())
        });
        let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        g.bench_function(format!("hdm05_model_train_{label}"), |b| {
            b.iter(|| Model::train(&cfg, &refs, &x, dim).unwrap())
        });
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("train");
    g.sample_size(20);
    hdm05(&mut g);
    for dim in [1750usize, 540, 108] {
        let (names, x) = common::training_set(1, 250, dim, 30);
        let pairs = class_lists(&names, ClassMode::Pairs);
        let mut all = pairs.clone();
        all.extend(class_lists(&names, ClassMode::Words));
        let cfg = Config::default_v();
        let subs = cfg.clafic.fit(&x, dim, &all).unwrap();
        let td: usize = subs.iter().map(|s| s.d()).sum();
        eprintln!(
            "train dim {dim}: {} pair classes, {} classes with words, sum d = {td}",
            pairs.len(),
            all.len()
        );
        g.bench_function(format!("subspaces_pairs_dim{dim}"), |b| {
            b.iter(|| cfg.clafic.fit(&x, dim, &pairs).unwrap())
        });
        g.bench_function(format!("subspaces_all_dim{dim}"), |b| {
            b.iter(|| cfg.clafic.fit(&x, dim, &all).unwrap())
        });
        let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        g.bench_function(format!("model_train_dim{dim}"), |b| {
            b.iter(|| Model::train(&cfg, &refs, &x, dim).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
