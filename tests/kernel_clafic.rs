//! RBF-kernel CLAFIC through the Nystrom map equals kernel CLAFIC computed directly
//! (the formula of method.md 12, "V + RBF kernel"), and survives a round trip.

use buyofu::index::{Config, Dictionary, IndexError, Model};
use buyofu::subspace::{RbfParams, SubspaceError};
use faer::{Mat, Side};

/// Deterministic pseudo-random rows: `n` rows of `dim` values, clustered by `n % k`.
fn rows(n: usize, dim: usize, k: usize, seed: u64) -> Vec<f32> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 33) as f64 / (1u64 << 31) as f64) as f32 - 0.5
    };
    let centres: Vec<f32> = (0..k * dim).map(|_| 2.0 * next()).collect();
    let mut x = Vec::with_capacity(n * dim);
    for i in 0..n {
        let c = &centres[(i % k) * dim..(i % k + 1) * dim];
        x.extend(c.iter().map(|&v| v + 0.6 * next()));
    }
    x
}

fn unit(v: &[f32]) -> Vec<f64> {
    let n = v.iter().map(|&a| a as f64 * a as f64).sum::<f64>().sqrt();
    v.iter().map(|&a| a as f64 / n).collect()
}

fn d2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[test]
fn the_map_reproduces_the_kernel_between_training_rows() {
    let (n, dim) = (60, 9);
    let x = rows(n, dim, 4, 3);
    let map = RbfParams::default().fit(&x, dim).unwrap();
    assert_eq!(map.m, n);
    let phi = map.map(&x).unwrap();
    let r = map.r;
    let u: Vec<Vec<f64>> = x.chunks_exact(dim).map(unit).collect();
    let mut worst = 0.0f64;
    for a in 0..n {
        for b in 0..n {
            let want = (-map.gamma * d2(&u[a], &u[b])).exp();
            let got: f64 = (0..r)
                .map(|k| phi[a * r + k] as f64 * phi[b * r + k] as f64)
                .sum();
            worst = worst.max((got - want).abs());
        }
    }
    assert!(worst < 1e-3, "kernel error {worst}");
}

/// Direct kernel CLAFIC of one class: `|k(x, members) A_d / sqrt(lambda_d)|^2`, d the
/// smallest with a(d) >= kappa of the members' kernel matrix.
fn direct_scores(members: &[Vec<f64>], probes: &[Vec<f64>], gamma: f64, kappa: f64) -> Vec<f64> {
    let m = members.len();
    let k = Mat::<f64>::from_fn(m, m, |a, b| (-gamma * d2(&members[a], &members[b])).exp());
    let evd = k.self_adjoint_eigen(Side::Lower).unwrap();
    let lam: Vec<f64> = (0..m).rev().map(|i| evd.S().column_vector()[i]).collect();
    let idx: Vec<usize> = (0..m).rev().collect();
    let keep: Vec<usize> = (0..m).filter(|&i| lam[i] > lam[0] * 1e-9).collect();
    let total: f64 = keep.iter().map(|&i| lam[i]).sum();
    let mut cum = 0.0;
    let mut d = keep.len();
    for (c, &i) in keep.iter().enumerate() {
        cum += lam[i];
        if cum / total >= kappa - 1e-12 {
            d = c + 1;
            break;
        }
    }
    probes
        .iter()
        .map(|p| {
            let kx: Vec<f64> = members.iter().map(|q| (-gamma * d2(p, q)).exp()).collect();
            (0..d)
                .map(|c| {
                    let col = idx[c];
                    let proj: f64 = (0..m).map(|a| kx[a] * evd.U()[(a, col)]).sum();
                    proj * proj / lam[c]
                })
                .sum()
        })
        .collect()
}

#[test]
fn kernel_clafic_through_the_map_equals_the_direct_formula() {
    let dim = 11;
    let words = ["walk", "run", "jump", "kick"];
    let n = 48;
    let x = rows(n, dim, 4, 11);
    // Names: two words each, so pairs and words are classes.
    let names: Vec<String> = (0..n)
        .map(|i| format!("{} {}", words[i % 4], words[(i / 4) % 4]))
        .collect();
    let name_refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let config = Config {
        kernel: Some(RbfParams::default()),
        factor_tol: 0.0,
        ..Config::default_v()
    };
    let model = Model::train(&config, &name_refs, &x, dim).unwrap();
    let map = model.kernel().expect("a kernel model");
    let probes_x = rows(15, dim, 5, 99);
    let dict = Dictionary::compute(&model, &probes_x, dim).unwrap();
    let u: Vec<Vec<f64>> = x.chunks_exact(dim).map(unit).collect();
    let probes: Vec<Vec<f64>> = probes_x.chunks_exact(dim).map(unit).collect();
    let tokens: Vec<Vec<&str>> = names.iter().map(|s| s.split(' ').collect()).collect();
    let mut checked = 0;
    for (j, class) in model.classes().iter().enumerate() {
        let key = class.key.to_string();
        let parts: Vec<&str> = key
            .split(['+', ' ', '-'])
            .filter(|s| !s.is_empty())
            .collect();
        let members: Vec<Vec<f64>> = (0..n)
            .filter(|&i| parts.iter().all(|w| tokens[i].contains(w)))
            .map(|i| u[i].clone())
            .collect();
        if members.len() != class.count as usize {
            continue; // a key spelling this test does not parse
        }
        let want = direct_scores(&members, &probes, map.gamma, 0.95);
        for (i, &w) in want.iter().enumerate() {
            let got = dict.column(j)[i] as f64;
            assert!(
                (got - w).abs() < 2e-3,
                "class {key} probe {i}: map {got}, direct {w}"
            );
        }
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} classes checked");
}

