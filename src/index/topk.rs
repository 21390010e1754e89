//! Exact top-k selection.
//!
//! Order: score descending, ties by row ascending; NaN counts as negative infinity. The
//! fast path keeps a buffer of up to 2k candidates and a threshold (the k-th best score
//! at the last compaction); a new score that does not beat the threshold is rejected with
//! one comparison. When rows are pushed in ascending order this equals sorting all
//! candidates and truncating to k (a row equal to the threshold arrives after the
//! threshold's own row, so it loses the tie). Memory: O(k).

use std::cmp::Ordering;

/// Compare (score, row) pairs: better first.
#[inline]
pub fn better(a: &(f32, u32), b: &(f32, u32)) -> Ordering {
    b.0.total_cmp(&a.0).then(a.1.cmp(&b.1))
}

#[inline]
fn clean(s: f32) -> f32 {
    if s.is_nan() { f32::NEG_INFINITY } else { s }
}

/// Bounded top-k collector.
#[derive(Debug, Clone)]
pub struct TopK {
    k: usize,
    buf: Vec<(f32, u32)>,
    threshold: f32,
    full: bool,
}

impl TopK {
    /// Collector for the best `k`.
    pub fn new(k: usize) -> Self {
        Self {
            k,
            // Grows on demand: a huge k costs memory only for rows actually offered.
            buf: Vec::with_capacity(k.clamp(1, 4096).saturating_mul(2)),
            threshold: f32::NEG_INFINITY,
            full: false,
        }
    }

    /// Scores at or below this can be skipped once [`TopK::is_full`] (for pushes in
    /// ascending row order).
    #[inline]
    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// Whether k candidates have been seen and the threshold is in force.
    #[inline]
    pub fn is_full(&self) -> bool {
        self.full
    }

    /// Offer one candidate. Rows should arrive in ascending order (see module docs).
    #[inline]
    pub fn push(&mut self, row: u32, score: f32) {
        if self.k == 0 {
            return;
        }
        let s = clean(score);
        if self.full && s <= self.threshold {
            return;
        }
        self.buf.push((s, row));
        if self.buf.len() >= self.k.saturating_mul(2) {
            self.compact();
        }
    }

    fn compact(&mut self) {
        let k = self.k;
        if self.buf.len() > k {
            self.buf.select_nth_unstable_by(k - 1, better);
            self.buf.truncate(k);
        }
        if self.buf.len() == k {
            self.threshold = self.buf.iter().map(|e| e.0).fold(f32::INFINITY, f32::min);
            self.full = true;
        }
    }

    /// The best k, best first.
    pub fn into_sorted(mut self) -> Vec<(f32, u32)> {
        self.buf.sort_unstable_by(better);
        self.buf.truncate(self.k);
        self.buf
    }
}

/// The scan kernels of `linalg::simd` offer their rows to a [`TopK`].
impl crate::linalg::simd::TopSink for TopK {
    #[inline]
    fn threshold(&self) -> f32 {
        TopK::threshold(self)
    }
    #[inline]
    fn is_full(&self) -> bool {
        TopK::is_full(self)
    }
    #[inline]
    fn push(&mut self, row: u32, score: f32) {
        TopK::push(self, row, score)
    }
}

/// Reference: sort everything, truncate to k.
pub fn sort_truncate(scores: &[(f32, u32)], k: usize) -> Vec<(f32, u32)> {
    let mut v: Vec<(f32, u32)> = scores.iter().map(|&(s, r)| (clean(s), r)).collect();
    v.sort_by(better);
    v.truncate(k);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn equals_sort_and_truncate(scores in proptest::collection::vec(-4i8..4, 0..300), k in 0usize..40, nan_at in proptest::option::of(0usize..300)) {
            let mut v: Vec<(f32, u32)> = scores.iter().enumerate().map(|(i, &s)| (s as f32 * 0.5, i as u32)).collect();
            if let Some(i) = nan_at.filter(|&i| i < v.len()) { v[i].0 = f32::NAN; }
            let mut t = TopK::new(k);
            for &(s, r) in &v { t.push(r, s); }
            let got = t.into_sorted();
            let want = sort_truncate(&v, k);
            prop_assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(&want) {
                prop_assert_eq!(a.1, b.1);
                prop_assert_eq!(a.0.to_bits(), b.0.to_bits());
            }
        }
    }
}
