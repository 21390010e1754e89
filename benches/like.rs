//! Hot query by example: one example against 10^6 candidate rows of the compact
//! table (`index::similar::CompactTable`, the `search --like` path), exact top-10,
//! one thread, for the default method (profile) and the combination; the peer in the same run is the exact profile correlation over
//! full dictionary rows (200 classes) of the same rows.
use buyofu::index::RowFilter;
use buyofu::index::similar::{CompactTable, LikeMethod, Views, WIDTH, dot, unit_rows};
use criterion::{Criterion, criterion_group, criterion_main};

mod common;

fn bench(c: &mut Criterion) {
    let mut rng = common::Rng(17);
    // Axes fitted on 2,000 rows with 200 profile classes and 1,755 feature values
    // (the whole body's V vector), as a real store gives.
    let (n_fit, classes, dim) = (2_000usize, 200usize, 1_755usize);
    let mut g = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.gauss() as f32).collect() };
    let views = Views {
        n: n_fit,
        profiles: unit_rows(&g(n_fit * classes), classes),
        c: classes,
        shapes: unit_rows(&g(n_fit * dim), dim),
        dim,
    };
    let fit = CompactTable::build(&views).unwrap();
    let rows = 1_000_000usize;
    let table = CompactTable::from_rows(g(rows * WIDTH), &fit).unwrap();
    let full = unit_rows(&g(rows * classes), classes);
    let (qp, qs) = (views.profile(3).to_vec(), views.shape(3).to_vec());
    eprintln!("like bench: {rows} rows x {WIDTH} values (compact); peer {classes} values");
    let mut grp = c.benchmark_group("like");
    // The default method (profile: half of each row read) and the combination.
    for (name, method) in [
        ("top10_compact_profile_default_1M", LikeMethod::Profile),
        ("top10_compact_combined_1M", LikeMethod::Combined),
    ] {
        grp.bench_function(name, |b| {
            b.iter(|| {
                let w = table.query(&qp, &qs, method);
                table.search(&w, 10, &RowFilter::All).unwrap()
            })
        });
    }
    grp.bench_function("top10_full_profile_rows_1M_peer", |b| {
        b.iter(|| {
            let mut top = buyofu::index::TopK::new(10);
            for (i, r) in full.chunks_exact(classes).enumerate() {
                top.push(i as u32, dot(&qp, r));
            }
            top.into_sorted()
        })
    });
    grp.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
