//! AVX-512 versions of every kernel: the portable loops of `scalar.rs` recompiled for
//! 512-bit vectors, and explicit intrinsics where the compiler's own vectorisation is
//! poor. Callers must have checked that the CPU has AVX-512F/BW, AVX2 and FMA
//! (`Isa::usable`).

use super::scalar;
use super::scan::{ColumnScan, TNorm, TopSink};
use super::{TileRows, accumulate_vectors};

/// [`scalar::any_non_finite`] for 512-bit vectors.
#[target_feature(enable = "avx512f")]
pub(super) fn any_non_finite(v: &[f32]) -> bool {
    scalar::any_non_finite(v)
}

/// [`scalar::max_ordered`] for 512-bit vectors.
#[target_feature(enable = "avx512f")]
pub(super) fn max_ordered(v: &[f32]) -> u32 {
    scalar::max_ordered(v)
}

/// [`scalar::norm2_f64`] for 512-bit vectors; eight independent f64 lanes as in the
/// portable loop, no fused multiply-add, so the sums are bit-identical.
#[target_feature(enable = "avx512f")]
pub(super) fn norm2_f64(v: &[f32]) -> f64 {
    scalar::norm2_f64(v)
}

/// [`scalar::pack_lhs_tiles`] for 512-bit vectors.
#[target_feature(enable = "avx512f,avx512bw")]
pub(super) fn pack_lhs_tiles(rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    scalar::pack_lhs_tiles(rows, dst, sumsq)
}

/// The scan: explicit vectors for the T-norm path, the portable chunks otherwise.
///
/// # Safety
/// The CPU has AVX-512F, AVX2 and FMA; every column (and T-norm statistic) holds at
/// least `to` values.
pub(super) unsafe fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    match &k.zt {
        // SAFETY: the caller's contract.
        Some(zt) => unsafe { scan_zt(k, zt, from, to, top) },
        // SAFETY: the caller's contract.
        None => unsafe { scan_linear(k, from, to, top) },
    }
}

/// [`scalar::scan`] for 512-bit vectors.
#[target_feature(enable = "avx512f,avx2,fma")]
fn scan_linear<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    scalar::scan(k, from, to, top)
}

