//! Every hand-vectorised kernel of the crate, with an explicit instruction set.
//!
//! Why one place: a kernel that picks its instruction set itself (an
//! `is_x86_feature_detected!` at each call site) runs only the best version on
//! the test machine, so on an AVX-512 machine the AVX2 and portable versions
//! would never run in tests. Here each kernel has one version per [`Isa`] in one
//! file per instruction set (`scalar.rs`, `avx2.rs`, `avx512.rs`), a low-level entry
//! `kernel_on(isa, ..)` that runs exactly the version asked for (tests call every
//! instruction set in one process) and the simple call `kernel(..)` that uses
//! [`Isa::active`].
//!
//! [`Isa::active`] is the best instruction set the CPU has, unless the program chose
//! a lower one at start with [`Isa::set_active`] (the command line tool does so from
//! its environment variable `BUYOFU_ISA`: `scalar`, `avx2` or `avx512`; [`Isa::require`]
//! refuses an unknown name or one the CPU lacks). [`super::amx::set_enabled`] is the
//! separate switch of the AMX matrix unit.
//!
//! What each kernel promises across instruction sets (checked by the property tests in
//! `tests/simd_kernels.rs`):
//! - [`any_non_finite`], [`norm2_f64`], [`pack_lhs_tiles`], [`scan`]: bit-identical
//!   (the same per-lane operations; Rust never fuses a multiply and an add by itself).
//! - [`accumulate`]: the vector versions use fused multiply-add, the scalar one does
//!   not, so results differ by rounding: per value by at most
//!   `list.len() * 2^-23 * sum |w| |row|` (twice the textbook bound of either sum);
//!   AVX2 and AVX-512 are bit-identical to each other.

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod fused;
mod scalar;
mod scan;

pub use fused::{BlockPart, BlockSink, FusedBlock};
pub use scan::{ColumnScan, LANES, TNorm, TopSink};

use std::fmt;
use std::sync::OnceLock;

/// The instruction set of the simple kernel calls (see [`Isa::active`]).
static ACTIVE: OnceLock<Isa> = OnceLock::new();
use thiserror::Error;

/// An instruction set a kernel can be compiled for, lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// Portable code (the x86-64 baseline, SSE2, where the compiler vectorises it).
    Scalar,
    /// AVX2 with FMA (256-bit vectors).
    Avx2,
    /// AVX-512 F and BW (512-bit vectors), with AVX2 and FMA.
    Avx512,
}

/// Why an instruction set asked for by name was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum IsaError {
    /// The value names no instruction set.
    #[error("{0:?} is not an instruction set: expected scalar, avx2 or avx512")]
    Unknown(String),
    /// The CPU lacks the instruction set asked for.
    #[error("{isa}: this CPU lacks {needs} (best here: {best})")]
    Unsupported {
        /// Asked for.
        isa: Isa,
        /// The CPU features it needs.
        needs: &'static str,
        /// What the CPU has.
        best: Isa,
    },
}

impl Isa {
    /// Every instruction set, lowest first.
    pub const ALL: [Isa; 3] = [Isa::Scalar, Isa::Avx2, Isa::Avx512];

