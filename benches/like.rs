//! Hot query by example: one example against 10^6 candidate rows of the compact
//! table (`index::like::CompactTable`, the `search --like` path), exact top-10,
//! one thread, for the scan of the default method (profile) and the combination;
//! the shipped default then re-orders the scan's best 100 by DTW against the
//! example (`index::refine`; poses in memory, their reading from the store
//! not counted), measured for a clip-length example (2 s, 20 poses at 10 fps)
//! and a long one (30 s, 300 poses) against candidates of 1.2-2.7 s. The peer
//! in the same run is the exact profile correlation over full dictionary rows
//! (200 classes) of the same rows.
use buyofu::features::dtw::{BAND, POSE, PoseSeq, dtw};
use buyofu::index::RowFilter;
use buyofu::index::like::{CompactTable, LikeMethod, Views, WIDTH, dot, unit_rows};
use buyofu::index::refine::{REFINE_TOP, Refine, refine};
use criterion::{Criterion, criterion_group, criterion_main};

mod common;

/// The allocator the `buyofu` binary (and so its server) runs with.
#[global_allocator]
static ALLOC: buyofu::huge_pages::HugePageAlloc = buyofu::huge_pages::HugePageAlloc;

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
    // Candidate poses: 12..27 poses (1.2-2.7 s at 10 fps), smooth as motion is.
    let mut seq = |n: usize| -> PoseSeq {
        let mut data = g(POSE);
        for k in 1..n {
            let step = g(POSE);
            let next: Vec<f32> = (0..POSE)
                .map(|v| data[(k - 1) * POSE + v] + 0.05 * step[v])
                .collect();
            data.extend(next);
        }
        PoseSeq { frames: n, data }
    };
    let poses: Vec<PoseSeq> = (0..1_000).map(|i| seq(12 + i % 16)).collect();
    for (name, example) in [
        ("top10_default_refined_clip_example_1M", seq(20)),
        ("top10_default_refined_long_example_1M", seq(300)),
    ] {
        grp.bench_function(name, |b| {
            b.iter(|| {
                let w = table.query(&qp, &qs, LikeMethod::Profile);
                let hits = table.search(&w, REFINE_TOP, &RowFilter::All).unwrap();
                let scored: Vec<(f32, f64)> = hits
                    .iter()
                    .map(|h| {
                        let p = &poses[h.row as usize % poses.len()];
                        (h.score, dtw(&example, p, BAND))
                    })
                    .collect();
                let mut keys = refine(&scored, Refine::Sum);
                keys.truncate(10);
                keys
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
