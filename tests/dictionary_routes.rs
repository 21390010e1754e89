//! Dictionary rows at whole-body sizes (1755 dims, a factor of rank ~100+) against an
//! f64 evaluation of eq 9 from the model's own bases, on both routes in one process:
//! faer's f32 product, and on CPUs with AMX the bf16x3 tile route (`buyofu::linalg`).
//! Each must agree with f64 within 1e-4 of the row's largest similarity, and the
//! default route must be one of them.

use buyofu::index::{Config, Dictionary, IndexError, Model, RowProduct};
use buyofu::subspace::Scaling;
use buyofu::synth::rng::Rng;

#[test]
fn whole_body_sized_rows_match_f64_on_both_routes() {
    let amx = buyofu::linalg::amx::supported();
    if !amx {
        eprintln!("dictionary routes: the AMX tile route is skipped, this CPU or OS lacks AMX");
    }
    let mut rng = Rng::new(5);
    let dim = 1755;
    let vocab = ["aa", "bb", "cc", "dd", "ee", "ff", "gg", "hh", "ii"];
    // Every word adds its own direction, so pair classes have real structure.
    let dirs: Vec<Vec<f64>> = (0..vocab.len())
        .map(|_| (0..dim).map(|_| rng.normal()).collect())
        .collect();
    let mut names = Vec::new();
    let mut x = Vec::new();
    for i in 0..160 {
        let ws = [i % 9, (i / 9) % 9, (i * 4 + 2) % 9];
        names.push(format!(
            "{} {} {}",
            vocab[ws[0]], vocab[ws[1]], vocab[ws[2]]
        ));
        #[allow(clippy::needless_range_loop)]
        for k in 0..dim {
            let v: f64 = ws.iter().map(|&w| dirs[w][k]).sum::<f64>() + 0.7 * rng.normal();
            x.push((v * 0.01) as f32);
        }
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let linear = Config {
        kernel: None,
        ..Config::default_v()
    };
    for cfg in [linear, Config::default_v(), Config::paper()] {
        let model = Model::train(&cfg, &refs, &x, dim).unwrap();
        // Probes: training-like rows (large similarities) and pure noise (small ones),
        // 97 rows so the tile route's 32-row padding is exercised.
        let mut probe: Vec<f32> = x[..60 * dim].to_vec();
        probe.extend((0..37 * dim).map(|_| (rng.normal() * 0.01) as f32));
        let mut routes = vec![(RowProduct::F32, "f32")];
        if amx {
            routes.push((RowProduct::Amx, "AMX bf16x3"));
        } else {
            assert_eq!(
                Dictionary::compute_on(RowProduct::Amx, &model, &probe, dim).unwrap_err(),
                IndexError::Unavailable("the AMX tile product")
            );
        }
        let default = Dictionary::compute(&model, &probe, dim).unwrap();
        let mut default_is_one = false;
        for (product, route) in routes {
            let dict = Dictionary::compute_on(product, &model, &probe, dim).unwrap();
            default_is_one |= dict == default;
            // With the RBF kernel the product runs on the mapped rows, unscaled.
            let worst = match model.kernel() {
                Some(map) => {
                    let phi = map.map(&probe).unwrap();
                    worst_error(&model, false, &phi, model.space_dim(), &dict, route)
                }
                None => {
                    let unit = cfg.clafic.scaling == Scaling::UnitLength;
                    worst_error(&model, unit, &probe, dim, &dict, route)
                }
            };
            eprintln!(
                "{route}: factor rank {:?}, sum d {}: worst error {worst:.2e} of the row maximum",
                model.factor_rank(),
                model.total_d()
            );
        }
        assert!(default_is_one, "the default route matches neither route");
    }
}

/// Largest error of `dict` against f64 eq 9, relative to each row's largest similarity;
/// fails above 1e-4.
fn worst_error(
    model: &Model,
    unit: bool,
    probe: &[f32],
    dim: usize,
    dict: &Dictionary,
    route: &str,
) -> f64 {
    let mut worst = 0.0f64;
    for (i, p) in probe.chunks_exact(dim).enumerate() {
        let n2: f64 = p.iter().map(|&a| a as f64 * a as f64).sum();
        let scale = if unit { 1.0 / n2 } else { 1.0 };
        let want: Vec<f64> = (0..model.classes().len())
            .map(|j| {
                model
                    .class_basis(j)
                    .chunks_exact(dim)
                    .map(|u| {
                        let d: f64 = u.iter().zip(p).map(|(&a, &b)| a as f64 * b as f64).sum();
                        d * d
                    })
                    .sum::<f64>()
                    * scale
            })
            .collect();
        let top = want.iter().cloned().fold(0.0, f64::max);
        for (j, &w) in want.iter().enumerate() {
            let err = (dict.column(j)[i] as f64 - w).abs() / top.max(1e-12);
            worst = worst.max(err);
            assert!(
                err < 1e-4,
                "{route}: row {i} class {j}: {} vs {w} (row max {top})",
                dict.column(j)[i]
            );
        }
    }
    worst
}
