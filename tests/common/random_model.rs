//! Seeded random models: a CLAFIC model over random features with names drawn
//! from a small vocabulary, and its dictionary over random probe rows (the
//! scan, score and ranking tests compare against brute force on these).

use buyofu::index::{Config, Dictionary, Model};
use buyofu::words::ClassMode;

/// SplitMix64: a tiny seeded generator for reproducible synthetic data.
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

/// A model trained on 120 random named rows (dim 24) and its dictionary over
/// 1,000 random probe rows (returned too).
pub fn random_model(seed: u64, zt: bool, mode: ClassMode) -> (Model, Dictionary, Vec<f32>) {
    random_model_rows(seed, zt, mode, 1000)
}

/// [`random_model`] with `rows` probe rows in its dictionary.
pub fn random_model_rows(
    seed: u64,
    zt: bool,
    mode: ClassMode,
    rows: usize,
) -> (Model, Dictionary, Vec<f32>) {
    let mut rng = Rng(seed);
    let dim = 24;
    let vocab = [
        "walk", "run", "left", "right", "arm", "leg", "kick", "punch",
    ];
    let mut names = Vec::new();
    for _ in 0..120 {
        let k = 1 + (rng.next_u64() % 4) as usize;
        let mut w: Vec<&str> = (0..k)
            .map(|_| vocab[(rng.next_u64() % 8) as usize])
            .collect();
        if k >= 2 {
            w.insert(1, "->");
        }
        names.push(w.join(" "));
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let feats: Vec<f32> = (0..120 * dim).map(|_| rng.gauss() as f32).collect();
    let mut cfg = Config::default_v();
    cfg.zt_norm = zt;
    cfg.mode = mode;
    let model = Model::train(&cfg, &refs, &feats, dim).unwrap();
    let probe: Vec<f32> = (0..rows * dim).map(|_| rng.gauss() as f32).collect();
    let dict = Dictionary::compute(&model, &probe, dim).unwrap();
    (model, dict, probe)
}
