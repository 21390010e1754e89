//! ZT-norm of class similarities (method.md section 12).
//!
//! Z-norm: `z_ij = (S_ij - mean_j) / std_j` with class j's mean and standard deviation over
//! the *training* motions. T-norm: `t_ij = (z_ij - m_i) / s_i`, with `m_i`, `s_i` the mean
//! and (population) standard deviation of the same row's Z-values over every cohort class
//! (>= `min_tnorm_count` training motions) except the query's own classes. The dictionary
//! stores per row the cohort mean and M2 (sum of squared deviations); removing the `o` own
//! values `z_1..z_o` is exact:
//!
//! ```text
//! n' = n - o,  m' = (n m - sum z_k) / n',
//! M2' = M2 - sum (z_k - m)^2 - n' (m' - m)^2,   s' = sqrt(M2' / n').
//! ```
//! Generic motions that sit close to every subspace get a large m' and are pushed down.

/// Smallest T-norm standard deviation used, so a row with constant Z-values stays finite.
pub const T_STD_FLOOR: f64 = 1e-6;

/// Z-normalise one similarity.
pub fn znorm(s: f32, mean: f32, std: f32) -> f64 {
    (s as f64 - mean as f64) / std as f64
}

/// T-norm mean and standard deviation of a row after removing `own` (Z-values of the
/// query's classes that are in the cohort) from a cohort of `n` with `mean` and `m2`.
/// With nothing left (n' = 0) it returns (0, 1), i.e. no T-norm.
pub fn tnorm_excluding(n: usize, mean: f32, m2: f32, own: &[f64]) -> (f64, f64) {
    let o = own.len();
    if o >= n {
        return (0.0, 1.0);
    }
    let np = (n - o) as f64;
    let m = mean as f64;
    let mp = (n as f64 * m - own.iter().sum::<f64>()) / np;
    let m2p = m2 as f64 - own.iter().map(|z| (z - m).powi(2)).sum::<f64>() - np * (mp - m).powi(2);
    let sd = (m2p.max(0.0) / np).sqrt().max(T_STD_FLOOR);
    (mp, sd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exclusion_matches_direct_computation() {
        let z = [0.3f64, -1.2, 2.5, 0.7, 0.1, -0.4, 1.9];
        let n = z.len() as f64;
        let m = z.iter().sum::<f64>() / n;
        let m2 = z.iter().map(|v| (v - m).powi(2)).sum::<f64>();
        let (mp, sp) = tnorm_excluding(z.len(), m as f32, m2 as f32, &[z[2], z[5]]);
        let rest: Vec<f64> = z
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != 2 && *i != 5)
            .map(|(_, v)| *v)
            .collect();
        let rm = rest.iter().sum::<f64>() / rest.len() as f64;
        let rs = (rest.iter().map(|v| (v - rm).powi(2)).sum::<f64>() / rest.len() as f64).sqrt();
        assert!((mp - rm).abs() < 1e-6, "{mp} {rm}");
        assert!((sp - rs).abs() < 1e-6, "{sp} {rs}");
        assert_eq!(tnorm_excluding(2, 0.0, 0.0, &[1.0, 2.0]), (0.0, 1.0));
    }
}
