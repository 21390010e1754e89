//! A 4-word query (6 pairs), exact top-10, one thread, 100k and 1M rows.
use buyofu::index::{Config, Dictionary, Model, QueryOptions, RowFilter, Weight};
use criterion::{Criterion, criterion_group, criterion_main};

mod common;

fn bench(c: &mut Criterion) {
    let dim = 16;
    let (mut names, mut x) = common::training_set(5, 300, dim, 14);
    let query = [1, 4, 7, 9].map(common::word).join(" ");
    // Make sure the query's pairs exist (and are in the T-norm cohort).
    for _ in 0..6 {
        names.push(query.clone());
        x.extend_from_within(..dim);
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let model = Model::train(&Config::default_v(), &refs, &x, dim).unwrap();
    let cols = model.classes().len();
    let mut g = c.benchmark_group("query");
    for rows in [100_000usize, 1_000_000] {
        // Synthetic similarities in [0, 1], mostly small, as in a real dictionary.
        let mut rng = common::Rng(rows as u64);
        let columns: Vec<Vec<f32>> = (0..cols)
            .map(|_| (0..rows).map(|_| (rng.unif().powi(3)) as f32).collect())
            .collect();
        let dict = Dictionary::from_columns(&model, columns).unwrap();
        eprintln!("query bench: {rows} rows x {cols} classes");
        // With sub-query ranking (labelled motions' rule: the rival names'
        // kernels too) and without (the candidates' rule: the scan alone).
        for (zt, rivals) in [(false, true), (true, true), (false, false), (true, false)] {
            let opts = QueryOptions::from_config(model.config()).zt_norm(zt);
            let w = Weight::new(&model, &query, &opts);
            let w = if rivals { w } else { w.without_rivals() };
            assert_eq!(w.classes.len(), 6);
            let name = format!(
                "top10_6pairs_{}k{}{}",
                rows / 1000,
                if zt { "_ztnorm" } else { "" },
                if rivals { "" } else { "_scan" }
            );
            g.bench_function(name, |b| {
                b.iter(|| w.search(&dict, 10, &RowFilter::All).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
