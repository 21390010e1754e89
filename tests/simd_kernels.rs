//! Every kernel of `buyofu::linalg::simd` on every instruction set this CPU has,
//! against the scalar version in the same process: bit-identical where the module
//! promises it, else within the stated rounding bound. Plus `BUYOFU_ISA` handling.
//! (On a CPU without AVX2 only the scalar version runs; the test says so.)

mod common;

use buyofu::index::TopK;
use buyofu::linalg::bf16::split;
use buyofu::linalg::simd::{
    self, BlockPart, BlockSink, ColumnScan, FusedBlock, Isa, IsaError, PenaltyPrior, TNorm,
    TileRows, accumulate_on, any_non_finite_on, fuse_block_on, fused_block_on, max_ordered_on,
    moments8_on, norm2_f64_on, ordered_f32, pack_lhs_tiles_on, scan_on, score_into_on,
};
use proptest::prelude::*;

/// The instruction sets compared with scalar (every one the host has above it).
fn vector_isas() -> Vec<Isa> {
    let v: Vec<Isa> = Isa::host()
        .into_iter()
        .filter(|&i| i != Isa::Scalar)
        .collect();
    if v.is_empty() {
        eprintln!("simd_kernels: only the scalar version runs on this CPU");
    }
    v
}

/// f32 values from raw bits: every class (normal, subnormal, zero, inf, NaN).
fn any_f32() -> impl Strategy<Value = f32> {
    any::<u32>().prop_map(f32::from_bits)
}

