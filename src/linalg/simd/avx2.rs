//! AVX2 (with FMA) versions of every kernel: the portable loops of `scalar.rs`
//! recompiled for 256-bit vectors, and explicit intrinsics where the compiler's own
//! vectorisation is poor. Callers must have checked that the CPU has AVX2 and FMA
//! (`Isa::usable`).

use super::fused::{BlockSink, FusedBlock, offer};
use super::scalar;
use super::scan::{ColumnScan, TNorm, TopSink};
use super::{TileRows, accumulate_vectors};

/// [`scalar::any_non_finite`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn any_non_finite(v: &[f32]) -> bool {
    scalar::any_non_finite(v)
}

/// [`scalar::max_ordered`] for 256-bit vectors.
#[target_feature(enable = "avx2")]
pub(super) fn max_ordered(v: &[f32]) -> u32 {
    scalar::max_ordered(v)
}

/// [`scalar::norm2_f64`] for 256-bit vectors (same lanes, same sums).
#[target_feature(enable = "avx2,fma")]
pub(super) fn norm2_f64(v: &[f32]) -> f64 {
    scalar::norm2_f64(v)
}

/// [`scalar::pack_lhs_tiles`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn pack_lhs_tiles(rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    scalar::pack_lhs_tiles(rows, dst, sumsq)
}

/// The scan: explicit vectors for the T-norm path, the portable chunks otherwise.
///
/// # Safety
/// The CPU has AVX2 and FMA; every column (and T-norm statistic) holds at least `to`
/// values.
pub(super) unsafe fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    match &k.zt {
        // SAFETY: the caller's contract.
        Some(zt) => unsafe { scan_zt(k, zt, from, to, top) },
        // SAFETY: the caller's contract.
        None => unsafe { scan_linear(k, from, to, top) },
    }
}

/// [`scalar::scan`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
fn scan_linear<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    scalar::scan(k, from, to, top)
}

/// The broadcast constants of one T-normed scan's arithmetic.
#[derive(Clone, Copy)]
struct ZtConsts {
    n: std::arch::x86_64::__m256,
    np: std::arch::x86_64::__m256,
    inv_np: std::arch::x86_64::__m256,
    sum_w: std::arch::x86_64::__m256,
    inv_nw: std::arch::x86_64::__m256,
    zero: std::arch::x86_64::__m256,
    floor: std::arch::x86_64::__m256,
    /// The first column's Z-norm scale, offset and weight, broadcast (a
    /// one-class query, the usual pair, reads them from registers).
    first: [std::arch::x86_64::__m256; 3],
}

impl ZtConsts {
    #[target_feature(enable = "avx2,fma")]
    fn new(k: &ColumnScan<'_>, zt: &TNorm<'_>) -> ZtConsts {
        use std::arch::x86_64::*;
        ZtConsts {
            n: _mm256_set1_ps(zt.n),
            np: _mm256_set1_ps(zt.np),
            inv_np: _mm256_set1_ps(zt.inv_np),
            sum_w: _mm256_set1_ps(zt.sum_w),
            inv_nw: _mm256_set1_ps(k.inv_nw),
            zero: _mm256_setzero_ps(),
            floor: _mm256_set1_ps(zt.std_floor as f32),
            first: [&k.alpha, &k.beta, &k.w]
                .map(|v| _mm256_set1_ps(v.first().copied().unwrap_or(0.0))),
        }
    }
}

