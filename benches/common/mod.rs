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

/// SplitMix64.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    pub fn unif(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self) -> f64 {
        let (u, v) = (self.unif().max(1e-300), self.unif());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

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