/// The T-norm scan with explicit vectors: 32 rows per step with every accumulator in a
/// register (the array-based portable chunk spilled its accumulators to the stack on
/// every column). Same operations in the same order as [`ColumnScan::score_one`]
/// (separate multiply and add, IEEE sqrt and division, and `max` that maps NaN to the
/// other operand like `f32::max`), so scores are identical.
///
/// # Safety
/// Every column, `zt.mean` and `zt.m2` hold at least `to` values.
#[target_feature(enable = "avx512f")]
unsafe fn scan_zt<S: TopSink>(
    k: &ColumnScan<'_>,
    zt: &TNorm<'_>,
    from: usize,
    to: usize,
    top: &mut S,
) {
    use std::arch::x86_64::*;
    const W: usize = 16;
    let nc = k.n_cohort;
    let cols: Vec<*const f32> = k.cols.iter().map(|c| c.as_ptr()).collect();
    let n = _mm512_set1_ps(zt.n);
    let np = _mm512_set1_ps(zt.np);
    let inv_np = _mm512_set1_ps(zt.inv_np);
    let sum_w = _mm512_set1_ps(zt.sum_w);
    let inv_nw = _mm512_set1_ps(k.inv_nw);
    let zero = _mm512_setzero_ps();
    let floor = _mm512_set1_ps(zt.std_floor as f32);
    // Slightly below floor^2 so that rsqrt never exceeds 1 / floor by more than its error.
    let floor2 = _mm512_set1_ps((zt.std_floor * zt.std_floor) as f32 * (1.0 - 1e-6));
    let margin = _mm512_set1_ps(1.0 / 4096.0);
    let mut buf = [0.0f32; 2 * W];
    let mut i = from;
    while i + 2 * W <= to {
        // SAFETY (all loads below): i + 2W <= to <= every column's length (the contract).
        let (m0, m1, q0, q1) = unsafe {
            (
                _mm512_loadu_ps(zt.mean.as_ptr().add(i)),
                _mm512_loadu_ps(zt.mean.as_ptr().add(i + W)),
                _mm512_loadu_ps(zt.m2.as_ptr().add(i)),
                _mm512_loadu_ps(zt.m2.as_ptr().add(i + W)),
            )
        };
        let (mut wz0, mut wz1, mut sz0, mut sz1, mut sq0, mut sq1) =
            (zero, zero, zero, zero, zero, zero);
        for (j, &c) in cols.iter().enumerate() {
            let (a, b, w) = (
                _mm512_set1_ps(k.alpha[j]),
                _mm512_set1_ps(k.beta[j]),
                _mm512_set1_ps(k.w[j]),
            );
            let (s0, s1) = unsafe { (_mm512_loadu_ps(c.add(i)), _mm512_loadu_ps(c.add(i + W))) };
            let z0 = _mm512_add_ps(_mm512_mul_ps(s0, a), b);
            let z1 = _mm512_add_ps(_mm512_mul_ps(s1, a), b);
            wz0 = _mm512_add_ps(wz0, _mm512_mul_ps(w, z0));
            wz1 = _mm512_add_ps(wz1, _mm512_mul_ps(w, z1));
            if j < nc {
                sz0 = _mm512_add_ps(sz0, z0);
                sz1 = _mm512_add_ps(sz1, z1);
                let d0 = _mm512_sub_ps(z0, m0);
                let d1 = _mm512_sub_ps(z1, m1);
                sq0 = _mm512_add_ps(sq0, _mm512_mul_ps(d0, d0));
                sq1 = _mm512_add_ps(sq1, _mm512_mul_ps(d1, d1));
            }
        }
        // Numerator and variance of the T-norm, exactly as `scan::finish_zt`.
        let parts = |wz: __m512, sz: __m512, sq: __m512, m: __m512, m2: __m512| {
            let mp = _mm512_mul_ps(_mm512_sub_ps(_mm512_mul_ps(n, m), sz), inv_np);
            let dm = _mm512_sub_ps(mp, m);
            let m2p = _mm512_sub_ps(
                _mm512_sub_ps(m2, sq),
                _mm512_mul_ps(np, _mm512_mul_ps(dm, dm)),
            );
            let var = _mm512_max_ps(_mm512_mul_ps(m2p, inv_np), zero);
            let num = _mm512_mul_ps(_mm512_sub_ps(wz, _mm512_mul_ps(mp, sum_w)), inv_nw);
            (num, var)
        };
        let (n0, v0) = parts(wz0, sz0, sq0, m0, q0);
        let (n1, v1) = parts(wz1, sz1, sq1, m1, q1);
        let thr = top.threshold();
        let t = _mm512_set1_ps(thr);
        if top.is_full() {
            // Cheap screen before the exact sqrt and division (about half of the step):
            // `num * rsqrt14(max(var, floor^2))` is within 2^-14 of the exact score, so a
            // lane whose estimate plus a 2^-12 relative margin stays below the threshold
            // cannot enter the top k (NaN lanes compare false, like -inf in `TopK`).
            let screen = |num: __m512, var: __m512| {
                let est = _mm512_mul_ps(num, _mm512_rsqrt14_ps(_mm512_max_ps(var, floor2)));
                let up = _mm512_add_ps(est, _mm512_mul_ps(_mm512_abs_ps(est), margin));
                _mm512_cmp_ps_mask::<_CMP_GE_OQ>(up, t)
            };
            if screen(n0, v0) | screen(n1, v1) == 0 {
                i += 2 * W;
                continue;
            }
        }
        let o0 = _mm512_div_ps(n0, _mm512_max_ps(_mm512_sqrt_ps(v0), floor));
        let o1 = _mm512_div_ps(n1, _mm512_max_ps(_mm512_sqrt_ps(v1), floor));
        let hit = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(o0, t) | _mm512_cmp_ps_mask::<_CMP_GT_OQ>(o1, t);
        if hit != 0 || !top.is_full() {
            // SAFETY: buf holds 2W floats.
            unsafe {
                _mm512_storeu_ps(buf.as_mut_ptr(), o0);
                _mm512_storeu_ps(buf.as_mut_ptr().add(W), o1);
            }
            top.push_run(i as u32, &buf);
        }
        i += 2 * W;
    }
    while i < to {
        top.push(i as u32, k.score_one(i));
        i += 1;
    }
}

/// `y = sum w * row` with explicit 16-float vectors, up to 8 independent accumulators
/// per pass over the rows (see `accumulate_vectors`).
#[target_feature(enable = "avx512f")]
#[allow(unused_assignments)] // the last pass's `i +=` is never read
pub(super) fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    use std::arch::x86_64::*;
    accumulate_vectors!(
        table,
        list,
        y,
        16,
        _mm512_setzero_ps,
        _mm512_set1_ps,
        _mm512_loadu_ps,
        _mm512_fmadd_ps,
        _mm512_storeu_ps,
        [8, 4, 2, 1]
    )
}

/// [`scalar::fuse_block`] for 512-bit vectors.
#[target_feature(enable = "avx512f,avx512bw,avx2,fma")]
pub(super) fn fuse_block(
    parts: &[(f32, &[f32])],
    prior: Option<super::PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    scalar::fuse_block(parts, prior, ln, out)
}

/// [`scalar::moments8`] for 512-bit vectors.
#[target_feature(enable = "avx512f,avx512bw,avx2,fma")]
pub(super) fn moments8(first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    scalar::moments8(first, scores, sum, sq)
}

/// [`super::avx2::fused_block`]: the pass is bound by its loads, and every CPU with
/// AVX-512 has AVX2 and FMA.
///
/// # Safety
/// The CPU has AVX-512 (so AVX2 and FMA); `b` is in range.
pub(super) unsafe fn fused_block<S: super::BlockSink>(
    b: &super::FusedBlock<'_, '_, '_>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    // SAFETY: the caller's contract.
    unsafe { super::avx2::fused_block(b, sum, sq, sink) }
}