/// The T-norm's numerator and variance of rows `i..i + 16` (two vectors each), the
/// operations of `scan::finish_zt` in its order.
///
/// # Safety
/// Every column, `zt.mean` and `zt.m2` hold at least `i + 16` values.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn zt_num_var(
    k: &ColumnScan<'_>,
    zt: &TNorm<'_>,
    c: &ZtConsts,
    i: usize,
) -> [std::arch::x86_64::__m256; 4] {
    use std::arch::x86_64::*;
    const W: usize = 8;
    let nc = k.n_cohort;
    // SAFETY (all loads below): i + 2W <= every column's length (the contract).
    let (m0, m1) = unsafe {
        (
            _mm256_loadu_ps(zt.mean.as_ptr().add(i)),
            _mm256_loadu_ps(zt.mean.as_ptr().add(i + W)),
        )
    };
    let z = c.zero;
    let (mut wz0, mut wz1, mut sz0, mut sz1, mut sq0, mut sq1) = (z, z, z, z, z, z);
    for (j, col) in k.cols.iter().enumerate() {
        let p = col.as_ptr();
        let (a, b, w) = if j == 0 {
            (c.first[0], c.first[1], c.first[2])
        } else {
            (
                _mm256_set1_ps(k.alpha[j]),
                _mm256_set1_ps(k.beta[j]),
                _mm256_set1_ps(k.w[j]),
            )
        };
        let (s0, s1) = unsafe { (_mm256_loadu_ps(p.add(i)), _mm256_loadu_ps(p.add(i + W))) };
        let z0 = _mm256_add_ps(_mm256_mul_ps(s0, a), b);
        let z1 = _mm256_add_ps(_mm256_mul_ps(s1, a), b);
        wz0 = _mm256_add_ps(wz0, _mm256_mul_ps(w, z0));
        wz1 = _mm256_add_ps(wz1, _mm256_mul_ps(w, z1));
        if j < nc {
            sz0 = _mm256_add_ps(sz0, z0);
            sz1 = _mm256_add_ps(sz1, z1);
            let d0 = _mm256_sub_ps(z0, m0);
            let d1 = _mm256_sub_ps(z1, m1);
            sq0 = _mm256_add_ps(sq0, _mm256_mul_ps(d0, d0));
            sq1 = _mm256_add_ps(sq1, _mm256_mul_ps(d1, d1));
        }
    }
    let (q0, q1) = unsafe {
        (
            _mm256_loadu_ps(zt.m2.as_ptr().add(i)),
            _mm256_loadu_ps(zt.m2.as_ptr().add(i + W)),
        )
    };
    let parts = |wz: __m256, sz: __m256, sq: __m256, m: __m256, m2: __m256| {
        let mp = _mm256_mul_ps(_mm256_sub_ps(_mm256_mul_ps(c.n, m), sz), c.inv_np);
        let dm = _mm256_sub_ps(mp, m);
        let m2p = _mm256_sub_ps(
            _mm256_sub_ps(m2, sq),
            _mm256_mul_ps(c.np, _mm256_mul_ps(dm, dm)),
        );
        let var = _mm256_max_ps(_mm256_mul_ps(m2p, c.inv_np), c.zero);
        let num = _mm256_mul_ps(_mm256_sub_ps(wz, _mm256_mul_ps(mp, c.sum_w)), c.inv_nw);
        (num, var)
    };
    let (n0, v0) = parts(wz0, sz0, sq0, m0, q0);
    let (n1, v1) = parts(wz1, sz1, sq1, m1, q1);
    [n0, v0, n1, v1]
}

/// The exact T-normed score `num / max(sqrt(var), floor)`.
#[target_feature(enable = "avx2,fma")]
#[inline]
fn zt_score(
    c: &ZtConsts,
    num: std::arch::x86_64::__m256,
    var: std::arch::x86_64::__m256,
) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    _mm256_div_ps(num, _mm256_max_ps(_mm256_sqrt_ps(var), c.floor))
}