    /// The lowercase name [`Isa::require`] takes.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// The CPU features this instruction set needs (for messages).
    pub fn needs(self) -> &'static str {
        match self {
            Isa::Scalar => "nothing",
            Isa::Avx2 => "AVX2 and FMA",
            Isa::Avx512 => "AVX-512F, AVX-512BW, AVX2 and FMA",
        }
    }

    /// The instruction set named `s` (as [`Isa::name`] spells it, any case).
    pub fn parse(s: &str) -> Result<Isa, IsaError> {
        Isa::ALL
            .into_iter()
            .find(|i| i.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| IsaError::Unknown(s.to_string()))
    }

    /// Whether this CPU runs it (feature detection is cached by the standard library).
    pub fn supported(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                Isa::Avx2.supported()
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best instruction set this CPU has.
    pub fn detect() -> Isa {
        Isa::ALL
            .into_iter()
            .rev()
            .find(|i| i.supported())
            .unwrap_or(Isa::Scalar)
    }

    /// Every instruction set this CPU has, lowest first (for tests and benchmarks).
    pub fn host() -> Vec<Isa> {
        Isa::ALL.into_iter().filter(|i| i.supported()).collect()
    }

    /// The instruction set named `name`; an error when the name is unknown or the
    /// CPU lacks it.
    pub fn require(name: &str) -> Result<Isa, IsaError> {
        let isa = Isa::parse(name)?;
        if isa.supported() {
            Ok(isa)
        } else {
            Err(IsaError::Unsupported {
                isa,
                needs: isa.needs(),
                best: Isa::detect(),
            })
        }
    }

    /// Makes `isa` the instruction set of the simple kernel calls in this process,
    /// before the first of them runs (a choice made later is refused: kernels that
    /// ran already would disagree with the ones to come). Returns whether it took.
    pub fn set_active(isa: Isa) -> bool {
        ACTIVE.set(isa.usable()).is_ok()
    }

    /// The instruction set the simple kernel calls use in this process: the one
    /// [`Isa::set_active`] chose, else [`Isa::detect`], decided once.
    pub fn active() -> Isa {
        *ACTIVE.get_or_init(Isa::detect)
    }

    /// `self` if the CPU has it, else the best it has below it: what a `_on` entry
    /// runs, so that no instruction the CPU lacks is ever executed. Decided once per
    /// instruction set and process (a hot query calls a kernel per block of rows, and
    /// the feature tests showed as 1 % of its profile).
    #[inline]
    fn usable(self) -> Isa {
        static USABLE: OnceLock<[Isa; 3]> = OnceLock::new();
        USABLE.get_or_init(|| {
            Isa::ALL.map(|isa| {
                Isa::ALL[..=isa as usize]
                    .iter()
                    .rev()
                    .copied()
                    .find(|i| i.supported())
                    .unwrap_or(Isa::Scalar)
            })
        })[self as usize]
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Isa {
    type Err = IsaError;
    fn from_str(s: &str) -> Result<Isa, IsaError> {
        Isa::parse(s)
    }
}

/// The explicit-vector body of `accumulate` for AVX2 and AVX-512 (`$w` floats per
/// vector, the given intrinsics, passes of `$b` vectors, widest first): one pass over
/// the rows per block of `$w * $b` values, fused multiply-add into independent
/// accumulators (the compiler otherwise vectorises across `list` with gathers). The
/// caller checked `y.len() % 16 == 0` and every `o + y.len() <= table.len()`.
#[cfg(target_arch = "x86_64")]
macro_rules! accumulate_vectors {
    ($table:expr, $list:expr, $y:expr, $w:literal,
     $zero:ident, $set1:ident, $load:ident, $fma:ident, $store:ident, [$($b:literal),*]) => {{
        let (table, list, y): (&[f32], &[(f32, usize)], &mut [f32]) = ($table, $list, $y);
        let m = y.len();
        let base = table.as_ptr();
        let mut i = 0;
        $(
            while i + $w * $b <= m {
                let mut acc = [$zero(); $b];
                for &(w, o) in list {
                    let wv = $set1(w);
                    for (b, a) in acc.iter_mut().enumerate() {
                        // SAFETY: o + i + w (b + 1) <= o + m <= table.len() (the caller's check).
                        let r = unsafe { $load(base.add(o + i + $w * b)) };
                        *a = $fma(wv, r, *a);
                    }
                }
                for (b, a) in acc.iter().enumerate() {
                    // SAFETY: i + w (b + 1) <= m = y.len().
                    unsafe { $store(y.as_mut_ptr().add(i + $w * b), *a) };
                }
                i += $w * $b;
            }
        )*
    }};
}
#[cfg(target_arch = "x86_64")]
use accumulate_vectors;

/// Calls the version of `$f` for `$isa` (lowered by [`Isa::usable`] to one the CPU has).
macro_rules! dispatch {
    ($isa:expr, $f:ident($($a:expr),* $(,)?)) => {
        match $isa.usable() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `usable` returned AVX-512 only because the CPU has it.
            Isa::Avx512 => unsafe { avx512::$f($($a),*) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `usable` returned AVX2 only because the CPU has AVX2 and FMA.
            Isa::Avx2 => unsafe { avx2::$f($($a),*) },
            _ => scalar::$f($($a),*),
        }
    };
}

pub use scalar::ordered_f32;

/// The largest [`ordered_f32`] of `v`, 0 when it is empty (the same on every
/// [`Isa`]): one pass that tells whether any score of a block beats a bound.
pub fn max_ordered(v: &[f32]) -> u32 {
    max_ordered_on(Isa::active(), v)
}

/// [`max_ordered`] on the given instruction set.
pub fn max_ordered_on(isa: Isa, v: &[f32]) -> u32 {
    dispatch!(isa, max_ordered(v))
}

/// True when some value of `v` is NaN or infinite (bit-identical on every [`Isa`]).
pub fn any_non_finite(v: &[f32]) -> bool {
    any_non_finite_on(Isa::active(), v)
}

/// [`any_non_finite`] on the given instruction set.
pub fn any_non_finite_on(isa: Isa, v: &[f32]) -> bool {
    dispatch!(isa, any_non_finite(v))
}

/// `sum v^2` in f64, eight independent lanes (bit-identical on every [`Isa`]).
pub fn norm2_f64(v: &[f32]) -> f64 {
    norm2_f64_on(Isa::active(), v)
}

/// [`norm2_f64`] on the given instruction set.
pub fn norm2_f64_on(isa: Isa, v: &[f32]) -> f64 {
    dispatch!(isa, norm2_f64(v))
}

/// `y = sum_(w, o) w * table[o..o + y.len()]` over `list`, in list order. The vector
/// versions fuse each multiply-add (see the module docs for the tolerance).
///
/// Panics if `y.len()` is not a multiple of 16 or an offset runs past `table` (the
/// callers own these shapes: this is not an input-validation boundary).
pub fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    accumulate_on(Isa::active(), table, list, y)
}

/// [`accumulate`] on the given instruction set.
pub fn accumulate_on(isa: Isa, table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    assert!(
        y.len().is_multiple_of(16),
        "row width must be whole vectors"
    );
    assert!(
        list.iter().all(|&(_, o)| o + y.len() <= table.len()),
        "table offsets out of range"
    );
    dispatch!(isa, accumulate(table, list, y))
}

/// The rows [`pack_lhs_tiles`] packs: `n` rows of `a` (row-major, stride `lda`), `k`
/// used values each, padded to `kp` (k rounded up to 32).
#[derive(Debug, Clone, Copy)]
pub struct TileRows<'a> {
    /// The matrix.
    pub a: &'a [f32],
    /// Rows.
    pub n: usize,
    /// Row stride (`>= k`).
    pub lda: usize,
    /// Used values per row.
    pub k: usize,
    /// `k` rounded up to a multiple of 32.
    pub kp: usize,
}

