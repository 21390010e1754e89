//! CLAFIC solved in the shared basis of the training rows equals the full
//! eigendecomposition of every class (same d_j, same subspace), on small random cases.

use buyofu::subspace::{ClaficParams, DimRule, FactorSpace, Scaling, Subspace};
use proptest::prelude::*;

/// Rows of a few shared latent directions plus small noise: the structure the shared
/// basis is made for (motions of one library share their poses).
fn library(seed: u64, n: usize, dim: usize, latent: usize, noise: f64) -> Vec<f32> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let dirs: Vec<Vec<f64>> = (0..latent)
        .map(|_| (0..dim).map(|_| next()).collect())
        .collect();
    // Decaying latent scales give a spread of eigenvalues.
    let mut x = Vec::with_capacity(n * dim);
    for _ in 0..n {
        let coef: Vec<f64> = (0..latent)
            .map(|k| next() / (1.0 + k as f64).powf(0.7))
            .collect();
        for e in 0..dim {
            let v: f64 =
                coef.iter().zip(&dirs).map(|(c, d)| c * d[e]).sum::<f64>() + noise * next();
            x.push(v as f32);
        }
    }
    x
}

/// The full spectrum's cumulative contribution a(d) of the exact fit.
fn contribution_at(s: &Subspace, d: usize) -> f64 {
    s.eigenvalues.iter().take(d).sum::<f64>() / s.eigenvalues.iter().sum::<f64>()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn shared_basis_fit_equals_the_full_eigendecomposition(
        seed in any::<u64>(),
        n in 20usize..90,
        dim in 6usize..40,
        latent in 2usize..8,
        kappa in 0.8f64..0.97,
        n_classes in 1usize..6,
    ) {
        let x = library(seed, n, dim, latent, 1e-4);
        // Classes: overlapping strided subsets of the rows, like words shared by names.
        let classes: Vec<Vec<usize>> = (0..n_classes)
            .map(|j| (0..n).filter(|i| (i + j) % (j + 1) == 0 || i % 5 == j).collect())
            .filter(|m: &Vec<usize>| m.len() >= 2)
            .collect();
        prop_assume!(!classes.is_empty());
        let p = ClaficParams::new()
            .rule(DimRule::SmallestAbove)
            .scaling(Scaling::UnitLength)
            .kappa(kappa)
            .check()
            .unwrap();
        let exact = p.fit(&x, dim, &classes).unwrap();
        // Tolerances near the noise level of these rows (per-axis noise 1e-4: a noise
        // direction holds about 1e-8 of the rows' energy): what is tested is the
        // solver, not how much a library may leave out. With 1e-5 / 1e-4 a class can
        // leave out, within the tolerance, a direction of 6e-6 of its energy, and
        // its subspace tilts by 2e-3: the failing case is kept in
        // `factor_space.proptest-regressions`. 1e-7 / 1e-6
        // passed 12,000 random cases; tighter, classes fall back to the exact route.
        let space = FactorSpace { min_rows: 1, global_residual: 1e-7, max_residual: 1e-6 };
        let shared = p.fit_shared(&x, dim, &classes, &space).unwrap();
        prop_assert!(shared.shared.is_some());
        for (j, (e, s)) in exact.iter().zip(&shared.subspaces).enumerate() {
            let d = e.d();
            // The rule is ill-posed where a(d) touches kappa, and the subspace where
            // lambda_d touches lambda_{d+1}: such cases say nothing about the solver.
            prop_assume!(contribution_at(e, d) >= kappa + 2e-3);
            let gap = e.eigenvalues[d - 1] - e.eigenvalues.get(d).copied().unwrap_or(0.0);
            prop_assume!(gap >= 0.02 * e.eigenvalues[0]);
            prop_assert_eq!(s.d(), d, "class {} d", j);
            prop_assert!((s.trace - e.trace).abs() <= 1e-6 * e.trace, "class {} trace {} vs {}", j, s.trace, e.trace);
            let err = max_abs_diff(&s.projector(), &e.projector());
            prop_assert!(err < 1e-3, "class {} projector difference {}", j, err);
        }
        // The shared route must really have been taken for most classes.
        prop_assert!(shared.exact_classes.len() * 2 <= classes.len() + 1);
    }
}

/// Classes too small for the shared basis (the default threshold) are fitted exactly:
/// the result is the exact fit bit for bit.
#[test]
fn small_classes_are_fitted_exactly() {
    let (n, dim) = (60, 30);
    let x = library(3, n, dim, 5, 1e-2);
    let classes = vec![(0..30).collect::<Vec<_>>(), (20..60).collect()];
    let p = ClaficParams::new().check().unwrap();
    let exact = p.fit(&x, dim, &classes).unwrap();
    let shared = p
        .fit_shared(&x, dim, &classes, &FactorSpace::default())
        .unwrap();
    assert!(shared.shared.is_none());
    assert_eq!(shared.subspaces, exact);
}

/// A class with energy outside the shared basis (its own direction, seen by no other
/// row) is detected by its residual and solved exactly.
#[test]
fn a_class_outside_the_shared_basis_falls_back_to_the_exact_route() {
    let (n, dim) = (400, 20);
    let mut x = library(11, n, dim, 3, 0.0);
    // Rows 0..4: a direction of their own, weak against the whole set's energy.
    for i in 0..4 {
        for e in 0..dim {
            x[i * dim + e] = if e == dim - 1 { 1.0 } else { 0.0 };
        }
    }
    let classes = vec![(0..n).collect::<Vec<_>>(), (0..40).collect()];
    let p = ClaficParams::new().check().unwrap();
    let space = FactorSpace {
        min_rows: 1,
        global_residual: 0.02,
        ..FactorSpace::default()
    };
    let shared = p.fit_shared(&x, dim, &classes, &space).unwrap();
    let exact = p.fit(&x, dim, &classes).unwrap();
    assert!(
        shared.exact_classes.contains(&1),
        "{:?}",
        shared.exact_classes
    );
    assert_eq!(shared.subspaces[1], exact[1]);
}