#[test]
fn a_kernel_model_survives_a_round_trip() {
    let dim = 8;
    let x = rows(40, dim, 4, 5);
    let names: Vec<String> = (0..40).map(|i| format!("a{} b{}", i % 4, i % 3)).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let config = Config {
        kernel: Some(RbfParams::default()),
        ..Config::default_v()
    };
    let model = Model::train(&config, &refs, &x, dim).unwrap();
    let back = Model::from_bytes(&model.to_bytes()).unwrap();
    assert_eq!(back, model);
    assert_eq!(back.dim(), dim);
    let probe = rows(9, dim, 2, 8);
    assert_eq!(
        Dictionary::compute(&model, &probe, dim).unwrap(),
        Dictionary::compute(&back, &probe, dim).unwrap()
    );
    // Every truncation is an error, never a panic.
    let bytes = model.to_bytes();
    for cut in (0..bytes.len()).step_by(97) {
        assert!(Model::from_bytes(&bytes[..cut]).is_err());
    }
}

#[test]
fn a_non_finite_row_is_named_with_a_kernel() {
    let dim = 6;
    let x = rows(30, dim, 3, 2);
    let names: Vec<String> = (0..30).map(|i| format!("p{} q{}", i % 3, i % 2)).collect();
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let config = Config {
        kernel: Some(RbfParams::default()),
        ..Config::default_v()
    };
    let model = Model::train(&config, &refs, &x, dim).unwrap();
    let mut probe = rows(5, dim, 2, 4);
    probe[3 * dim + 2] = f32::NAN;
    match Dictionary::compute(&model, &probe, dim) {
        Err(IndexError::NonFinite { row: 3 }) => {}
        other => panic!("expected NonFinite row 3, got {other:?}"),
    }
    let mut train = x.clone();
    train[7] = f32::INFINITY;
    assert!(Model::train(&config, &refs, &train, dim).is_err());
    // A zero row has no direction: it scores 0 everywhere, as with linear CLAFIC.
    let z = Dictionary::compute(&model, &vec![0.0; dim], dim).unwrap();
    assert!(z.row(0).unwrap().iter().all(|&v| v == 0.0));
    // Only zero training rows: an error, not a panic.
    assert!(Model::train(&config, &refs, &vec![0.0; 30 * dim], dim).is_err());
}

#[test]
fn bad_kernel_parameters_are_rejected() {
    let x = rows(10, 4, 2, 1);
    for p in [
        RbfParams {
            gscale: 0.0,
            ..Default::default()
        },
        RbfParams {
            max_landmarks: 1,
            ..Default::default()
        },
        RbfParams {
            rel_floor: 1.0,
            ..Default::default()
        },
    ] {
        assert!(matches!(p.fit(&x, 4), Err(SubspaceError::InvalidKernel(_))));
    }
    // Rows all alike still give a map (a constant kernel), and so do mostly
    // duplicated rows (regression: a library of copies failed to train).
    let same = [1.0f32, 2.0, 3.0, 4.0].repeat(5);
    let map = RbfParams::default().fit(&same, 4).unwrap();
    assert_eq!(map.r, 1);
    let mut dup = [1.0f32, 2.0, 3.0, 4.0].repeat(7);
    dup.extend_from_slice(&[4.0, 3.0, 2.0, 1.0, -1.0, 0.5, 2.0, 0.0]);
    let map = RbfParams::default().fit(&dup, 4).unwrap();
    assert!(map.gamma.is_finite() && map.gamma > 0.0);
    // Near-duplicates (distances of f32 rounding) keep their rows' energy (regression:
    // the width followed the rounding and every mapped row was zero).
    let mut near = Vec::new();
    for i in 0..12 {
        near.extend_from_slice(&[1.0f32, 2.0, 3.0 + i as f32 * 1e-6, 4.0]);
    }
    let map = RbfParams::default().fit(&near, 4).unwrap();
    let phi = map.map(&near).unwrap();
    for row in phi.chunks_exact(map.r) {
        let n2: f32 = row.iter().map(|v| v * v).sum();
        assert!(n2 > 0.5, "mapped energy {n2}");
    }
    // Raw scaling with a kernel is a configuration error.
    let config = Config {
        kernel: Some(RbfParams::default()),
        clafic: Config::paper().clafic,
        ..Config::default_v()
    };
    let names = vec!["a b"; 10];
    assert!(Model::train(&config, &names, &x, 4).is_err());
}

/// Regression (landmark spread): above the cap the map takes exactly
/// `min(n, cap)` rows, evenly spread, the first and a late one included; a step
/// of `ceil(n / cap)` rows would keep only 150 landmarks of 300 under a cap of 256.
#[test]
fn a_landmark_cap_takes_exactly_that_many_rows_evenly_spread() {
    let dim = 6;
    let x = rows(300, dim, 3, 11);
    for (cap, want) in [(256, 256), (299, 299), (300, 300), (1024, 300), (7, 7)] {
        let p = RbfParams {
            max_landmarks: cap,
            ..Default::default()
        };
        let map = p.fit(&x, dim).unwrap();
        assert_eq!(map.m, want, "cap {cap}");
        let unit = |r: &[f32]| {
            let n = r.iter().map(|v| v * v).sum::<f32>().sqrt();
            r.iter().map(|v| v / n).collect::<Vec<_>>()
        };
        // The first landmark is the first row; the last is within the last n / m rows.
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-6);
        assert!(close(&map.landmarks[..dim], &unit(&x[..dim])), "cap {cap}");
        let last = &map.landmarks[(want - 1) * dim..want * dim];
        let from = 300 - 300_usize.div_ceil(want);
        assert!(
            (from..300).any(|i| close(last, &unit(&x[i * dim..(i + 1) * dim]))),
            "cap {cap}: the last landmark is not among the last rows"
        );
    }
}