/// Packs `rows` as the AMX tile product's left operand `[A_hi | A_lo]` (bf16 parts,
/// see [`super::bf16::split`]), tile-major: row tile `rt`, chunk `q` (`c1 = kp / 32`
/// chunks of hi, then `c1` of lo), then the tile's 16 rows of 32 bf16, at
/// `dst[((rt * 2 c1 + q) * 16 + r) * 32 ..]`. Values past k and rows past n (up to
/// `dst.len() / (2 kp)`) are zero. `sumsq[i]` gets row i's sum of squares in f64 (the
/// same pass, so the caller need not read the rows again for norms or a finiteness
/// check: a sum of squared finite f32 values cannot overflow f64). Bit-identical on
/// every [`Isa`].
pub fn pack_lhs_tiles(rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    pack_lhs_tiles_on(Isa::active(), rows, dst, sumsq)
}

/// [`pack_lhs_tiles`] on the given instruction set.
pub fn pack_lhs_tiles_on(isa: Isa, rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    dispatch!(isa, pack_lhs_tiles(rows, dst, sumsq))
}

/// The duration prior of [`fuse_block`]: a score loses `strength x z^2 / 2`,
/// `z = (ln seconds - mean) / sd`, in f32 ([`PenaltyPrior::penalty`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenaltyPrior {
    /// Strength (the fusion's duration prior).
    pub strength: f32,
    /// Mean of ln(seconds).
    pub mean: f64,
    /// Standard deviation of ln(seconds).
    pub sd: f64,
}

impl PenaltyPrior {
    /// `z^2 / 2` of one row's ln seconds, the definition every kernel follows: f32
    /// arithmetic, `z = (ln - mean as f32) * (1 / sd) as f32`, then `(0.5 z) z`.
    /// (In f64 with a division per row it costs a third of the fused pass on a
    /// CPU without AVX-512; the difference is f32 rounding of a term scaled by
    /// the prior's strength.)
    #[inline(always)]
    pub fn penalty(&self, ln: f32) -> f32 {
        let (mean, inv_sd) = self.f32_terms();
        let z = (ln - mean) * inv_sd;
        0.5 * z * z
    }

