//! CLAFIC training: all subspaces for ~250 motions, whole body and part sizes.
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

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("train");
    g.sample_size(20);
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
