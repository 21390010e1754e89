//! AVX2 (with FMA) versions of every kernel: the portable loops of `scalar.rs`
//! recompiled for 256-bit vectors, and explicit intrinsics where the compiler's own
//! vectorisation was poor. Callers must have checked that the CPU has AVX2 and FMA
//! (`Isa::usable`).

use super::scalar;
use super::scan::{ColumnScan, TopSink};

/// [`scalar::any_non_finite`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn any_non_finite(v: &[f32]) -> bool {
    scalar::any_non_finite(v)
}

/// [`scalar::norm2_f64`] for 256-bit vectors (same lanes, same sums).
#[target_feature(enable = "avx2,fma")]
pub(super) fn norm2_f64(v: &[f32]) -> f64 {
    scalar::norm2_f64(v)
}

/// [`scalar::pack_lhs_tiles`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn pack_lhs_tiles(
    a: &[f32],
    n: usize,
    lda: usize,
    k: usize,
    kp: usize,
    dst: &mut [u16],
    sumsq: &mut [f64],
) {
    scalar::pack_lhs_tiles(a, n, lda, k, kp, dst, sumsq)
}

/// [`scalar::scan`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    scalar::scan(k, from, to, top)
}

/// `y = sum w * row` with explicit 8-float vectors (the compiler otherwise vectorises
/// across `list` with gathers), 64 floats per pass over the rows, fused multiply-add.
/// The caller checked `y.len() % 16 == 0` and every `o + y.len() <= table.len()`.
#[target_feature(enable = "avx2,fma")]
#[allow(unused_assignments)] // the last block's `i +=` is never read
pub(super) fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    use std::arch::x86_64::*;
    let m = y.len();
    let base = table.as_ptr();
    let mut i = 0;
    macro_rules! block {
        ($b:literal) => {{
            let mut acc = [_mm256_setzero_ps(); $b];
            for &(w, o) in list {
                let wv = _mm256_set1_ps(w);
                for (b, a) in acc.iter_mut().enumerate() {
                    // SAFETY: o + i + 8 (b + 1) <= o + m <= table.len() (checked by the caller).
                    let r = unsafe { _mm256_loadu_ps(base.add(o + i + 8 * b)) };
                    *a = _mm256_fmadd_ps(wv, r, *a);
                }
            }
            for (b, a) in acc.iter().enumerate() {
                // SAFETY: i + 8 (b + 1) <= m = y.len().
                unsafe { _mm256_storeu_ps(y.as_mut_ptr().add(i + 8 * b), *a) };
            }
            i += 8 * $b;
        }};
    }
    while i + 64 <= m {
        block!(8);
    }
    while i + 16 <= m {
        block!(2);
    }
}