/// Finite f32 values over many magnitudes.
fn finite_f32() -> impl Strategy<Value = f32> {
    (-1.0f32..1.0, -20i32..20).prop_map(|(m, e)| m * 2f32.powi(e))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The fused candidates' block and the moments' lanes: every instruction set
    /// gives the scalar version's bits, and the scalar version is the formula.
    #[test]
    fn fuse_block_and_moments_are_bit_identical_on_every_isa(
        len in 0usize..200,
        nparts in 1usize..4,
        with_prior in any::<bool>(),
        first in 0usize..20,
        seed in any::<u64>(),
    ) {
        let mut rng = buyofu::synth::rng::Rng::new(seed);
        let bufs: Vec<Vec<f32>> = (0..nparts)
            .map(|_| (0..len).map(|_| rng.uniform(-4.0, 4.0) as f32).collect())
            .collect();
        let weights: Vec<f32> = (0..nparts).map(|_| rng.uniform(0.0, 2.0) as f32).collect();
        let ln: Vec<f32> = (0..len).map(|_| rng.uniform(-2.0, 2.0) as f32).collect();
        let prior = with_prior.then(|| PenaltyPrior {
            strength: rng.uniform(0.1, 1.0) as f32,
            mean: rng.uniform(-1.0, 1.0),
            sd: rng.uniform(0.1, 1.0),
        });
        let parts: Vec<(f32, &[f32])> =
            weights.iter().zip(&bufs).map(|(&w, b)| (w, b.as_slice())).collect();
        let run = |isa: Isa| {
            let mut out = vec![f32::NAN; len];
            fuse_block_on(isa, &parts, prior, &ln, &mut out);
            let (mut sum, mut sq) = ([0.0f64; 8], [0.0f64; 8]);
            moments8_on(isa, first, &out, &mut sum, &mut sq);
            (
                out.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                sum.map(f64::to_bits),
                sq.map(f64::to_bits),
            )
        };
        let want: Vec<u32> = (0..len)
            .map(|i| {
                let mut t = 0.0f32;
                for (w, b) in &parts {
                    t += w * b[i];
                }
                if let Some(p) = prior {
                    let z = (ln[i] - p.mean as f32) * (1.0 / p.sd) as f32;
                    t -= p.strength * (0.5 * z * z);
                }
                t.to_bits()
            })
            .collect();
        let scalar = run(Isa::Scalar);
        prop_assert_eq!(&scalar.0, &want);
        let mut lane_sum = [0.0f64; 8];
        for (i, &b) in want.iter().enumerate() {
            lane_sum[(first + i) % 8] += f32::from_bits(b) as f64;
        }
        prop_assert_eq!(scalar.1, lane_sum.map(f64::to_bits));
        for isa in vector_isas() {
            prop_assert_eq!(run(isa), scalar.clone(), "{}", isa);
        }
    }


    #[test]
    fn max_ordered_is_identical_on_every_isa(
        v in proptest::collection::vec(any_f32(), 0..200),
    ) {
        let want = v.iter().fold(0u32, |m, &x| m.max(ordered_f32(x)));
        prop_assert_eq!(max_ordered_on(Isa::Scalar, &v), want);
        for isa in vector_isas() {
            prop_assert_eq!(max_ordered_on(isa, &v), want, "{}", isa);
        }
        // The order is f32::total_cmp's.
        if let Some(best) = v.iter().copied().max_by(|a, b| a.total_cmp(b)) {
            prop_assert_eq!(ordered_f32(best), want);
        }
    }

    #[test]
    fn any_non_finite_is_identical_on_every_isa(
        mut v in proptest::collection::vec(finite_f32(), 0..200),
        bad in proptest::option::of((any::<prop::sample::Index>(), any_f32())),
    ) {
        if let (Some((at, x)), false) = (bad, v.is_empty()) {
            let i = at.index(v.len());
            v[i] = x;
        }
        let want = v.iter().any(|x| !x.is_finite());
        prop_assert_eq!(any_non_finite_on(Isa::Scalar, &v), want);
        for isa in vector_isas() {
            prop_assert_eq!(any_non_finite_on(isa, &v), want, "{}", isa);
        }
    }

    #[test]
    fn norm2_f64_is_bit_identical_on_every_isa(
        v in proptest::collection::vec(finite_f32(), 0..300),
    ) {
        let s = norm2_f64_on(Isa::Scalar, &v);
        let exact: f64 = v.iter().map(|&x| x as f64 * x as f64).sum();
        prop_assert!((s - exact).abs() <= 1e-12 * exact);
        for isa in vector_isas() {
            prop_assert_eq!(norm2_f64_on(isa, &v).to_bits(), s.to_bits(), "{}", isa);
        }
    }

    /// Fused against separate multiply-add: each differs from the exact sum by at most
    /// `len * 2^-24 * sum |w| |r|`, so from each other by twice that. AVX2 and AVX-512
    /// run the same fused operations in the same order: bit-identical.
    #[test]
    fn accumulate_matches_scalar_within_rounding(
        vecs in 1usize..16,
        table in proptest::collection::vec(finite_f32(), 16 * 15 + 400),
        list in proptest::collection::vec((finite_f32(), 0usize..400), 0..40),
    ) {
        let m = 16 * vecs;
        let mut want = vec![0.0f32; m];
        accumulate_on(Isa::Scalar, &table, &list, &mut want);
        let mut bound = vec![0.0f64; m];
        for &(w, o) in &list {
            for (b, &r) in bound.iter_mut().zip(&table[o..o + m]) {
                *b += (w as f64 * r as f64).abs();
            }
        }
        let scale = (list.len().max(1) as f64) * 2f64.powi(-23);
        let mut first: Option<Vec<f32>> = None;
        for isa in vector_isas() {
            let mut got = vec![f32::NAN; m];
            accumulate_on(isa, &table, &list, &mut got);
            for e in 0..m {
                let err = (got[e] as f64 - want[e] as f64).abs();
                prop_assert!(
                    err <= scale * bound[e],
                    "{} value {}: {} vs scalar {} (bound {})", isa, e, got[e], want[e], scale * bound[e]
                );
            }
            match &first {
                None => first = Some(got),
                Some(f) => {
                    let same = f.iter().zip(&got).all(|(a, b)| a.to_bits() == b.to_bits());
                    prop_assert!(same, "{} differs from the other vector version", isa);
                }
            }
        }
    }

    #[test]
    fn pack_lhs_tiles_is_bit_identical_on_every_isa(
        n in 0usize..40,
        k in 1usize..100,
        pad in 0usize..8,
        tiles in 1usize..4,
        seed in any::<u64>(),
    ) {
        let lda = k + pad;
        let kp = k.div_ceil(32) * 32;
        let np = 16 * tiles.max(n.div_ceil(16));
        let mut rng = buyofu::synth::rng::Rng::new(seed);
        let a: Vec<f32> = (0..n * lda).map(|_| rng.uniform(-3.0, 3.0) as f32).collect();
        let pack = |isa: Isa| {
            let mut dst = vec![7u16; np * 2 * kp];
            let mut sumsq = vec![0f64; n];
            pack_lhs_tiles_on(isa, &TileRows { a: &a, n, lda, k, kp }, &mut dst, &mut sumsq);
            (dst, sumsq.iter().map(|s| s.to_bits()).collect::<Vec<_>>())
        };
        let want = pack(Isa::Scalar);
        for isa in vector_isas() {
            prop_assert!(pack(isa) == want, "{} packs differently", isa);
        }
    }

    /// Scores and top k bit-identical to the scalar scan and to a brute-force ranking
    /// of `score_one`, with and without T-norm, from any start row.
    #[test]
    fn scan_is_bit_identical_on_every_isa(
        rows in 0usize..300,
        ncols in 1usize..6,
        cohort in 0usize..6,
        tnorm in any::<bool>(),
        k in 1usize..25,
        from_frac in 0.0f64..0.5,
        seed in any::<u64>(),
    ) {
        let mut rng = buyofu::synth::rng::Rng::new(seed);
        let cols: Vec<Vec<f32>> = (0..ncols)
            .map(|_| (0..rows).map(|_| rng.uniform(0.0, 1.0) as f32).collect())
            .collect();
        let mean: Vec<f32> = (0..rows).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
        let m2: Vec<f32> = (0..rows).map(|_| rng.uniform(0.0, 12.0) as f32).collect();
        let mut draw = |lo: f64, hi: f64| -> Vec<f32> {
            (0..ncols).map(|_| rng.uniform(lo, hi) as f32).collect()
        };
        let (w, alpha, beta, lw) = (draw(0.1, 5.0), draw(0.5, 5.0), draw(-3.0, 0.0), draw(0.1, 5.0));
        let n_cohort = cohort.min(ncols);
        let n = (n_cohort + 4) as f32;
        let np = n - n_cohort as f32;
        let scan_k = ColumnScan {
            cols: cols.iter().map(|c| c.as_slice()).collect(),
            w: w.clone(),
            alpha,
            beta,
            n_cohort,
            inv_nw: 1.0 / ncols as f32,
            lw,
            loff: 0.25,
            zt: tnorm.then(|| TNorm {
                mean: &mean,
                m2: &m2,
                n,
                np,
                inv_np: 1.0 / np,
                sum_w: w.iter().sum(),
                std_floor: 1e-6,
            }),
        };
        let from = (rows as f64 * from_frac) as usize;
        let run = |isa: Isa| {
            let mut top = TopK::new(k);
            scan_on(isa, &scan_k, from, rows, &mut top);
            top.into_sorted()
                .into_iter()
                .map(|(s, r)| (s.to_bits(), r))
                .collect::<Vec<_>>()
        };
        let scores: Vec<(f32, u32)> =
            (from..rows).map(|i| (scan_k.score_one(i), i as u32)).collect();
        let brute: Vec<(u32, u32)> = buyofu::index::topk::sort_truncate(&scores, k)
            .into_iter()
            .map(|(s, r)| (s.to_bits(), r))
            .collect();
        prop_assert_eq!(run(Isa::Scalar), brute.clone());
        for isa in vector_isas() {
            prop_assert_eq!(run(isa), brute.clone(), "{}", isa);
        }
        // Every score of the range, as the fused candidates' ranking reads them.
        let want: Vec<u32> = scores.iter().map(|s| s.0.to_bits()).collect();
        for isa in Isa::host() {
            let mut out = vec![f32::NAN; rows - from];
            score_into_on(isa, &scan_k, from, &mut out);
            let got: Vec<u32> = out.iter().map(|s| s.to_bits()).collect();
            prop_assert_eq!(&got, &want, "score_into on {}", isa);
        }
    }
}

