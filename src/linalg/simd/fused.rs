//! The data of the candidates' fused pass over one block of rows: every fused part's
//! T-normed scan of the same candidates, weighted and summed, minus the duration
//! prior, added to the scores' f64 moments and offered to a top-k bound, in one
//! pass over the columns.
//!
//! Why: a block-at-a-time pass that scores each part into a buffer, fuses the
//! buffers with the prior in f64, adds the moments and screens the block with two
//! more passes over it spends, on a CPU without AVX-512, as much on those extra
//! passes as on the scans themselves. [`FusedBlock::score_one`] defines the
//! score (the operations of `fuse_block` over `score_into`'s scores, in the
//! same order), so every instruction set's version gives the same bits, the
//! same moments and the same top k.

use super::PenaltyPrior;
use super::scan::ColumnScan;

/// One part of a fused block.
#[derive(Debug, Clone, Copy)]
pub struct BlockPart<'s, 'a> {
    /// Weight of the part in the sum.
    pub weight: f32,
    /// The part's query bound to its dictionary.
    pub scan: &'s ColumnScan<'a>,
    /// The part's row of the block's first row (the block's rows are consecutive
    /// in every part).
    pub first: usize,
}

/// Where the fused pass offers its rows: a top-k collector with an entry bound.
pub trait BlockSink {
    /// The [`super::ordered_f32`] a row's score must exceed to enter (`None`: every
    /// row enters). It may rise after [`BlockSink::enter`].
    fn bound(&self) -> Option<u32>;
    /// Row `row` enters with `score` (rows arrive in ascending order).
    fn enter(&mut self, row: u32, score: f32);
    /// A row whose score has this [`super::ordered_f32`] was turned away.
    fn reject(&mut self, ordered: u32);
}

/// One block of the fused pass: ranked rows `first..first + len`.
#[derive(Debug, Clone, Copy)]
pub struct FusedBlock<'p, 's, 'a> {
    /// The parts, summed in this order.
    pub parts: &'p [BlockPart<'s, 'a>],
    /// `false`: the first part's score alone (no sum, no prior).
    pub fused: bool,
    /// The duration prior (only when `fused`).
    pub prior: Option<PenaltyPrior>,
    /// Each row's ln seconds (at least `len` values when there is a prior).
    pub ln: &'p [f32],
    /// Ranked row of the block's first row: the moments' lane of block row `i` is
    /// `(first + i) % 8`.
    pub first: usize,
    /// Rows in the block.
    pub len: usize,
}

impl<'p, 's, 'a> FusedBlock<'p, 's, 'a> {
    /// Block rows `from..to` (`from <= to <= len`) as a block of their own, its
    /// parts written to `parts`.
    pub fn rows<'q>(
        &self,
        from: usize,
        to: usize,
        parts: &'q mut Vec<BlockPart<'s, 'a>>,
    ) -> FusedBlock<'q, 's, 'a>
    where
        'p: 'q,
    {
        parts.clear();
        parts.extend(self.parts.iter().map(|p| BlockPart {
            first: p.first + from,
            ..*p
        }));
        FusedBlock {
            parts,
            fused: self.fused,
            prior: self.prior,
            ln: if self.ln.len() >= to {
                &self.ln[from..to]
            } else {
                &[]
            },
            first: self.first + from,
            len: to - from,
        }
    }
}

impl FusedBlock<'_, '_, '_> {
    /// The score of block row `i`, scalar: the definition every version follows.
    #[inline(always)]
    pub fn score_one(&self, i: usize) -> f32 {
        if !self.fused {
            return self.parts[0].scan.score_one(self.parts[0].first + i);
        }
        let mut t = 0.0f32;
        for p in self.parts {
            t += p.weight * p.scan.score_one(p.first + i);
        }
        if let Some(p) = self.prior {
            t -= p.strength * p.penalty(self.ln[i]);
        }
        t
    }

    /// Whether every column, statistic and ln second the block reads is there.
    pub(super) fn in_range(&self) -> bool {
        let end = |p: &BlockPart<'_, '_>| p.first + self.len;
        !self.parts.is_empty()
            && self.parts.iter().all(|p| {
                p.scan.cols.iter().all(|c| c.len() >= end(p))
                    && p.scan
                        .zt
                        .as_ref()
                        .is_none_or(|z| z.mean.len() >= end(p) && z.m2.len() >= end(p))
            })
            && (self.prior.is_none() || !self.fused || self.ln.len() >= self.len)
    }
}

/// Offers row `row` to `sink`: it enters unless its score is at or below the bound.
#[inline(always)]
pub(super) fn offer<S: BlockSink>(sink: &mut S, row: u32, score: f32) {
    let o = super::ordered_f32(score);
    match sink.bound() {
        Some(b) if o <= b => sink.reject(o),
        _ => sink.enter(row, score),
    }
}