/// The T-norm scan with explicit 8-float vectors, 16 rows per step with the
/// accumulators in registers (the portable 32-row chunk keeps its three accumulator
/// arrays on the stack and reloads them for every column: on a CPU without AVX-512
/// that loop is 43 % of a hot query). Same operations in the same order as
/// [`ColumnScan::score_one`] (separate multiply and add, IEEE sqrt and division, and
/// `max` that maps NaN to the other operand like `f32::max`), so scores are identical.
///
/// # Safety
/// Every column, `zt.mean` and `zt.m2` hold at least `to` values.
#[target_feature(enable = "avx2,fma")]
unsafe fn scan_zt<S: TopSink>(
    k: &ColumnScan<'_>,
    zt: &TNorm<'_>,
    from: usize,
    to: usize,
    top: &mut S,
) {
    use std::arch::x86_64::*;
    const W: usize = 8;
    let c = ZtConsts::new(k, zt);
    // Slightly below floor^2 so that rsqrt never exceeds 1 / floor by more than its error.
    let floor2 = _mm256_set1_ps((zt.std_floor * zt.std_floor) as f32 * (1.0 - 1e-6));
    // `_mm256_rsqrt_ps` is within 1.5 x 2^-12 of the exact value: a 2^-10 margin covers it.
    let margin = _mm256_set1_ps(1.0 / 1024.0);
    let abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
    let mut buf = [0.0f32; 2 * W];
    let mut i = from;
    while i + 2 * W <= to {
        // SAFETY: i + 2W <= to <= every column's length (the contract).
        let [n0, v0, n1, v1] = unsafe { zt_num_var(k, zt, &c, i) };
        let thr = top.threshold();
        let t = _mm256_set1_ps(thr);
        if top.is_full() {
            // Cheap screen before the exact sqrt and division: `num *
            // rsqrt(max(var, floor^2))` is within 1.5 x 2^-12 of the exact score, so a
            // lane whose estimate plus a 2^-10 relative margin stays below the threshold
            // cannot enter the top k (NaN lanes compare false, like -inf in `TopK`).
            let screen = |num: __m256, var: __m256| {
                let est = _mm256_mul_ps(num, _mm256_rsqrt_ps(_mm256_max_ps(var, floor2)));
                let up = _mm256_add_ps(est, _mm256_mul_ps(_mm256_and_ps(est, abs_mask), margin));
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(up, t))
            };
            if screen(n0, v0) | screen(n1, v1) == 0 {
                i += 2 * W;
                continue;
            }
        }
        let o0 = zt_score(&c, n0, v0);
        let o1 = zt_score(&c, n1, v1);
        let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(o0, t))
            | _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(o1, t));
        if hit != 0 || !top.is_full() {
            // SAFETY: buf holds 2W floats.
            unsafe {
                _mm256_storeu_ps(buf.as_mut_ptr(), o0);
                _mm256_storeu_ps(buf.as_mut_ptr().add(W), o1);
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

/// Parts a fused block handles in vectors (more go row by row).
const MAX_FUSED_PARTS: usize = 4;

/// [`scalar::fused_block`] with every part's T-norm, the sum, the prior, the
/// moments and the entry screen in registers, 16 rows a step; the same operations
/// in the same order (the moments' lanes by row number, entry by
/// the total order of [`super::ordered_f32`], as a signed compare of the flipped
/// bits), so the same scores, moments and top k.
///
/// # Safety
/// The CPU has AVX2 and FMA; `b` is in range (`FusedBlock::in_range`).
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn fused_block<S: BlockSink>(
    b: &FusedBlock<'_, '_, '_>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    use std::arch::x86_64::*;
    const W: usize = 8;
    let np = b.parts.len();
    let nv = if b.fused { np } else { 1 };
    if np > MAX_FUSED_PARTS || b.parts[..nv].iter().any(|p| p.scan.zt.is_none()) {
        return scalar::fused_block(b, sum, sq, sink);
    }
    // Rows before the first multiple of 8 (so that vector lane l is moment lane l).
    let head = ((8 - b.first % 8) % 8).min(b.len);
    scalar::fused_rows(b, 0..head, sum, sq, sink);
    let mut consts = [None; MAX_FUSED_PARTS];
    for (c, p) in consts.iter_mut().zip(&b.parts[..nv]) {
        *c = p.scan.zt.as_ref().map(|zt| ZtConsts::new(p.scan, zt));
    }
    let weights: [__m256; MAX_FUSED_PARTS] =
        std::array::from_fn(|j| _mm256_set1_ps(b.parts.get(j).map_or(0.0, |p| p.weight)));
    let prior = b.prior.filter(|_| b.fused).map(|p| {
        let (mean, inv_sd) = p.f32_terms();
        (
            _mm256_set1_ps(p.strength),
            _mm256_set1_ps(mean),
            _mm256_set1_ps(inv_sd),
        )
    });
    let half = _mm256_set1_ps(0.5);
    // SAFETY: the arrays hold 4 f64 each at offsets 0 and 4.
    let (mut sum_lo, mut sum_hi, mut sq_lo, mut sq_hi) = unsafe {
        (
            _mm256_loadu_pd(sum.as_ptr()),
            _mm256_loadu_pd(sum.as_ptr().add(4)),
            _mm256_loadu_pd(sq.as_ptr()),
            _mm256_loadu_pd(sq.as_ptr().add(4)),
        )
    };
    let sign_flip = _mm256_set1_epi32(0x7fff_ffff);
    let mut rejected_any = false;
    let mut rejected_max = _mm256_set1_epi32(i32::MIN);
    let mut buf = [0.0f32; 2 * W];
    let mut i = head;
    while i + 2 * W <= b.len {
        let (mut f0, mut f1) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        for (j, p) in b.parts[..nv].iter().enumerate() {
            let (Some(zt), Some(c)) = (p.scan.zt.as_ref(), consts[j].as_ref()) else {
                continue;
            };
            // SAFETY: `in_range` (the contract): p.first + i + 16 <= p.first + len.
            let [n0, v0, n1, v1] = unsafe { zt_num_var(p.scan, zt, c, p.first + i) };
            let (s0, s1) = (zt_score(c, n0, v0), zt_score(c, n1, v1));
            if b.fused {
                f0 = _mm256_add_ps(f0, _mm256_mul_ps(weights[j], s0));
                f1 = _mm256_add_ps(f1, _mm256_mul_ps(weights[j], s1));
            } else {
                (f0, f1) = (s0, s1);
            }
        }
        if let Some((strength, mean, inv_sd)) = prior {
            // PenaltyPrior::penalty: z = (ln - mean) * inv_sd, (0.5 z) z, times strength.
            let pen = |l: __m256| {
                let z = _mm256_mul_ps(_mm256_sub_ps(l, mean), inv_sd);
                _mm256_mul_ps(strength, _mm256_mul_ps(_mm256_mul_ps(half, z), z))
            };
            // SAFETY: `in_range`: ln holds at least len values.
            let (l0, l1) = unsafe {
                (
                    _mm256_loadu_ps(b.ln.as_ptr().add(i)),
                    _mm256_loadu_ps(b.ln.as_ptr().add(i + W)),
                )
            };
            f0 = _mm256_sub_ps(f0, pen(l0));
            f1 = _mm256_sub_ps(f1, pen(l1));
        }
        for f in [f0, f1] {
            let lo = _mm256_cvtps_pd(_mm256_castps256_ps128(f));
            let hi = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(f));
            sum_lo = _mm256_add_pd(sum_lo, lo);
            sum_hi = _mm256_add_pd(sum_hi, hi);
            sq_lo = _mm256_add_pd(sq_lo, _mm256_mul_pd(lo, lo));
            sq_hi = _mm256_add_pd(sq_hi, _mm256_mul_pd(hi, hi));
        }
        // ordered_f32(x) ^ 0x8000_0000: the total order as signed integers.
        let key = |f: __m256| {
            let bits = _mm256_castps_si256(f);
            _mm256_xor_si256(
                bits,
                _mm256_and_si256(_mm256_srai_epi32::<31>(bits), sign_flip),
            )
        };
        let (k0, k1) = (key(f0), key(f1));
        let enter = match sink.bound() {
            None => true,
            Some(bound) => {
                let t = _mm256_set1_epi32((bound ^ 0x8000_0000) as i32);
                let gt = _mm256_or_si256(_mm256_cmpgt_epi32(k0, t), _mm256_cmpgt_epi32(k1, t));
                _mm256_movemask_epi8(gt) != 0
            }
        };
        if enter {
            // SAFETY: buf holds 2W floats.
            unsafe {
                _mm256_storeu_ps(buf.as_mut_ptr(), f0);
                _mm256_storeu_ps(buf.as_mut_ptr().add(W), f1);
            }
            for (l, &x) in buf.iter().enumerate() {
                offer(sink, (b.first + i + l) as u32, x);
            }
        } else {
            rejected_any = true;
            rejected_max = _mm256_max_epi32(rejected_max, _mm256_max_epi32(k0, k1));
        }
        i += 2 * W;
    }
    // SAFETY: the arrays hold 4 f64 each at offsets 0 and 4.
    unsafe {
        _mm256_storeu_pd(sum.as_mut_ptr(), sum_lo);
        _mm256_storeu_pd(sum.as_mut_ptr().add(4), sum_hi);
        _mm256_storeu_pd(sq.as_mut_ptr(), sq_lo);
        _mm256_storeu_pd(sq.as_mut_ptr().add(4), sq_hi);
    }
    if rejected_any {
        let mut lanes = [0i32; W];
        // SAFETY: lanes holds W i32.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), rejected_max) };
        let best = lanes.iter().copied().max().unwrap_or(i32::MIN);
        sink.reject(best as u32 ^ 0x8000_0000);
    }
    scalar::fused_rows(b, i..b.len, sum, sq, sink);
}

/// `y = sum w * row` with explicit 8-float vectors, 64 floats per pass over the rows
/// (see `accumulate_vectors`).
#[target_feature(enable = "avx2,fma")]
#[allow(unused_assignments)] // the last pass's `i +=` is never read
pub(super) fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    use std::arch::x86_64::*;
    accumulate_vectors!(
        table,
        list,
        y,
        8,
        _mm256_setzero_ps,
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_fmadd_ps,
        _mm256_storeu_ps,
        [8, 2]
    )
}

/// [`scalar::fuse_block`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn fuse_block(
    parts: &[(f32, &[f32])],
    prior: Option<super::PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    scalar::fuse_block(parts, prior, ln, out)
}

/// [`scalar::moments8`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn moments8(first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    scalar::moments8(first, scores, sum, sq)
}