/// A top-k sink for the fused block: its bound rises as rows enter (so a bound
/// changes inside a vector step), and it remembers the best score it turned away.
struct TestTop {
    k: usize,
    kept: Vec<(u32, u32)>,
    rejected: Option<u32>,
    /// A bound that never moves (and no limit on the rows kept).
    fixed: Option<u32>,
}

impl TestTop {
    fn new(k: usize) -> TestTop {
        TestTop {
            k,
            kept: Vec::new(),
            rejected: None,
            fixed: None,
        }
    }
    /// Kept rows best first: (ordered score, row).
    fn sorted(&self) -> Vec<(u32, u32)> {
        let mut v = self.kept.clone();
        v.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        v
    }
}

impl BlockSink for TestTop {
    fn bound(&self) -> Option<u32> {
        if self.fixed.is_some() {
            return self.fixed;
        }
        (self.kept.len() >= self.k).then(|| self.sorted()[self.k - 1].0)
    }
    fn enter(&mut self, row: u32, score: f32) {
        self.kept.push((ordered_f32(score), row));
        if self.fixed.is_none() && self.kept.len() > self.k {
            let v = self.sorted();
            let out = v[self.k];
            self.reject(out.0);
            self.kept = v[..self.k].to_vec();
        }
    }
    fn reject(&mut self, ordered: u32) {
        self.rejected = Some(self.rejected.map_or(ordered, |r| r.max(ordered)));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The fused block (regression for the fused candidates' pass): on every
    /// instruction set the same top k, best rejected score and moments' bits as the
    /// scalar version, which are those of a brute-force ranking of
    /// `FusedBlock::score_one`; with one to three T-normed parts (a part without
    /// T-norm goes row by row), fused or not, with or without the prior, from any
    /// first row (so the moments' lanes start anywhere).
    #[test]
    fn fused_block_equals_a_brute_force_ranking_on_every_isa(
        len in 0usize..400,
        nparts in 1usize..4,
        fused in any::<bool>(),
        with_prior in any::<bool>(),
        linear_part in any::<bool>(),
        first in 0usize..20,
        k in 1usize..30,
        seed in any::<u64>(),
    ) {
        let mut rng = buyofu::synth::rng::Rng::new(seed);
        let rows = first + len + 40;
        fn draw_in(rng: &mut buyofu::synth::rng::Rng, n: usize, lo: f64, hi: f64) -> Vec<f32> {
            (0..n).map(|_| rng.uniform(lo, hi) as f32).collect()
        }
        let mut draw = |n: usize, lo: f64, hi: f64| draw_in(&mut rng, n, lo, hi);
        let cols: Vec<Vec<Vec<f32>>> = (0..nparts).map(|_| (0..2).map(|_| draw(rows, 0.0, 1.0)).collect()).collect();
        let stats: Vec<(Vec<f32>, Vec<f32>)> = (0..nparts).map(|_| (draw(rows, -1.0, 1.0), draw(rows, 0.0, 12.0))).collect();
        let consts: Vec<[Vec<f32>; 4]> = (0..nparts).map(|_| [draw(2, 0.1, 5.0), draw(2, 0.5, 5.0), draw(2, -3.0, 0.0), draw(2, 0.1, 5.0)]).collect();
        let weights = draw(nparts, 0.0, 2.0);
        let ln = draw(len, -2.0, 2.0);
        let offsets: Vec<usize> = (0..nparts).map(|_| (rng.uniform(0.0, 40.0) as usize).min(40)).collect();
        let prior = with_prior.then(|| PenaltyPrior {
            strength: rng.uniform(0.1, 1.0) as f32,
            mean: rng.uniform(-1.0, 1.0),
            sd: rng.uniform(0.1, 1.0),
        });
        let scans: Vec<ColumnScan<'_>> = (0..nparts)
            .map(|p| {
                let [w, alpha, beta, lw] = consts[p].clone();
                let n_cohort = 1;
                let n = 5.0f32;
                ColumnScan {
                    cols: cols[p].iter().map(|c| c.as_slice()).collect(),
                    w: w.clone(),
                    alpha,
                    beta,
                    n_cohort,
                    inv_nw: 0.5,
                    lw,
                    loff: 0.25,
                    zt: (!(linear_part && p == nparts - 1)).then(|| TNorm {
                        mean: &stats[p].0,
                        m2: &stats[p].1,
                        n,
                        np: n - 1.0,
                        inv_np: 1.0 / (n - 1.0),
                        sum_w: w.iter().sum(),
                        std_floor: 1e-6,
                    }),
                }
            })
            .collect();
        let parts: Vec<BlockPart<'_, '_>> = (0..nparts)
            .map(|p| BlockPart { weight: weights[p], scan: &scans[p], first: offsets[p] })
            .collect();
        let block = FusedBlock { parts: &parts, fused, prior, ln: &ln, first, len };
        let run = |isa: Isa| {
            let (mut sum, mut sq) = ([0.0f64; 8], [0.0f64; 8]);
            let mut top = TestTop::new(k);
            fused_block_on(isa, &block, &mut sum, &mut sq, &mut top);
            (top.sorted(), top.rejected, sum.map(f64::to_bits), sq.map(f64::to_bits))
        };
        let scores: Vec<f32> = (0..len).map(|i| block.score_one(i)).collect();
        let mut all: Vec<(u32, u32)> = scores.iter().enumerate().map(|(i, &x)| (ordered_f32(x), (first + i) as u32)).collect();
        all.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let (mut sum, mut sq) = ([0.0f64; 8], [0.0f64; 8]);
        for (i, &x) in scores.iter().enumerate() {
            sum[(first + i) % 8] += x as f64;
            sq[(first + i) % 8] += (x as f64) * (x as f64);
        }
        let want = (
            all[..k.min(len)].to_vec(),
            all.get(k).map(|e| e.0),
            sum.map(f64::to_bits),
            sq.map(f64::to_bits),
        );
        prop_assert_eq!(run(Isa::Scalar), want.clone());
        for isa in vector_isas() {
            prop_assert_eq!(run(isa), want.clone(), "{}", isa);
        }
        // A fixed bound (a middle score): exactly the rows above it enter, and the
        // best of the others is the best rejected.
        if let Some(&(bound, _)) = all.get(len / 2) {
            let fixed = |isa: Isa| {
                let (mut sum, mut sq) = ([0.0f64; 8], [0.0f64; 8]);
                let mut top = TestTop::new(k);
                top.fixed = Some(bound);
                fused_block_on(isa, &block, &mut sum, &mut sq, &mut top);
                (top.sorted(), top.rejected)
            };
            let above: Vec<(u32, u32)> = all.iter().copied().filter(|e| e.0 > bound).collect();
            let best_out = all.iter().map(|e| e.0).filter(|&o| o <= bound).max();
            for isa in Isa::host() {
                prop_assert_eq!(fixed(isa), (above.clone(), best_out), "fixed bound on {}", isa);
            }
        }
    }
}

/// The packing of the tile product's left operand: the scalar split of every value,
/// zero padding past k and past n, and f64 row sums of squares, on every ISA.
#[test]
fn packed_tiles_match_scalar_split_and_pad_with_zeros() {
    let (n, lda, k, kp) = (19, 50, 45, 64);
    let a: Vec<f32> = (0..n * lda)
        .map(|i| (i as f32 * 0.37).cos() * 3.0)
        .collect();
    let np = 32;
    for isa in Isa::host() {
        let mut dst = vec![7u16; np * 2 * kp];
        let mut sumsq = vec![0f64; n];
        pack_lhs_tiles_on(
            isa,
            &TileRows {
                a: &a,
                n,
                lda,
                k,
                kp,
            },
            &mut dst,
            &mut sumsq,
        );
        for (i, &got) in sumsq.iter().enumerate() {
            let want: f64 = a[i * lda..i * lda + k]
                .iter()
                .map(|&v| v as f64 * v as f64)
                .sum();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{isa} row {i}: {got} vs {want}"
            );
        }
        let c1 = kp / 32;
        for i in 0..np {
            for j in 0..kp {
                let (rt, r, q, e) = (i / 16, i % 16, j / 32, j % 32);
                let hi = dst[((rt * 2 * c1 + q) * 16 + r) * 32 + e];
                let lo = dst[((rt * 2 * c1 + c1 + q) * 16 + r) * 32 + e];
                let want = if i < n && j < k {
                    split(a[i * lda + j])
                } else {
                    (0, 0)
                };
                assert_eq!((hi, lo), want, "{isa} row {i} value {j}");
            }
        }
    }
}

#[test]
fn isa_names_parse_and_unknown_names_are_refused() {
    for isa in Isa::ALL {
        assert_eq!(Isa::parse(isa.name()), Ok(isa));
        assert_eq!(isa.name().to_uppercase().parse::<Isa>(), Ok(isa));
    }
    assert_eq!(Isa::parse("sse9"), Err(IsaError::Unknown("sse9".into())));
    assert!(Isa::host().contains(&Isa::Scalar));
    assert!(Isa::detect().supported());
    // Asking a `_on` entry for an instruction set the CPU lacks runs one it has.
    let v = [1.0f32, 2.0, 3.0];
    for isa in Isa::ALL {
        assert_eq!(simd::norm2_f64_on(isa, &v), 14.0);
    }
}

/// `BUYOFU_ISA` end to end: an unknown value, or one the CPU lacks, is a usage error
/// (exit 2) naming the variable; every instruction set the CPU has gives the same
/// search output byte for byte.
#[test]
fn buyofu_isa_is_refused_when_unknown_or_missing_and_searches_agree_otherwise() {
    let dir = tempfile::tempdir().unwrap();
    let names = ["walk left", "raise right", "walk right", "raise left"];
    let db = common::trained_db_named(dir.path(), "base", &names, 40);
    let run = |isa: &str| {
        common::Cli::new()
            .env("BUYOFU_ISA", isa)
            .db(&db)
            .args(["search", "walk left", "--json"])
            .note(isa)
    };
    let err = run("sse9").fails(2);
    assert!(
        err.contains("BUYOFU_ISA") && err.contains("sse9") && err.contains("avx512"),
        "{err}"
    );
    let mut first: Option<String> = None;
    for isa in Isa::ALL {
        if !isa.supported() {
            let err = run(isa.name()).fails(2);
            assert!(err.contains("this CPU lacks"), "{err}");
            continue;
        }
        // Everything but the timings (`took_ms`, `load_ms`).
        let v = run(isa.name()).json();
        let hits = v["hits"].to_string();
        match &first {
            None => first = Some(hits),
            Some(f) => assert_eq!(f, &hits, "{isa}: search hits differ from scalar"),
        }
    }
    let hits = first.unwrap();
    assert!(hits.contains("\"name\":\"walk left\""), "{hits}");
}
