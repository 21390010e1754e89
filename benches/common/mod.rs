//! Shared seeded synthetic data for the benches.
#![allow(dead_code)]

#[path = "../../tests/common/synth_rows.rs"]
pub mod synth_rows;

use buyofu::eval::clips::EvalSet;
use buyofu::eval::protocols::{self, Fold, Protocol};

/// The HDM05 clips (`../shared/data/hdm05`) and their first fold, or `None`
/// after printing why bench `what` skips.
pub fn hdm05_first_fold(what: &str) -> Option<(EvalSet, Fold)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/hdm05");
    if !path.exists() {
        eprintln!("{what}[hdm05]: skipped, {} not found", path.display());
        return None;
    }
    let set = match protocols::load(Protocol::Hdm05, &path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{what}[hdm05]: skipped, loading failed: {e}");
            return None;
        }
    };
    let Some(fold) = protocols::folds(Protocol::Hdm05, &set).into_iter().next() else {
        eprintln!("{what}[hdm05]: skipped, no fold");
        return None;
    };
    Some((set, fold))
}

/// SplitMix64 (the integration tests' generator, one definition).
#[path = "../../tests/common/random_model.rs"]
#[allow(dead_code)]
mod random_model;
pub use random_model::Rng;

/// `m` names of 3-4 words from a vocabulary of `v` words, and features in which every
/// word adds its own random direction (plus noise), so classes have real structure.
pub fn training_set(seed: u64, m: usize, dim: usize, v: usize) -> (Vec<String>, Vec<f32>) {
    let mut rng = Rng(seed);
    let dirs: Vec<Vec<f32>> = (0..v)
        .map(|_| (0..dim).map(|_| rng.gauss() as f32).collect())
        .collect();
    let mut names = Vec::with_capacity(m);
    let mut x = Vec::with_capacity(m * dim);
    for _ in 0..m {
        let k = 3 + (rng.next_u64() % 2) as usize;
        let mut ws: Vec<usize> = Vec::new();
        while ws.len() < k {
            // Skewed word frequencies, as in real names.
            let w = ((rng.unif().powi(2)) * v as f64) as usize % v;
            if !ws.contains(&w) {
                ws.push(w);
            }
        }
        let mut row = vec![0f32; dim];
        for &w in &ws {
            let a = 1.0 + rng.gauss() as f32 * 0.3;
            for (r, d) in row.iter_mut().zip(&dirs[w]) {
                *r += a * d;
            }
        }
        for r in &mut row {
            *r += 0.5 * rng.gauss() as f32;
        }
        x.extend(row);
        let text: Vec<String> = ws.iter().map(|&w| word(w)).collect();
        names.push(text.join(" "));
    }
    (names, x)
}

/// Name of word i: letters only (digits would split into their own word).
pub fn word(i: usize) -> String {
    format!(
        "x{}{}",
        (b'a' + (i / 26) as u8) as char,
        (b'a' + (i % 26) as u8) as char
    )
}

/// Median wall time of `runs` calls of `f` (after one warm-up call), seconds;
/// used where a bench reports a derived rate (rows/s, fraction of peak).
pub fn median_s(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = std::time::Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

/// An environment variable as a number, or `default`.
pub fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs the `buyofu` binary at `bin` on `db`; panics with its stderr when it fails.
pub fn run_buyofu(bin: &str, args: &[&str], db: &std::path::Path) {
    let o = std::process::Command::new(bin)
        .arg("--db")
        .arg(db)
        .args(args)
        .output()
        .expect("buyofu runs");
    assert!(
        o.status.success(),
        "buyofu {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Builds a database as `buyofu demo` does: `synth --performers P --takes T`,
/// import, train, segment, in `dir` (returns the database path).
pub fn synth_db(
    bin: &str,
    dir: &std::path::Path,
    performers: usize,
    takes: usize,
) -> std::path::PathBuf {
    let data = dir.join("data");
    let db = dir.join("bench.db");
    let d = data.to_str().expect("utf-8 temp path");
    let (p, t) = (performers.to_string(), takes.to_string());
    run_buyofu(
        bin,
        &["synth", "--out", d, "--performers", &p, "--takes", &t],
        &db,
    );
    run_buyofu(bin, &["import", "--dataset", "synth", d], &db);
    run_buyofu(bin, &["train"], &db);
    run_buyofu(bin, &["segment"], &db);
    db
}

/// The `p` quantile of ascending `sorted` (nearest rank).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// The database a load bench measures, or `None` when not run as a bench
/// (`cargo bench` passes `--bench`; `cargo test --benches` does not): the one
/// BUYOFU_BENCH_DB names, else a synth one built in `dir` (performers and
/// takes from BUYOFU_BENCH_PERFORMERS / BUYOFU_BENCH_TAKES, default 4 x 6).
pub fn bench_db(name: &str, bin: &str, dir: &std::path::Path) -> Option<std::path::PathBuf> {
    if !std::env::args().any(|a| a == "--bench") {
        eprintln!("{name}: run with `cargo bench --bench {name}`");
        return None;
    }
    if let Ok(p) = std::env::var("BUYOFU_BENCH_DB") {
        return Some(p.into());
    }
    let t0 = std::time::Instant::now();
    let performers = env_usize("BUYOFU_BENCH_PERFORMERS", 4);
    let db = synth_db(bin, dir, performers, env_usize("BUYOFU_BENCH_TAKES", 6));
    eprintln!(
        "{name}: built the database in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    Some(db)
}
