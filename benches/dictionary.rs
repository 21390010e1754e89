//! Dictionary rows per second (eq 10 as one GEMM), and this machine's f32 GEMM peak:
//! synthetic 1750-dim rows, and the whole body on the real HDM05 clips (skipped with a
//! printed reason when `../shared/data/hdm05` is absent).
//!
//! The rows take the AMX bf16x3 tile route where the CPU has it (`buyofu::linalg`);
//! run with `BUYOFU_NO_AMX=1` for faer's f32 route. GFLOP/s count the useful f32 work
//! (the tile route does three bf16 products per f32 one), against the f32 GEMM peak.
use buyofu::features::{FeatureParams, Part};
use buyofu::index::{Config, Dictionary, Model};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use std::time::Instant;

mod common;

fn gemm_gflops(n: usize, par: Par) -> f64 {
    let a = Mat::<f32>::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f32 * 0.1);
    let b = Mat::<f32>::from_fn(n, n, |i, j| ((i * 5 + j) % 13) as f32 * 0.1);
    let mut c = Mat::<f32>::zeros(n, n);
    matmul(&mut c, Accum::Replace, &a, &b, 1.0, par);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        matmul(&mut c, Accum::Replace, &a, &b, 1.0, par);
        best = best.min(t.elapsed().as_secs_f64());
    }
    2.0 * (n as f64).powi(3) / best / 1e9
}

/// Whole-body rows on HDM05, model trained on the first four-performer fold; the 287
/// clips are tiled to `ROWS` rows so a run lasts long enough to time.
fn hdm05(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, peak: f64) {
    let Some((set, fold)) = common::hdm05_first_fold("dictionary") else {
        return;
    };
    const ROWS: usize = 30_000;
    let linear = Config {
        kernel: None,
        ..Config::default_v()
    };
    let mut linear_rps = None;
    for (label, cfg, params) in [
        ("paper", Config::paper(), FeatureParams::paper()),
        ("v-linear", linear, FeatureParams::default()),
        ("v", Config::default_v(), FeatureParams::default()),
    ] {
        let train: Vec<_> = fold.train.iter().map(|&i| set.clips[i].clone()).collect();
        let (x, dim) = set.features(&train, Part::Whole, &params);
        let names: Vec<&str> = train.iter().map(|c| c.name.as_str()).collect();
        let model = Model::train(&cfg, &names, &x, dim).unwrap();
        let (all, _) = set.features(&set.clips, Part::Whole, &params);
        let mut probe = Vec::with_capacity(ROWS * dim);
        while probe.len() < ROWS * dim {
            let take = (ROWS * dim - probe.len()).min(all.len());
            probe.extend_from_slice(&all[..take]);
        }
        let flops_per_row = flops_per_row(&model);
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        let s = common::median_s(7, || {
            drop(Dictionary::compute(&model, &probe, dim).unwrap())
        });
        let rps = ROWS as f64 / s;
        if label == "v-linear" {
            linear_rps = Some(rps);
        }
        let ratio = match (label, linear_rps) {
            ("v", Some(l)) => format!(" = {:.2}x the time of v-linear", l / rps),
            _ => String::new(),
        };
        eprintln!(
            "dictionary[hdm05 {label}]: whole body dim {dim}, {} train clips, {} classes, kernel landmarks {:?}, space dim {}, sum d = {}, factor rank {:?}: median of 7 {:.0} rows/s{ratio}, {:.1} GFLOP/s = {:.0}% of GEMM peak; loadavg {}",
            train.len(),
            model.classes().len(),
            model.kernel().map(|k| k.m),
            model.space_dim(),
            model.total_d(),
            model.factor_rank(),
            rps,
            rps * flops_per_row / 1e9,
            100.0 * rps * flops_per_row / 1e9 / peak,
            load.trim()
        );
        g.throughput(Throughput::Elements(ROWS as u64));
        g.bench_function(format!("hdm05_whole_{label}"), |b| {
            b.iter(|| Dictionary::compute(&model, &probe, dim).unwrap())
        });
    }
}

/// Useful multiply-adds x 2 per row: the kernel map's (`2 m (dim + r)`) and the
/// product in the bases' space as the chosen route does it.
fn flops_per_row(model: &Model) -> f64 {
    let dim = model.space_dim() as f64;
    let td = model.total_d() as f64;
    let map = model
        .kernel()
        .map_or(0.0, |k| 2.0 * k.m as f64 * (k.dim + k.r) as f64);
    map + match model.factor_rank() {
        None => 2.0 * dim * td,
        Some(r) => 2.0 * r as f64 * (dim + td),
    }
}

/// The route the rows take: AMX unless the CPU lacks it or `BUYOFU_NO_AMX` is set.
fn route() -> &'static str {
    if std::env::var_os("BUYOFU_NO_AMX").is_some() {
        buyofu::linalg::amx::set_enabled(false);
    }
    if buyofu::linalg::amx::available() {
        "AMX bf16x3 route"
    } else {
        "f32 route"
    }
}

fn bench(c: &mut Criterion) {
    let threads = rayon::current_num_threads();
    eprintln!("dictionary rows: {}", route());
    let peak = gemm_gflops(2048, Par::rayon(threads));
    eprintln!("f32 GEMM 2048^3 on {threads} threads: {peak:.1} GFLOP/s");
    let mut g = c.benchmark_group("dictionary");
    g.sample_size(10);
    hdm05(&mut g, peak);
    for (label, cfg) in [("v", Config::default_v()), ("paper", Config::paper())] {
        let dim = 1750;
        let (names, x) = common::training_set(2, 250, dim, 30);
        let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        let model = Model::train(&cfg, &refs, &x, dim).unwrap();
        let rows = 40_000;
        let (_, probe) = common::training_set(3, rows, dim, 30);
        let flops_per_row = flops_per_row(&model);
        // Direct timing for the report line.
        let _ = Dictionary::compute(&model, &probe, dim).unwrap();
        let t = Instant::now();
        let _ = Dictionary::compute(&model, &probe, dim).unwrap();
        let s = t.elapsed().as_secs_f64();
        let rps = rows as f64 / s;
        eprintln!(
            "dictionary[{label}]: {} classes, sum d = {}, factor rank {:?}, {:.0} rows/s, {:.1} GFLOP/s = {:.0}% of GEMM peak",
            model.classes().len(),
            model.total_d(),
            model.factor_rank(),
            rps,
            rps * flops_per_row / 1e9,
            100.0 * rps * flops_per_row / 1e9 / peak
        );
        g.throughput(Throughput::Elements(rows as u64));
        g.bench_function(format!("rows_{label}_dim{dim}"), |b| {
            b.iter(|| Dictionary::compute(&model, &probe, dim).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