    /// `(mean as f32, (1 / sd) as f32)`.
    #[inline(always)]
    pub(crate) fn f32_terms(&self) -> (f32, f32) {
        (self.mean as f32, (1.0 / self.sd) as f32)
    }
}

/// A block of fused candidate scores: `out = sum_p w_p b_p` (parts in order,
/// from 0), minus the prior's penalty of each row's `ln` seconds. Every part's
/// buffer, and `ln` when there is a prior, holds at least `out.len()` values.
/// Bit-identical on every [`Isa`].
pub fn fuse_block(
    parts: &[(f32, &[f32])],
    prior: Option<PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    fuse_block_on(Isa::active(), parts, prior, ln, out)
}

/// [`fuse_block`] on the given instruction set.
pub fn fuse_block_on(
    isa: Isa,
    parts: &[(f32, &[f32])],
    prior: Option<PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    assert!(
        parts.iter().all(|p| p.1.len() >= out.len()) && (prior.is_none() || ln.len() >= out.len()),
        "fuse_block: a buffer shorter than the block"
    );
    dispatch!(isa, fuse_block(parts, prior, ln, out))
}

/// Adds the scores of rows `first..first + scores.len()` to eight f64 lanes
/// (row `r` to lane `r % 8`, each lane in row order): the same rows give the
/// same lane sums however they are split. Bit-identical on every [`Isa`].
pub fn moments8(first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    moments8_on(Isa::active(), first, scores, sum, sq)
}

/// [`moments8`] on the given instruction set.
pub fn moments8_on(isa: Isa, first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    dispatch!(isa, moments8(first, scores, sum, sq))
}

/// One block of the candidates' fused pass ([`FusedBlock`]): every row's score
/// ([`FusedBlock::score_one`]) added to lane `row % 8` of the moments `sum` and
/// `sq` (as [`moments8`] adds them) and offered to `sink` in ascending row order
/// (it enters unless its [`ordered_f32`] is at or below [`BlockSink::bound`]). The
/// same scores, moments, entries and best rejected score on every [`Isa`].
///
/// Panics if a part's columns or statistics, or the ln seconds the prior needs, are
/// shorter than the block.
pub fn fused_block<S: BlockSink>(
    b: &FusedBlock<'_, '_, '_>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    fused_block_on(Isa::active(), b, sum, sq, sink)
}

/// [`fused_block`] on the given instruction set.
pub fn fused_block_on<S: BlockSink>(
    isa: Isa,
    b: &FusedBlock<'_, '_, '_>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    assert!(b.in_range(), "fused_block: a column shorter than the block");
    dispatch!(isa, fused_block(b, sum, sq, sink))
}

/// The scores of rows `from..to` of `k` into `out` (`out.len()` = `to - from`),
/// bit-identical to [`ColumnScan::score_one`] on every [`Isa`]: the fused
/// candidates' ranking reads each part's scores a block at a time.
pub fn score_into(k: &ColumnScan<'_>, from: usize, out: &mut [f32]) {
    score_into_on(Isa::active(), k, from, out)
}

/// [`score_into`] on the given instruction set.
pub fn score_into_on(isa: Isa, k: &ColumnScan<'_>, from: usize, out: &mut [f32]) {
    let to = from + out.len();
    let mut sink = scan::SliceSink { out, base: from };
    scan_on(isa, k, from, to, &mut sink)
}

/// Offers rows `from..to` of `k` to `top` in ascending row order, skipping whole
/// chunks that cannot enter it. Scores are bit-identical to [`ColumnScan::score_one`]
/// on every [`Isa`]; the AVX-512 version of the T-norm scan also skips rows by a
/// bounded estimate, which changes which rows are offered but not the top k.
pub fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    scan_on(Isa::active(), k, from, to, top)
}

/// [`scan`] on the given instruction set.
pub fn scan_on<S: TopSink>(isa: Isa, k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    assert!(
        k.cols.iter().all(|c| c.len() >= to)
            && k.zt
                .as_ref()
                .is_none_or(|z| z.mean.len() >= to && z.m2.len() >= to),
        "scan past the end of a column"
    );
    dispatch!(isa, scan(k, from, to, top))
}
