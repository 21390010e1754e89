//! Retrieval metrics (paper section 5).
//!
//! A ranking is given as relevance flags in rank order (`flags[0]` = best hit).
//! `n_relevant` is |D|, the number of relevant items in the whole collection, which can
//! exceed the relevant flags in a truncated ranking.

/// Average precision (eq 13, non-interpolated over the whole ranking):
/// `AP = (1/|D|) sum_{k: hit k relevant} precision@k`. `None` when |D| = 0.
pub fn average_precision(flags: &[bool], n_relevant: usize) -> Option<f64> {
    if n_relevant == 0 {
        return None;
    }
    let mut hits = 0usize;
    let mut sum = 0.0;
    for (i, &r) in flags.iter().enumerate() {
        if r {
            hits += 1;
            sum += hits as f64 / (i + 1) as f64;
        }
    }
    Some(sum / n_relevant as f64)
}

/// 1-based rank of the first relevant hit.
pub fn first_relevant_rank(flags: &[bool]) -> Option<usize> {
    flags.iter().position(|&r| r).map(|p| p + 1)
}

/// Reciprocal rank (eq 14): 1 / rank of the first relevant hit, 0 when there is none.
pub fn reciprocal_rank(flags: &[bool]) -> f64 {
    first_relevant_rank(flags).map_or(0.0, |r| 1.0 / r as f64)
}

/// R@k: is a relevant item among the top k?
pub fn recall_at(flags: &[bool], k: usize) -> bool {
    flags.iter().take(k).any(|&r| r)
}

/// Median (mean of the two middle values for an even count); `None` when empty or NaN.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

/// Metrics of one query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueryMetrics {
    /// Average precision.
    pub ap: f64,
    /// Reciprocal rank.
    pub rr: f64,
    /// Relevant in top 1 / 5 / 10.
    pub r1: bool,
    /// See `r1`.
    pub r5: bool,
    /// See `r1`.
    pub r10: bool,
    /// 1-based rank of the first relevant hit.
    pub first_rank: Option<usize>,
}

/// All metrics of one ranking; `None` when |D| = 0.
pub fn evaluate(flags: &[bool], n_relevant: usize) -> Option<QueryMetrics> {
    Some(QueryMetrics {
        ap: average_precision(flags, n_relevant)?,
        rr: reciprocal_rank(flags),
        r1: recall_at(flags, 1),
        r5: recall_at(flags, 5),
        r10: recall_at(flags, 10),
        first_rank: first_relevant_rank(flags),
    })
}

/// Means over queries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of queries.
    pub queries: usize,
    /// Mean AP.
    pub map: f64,
    /// Mean RR.
    pub mrr: f64,
    /// Share of queries with a relevant item at rank 1 / within 5 / within 10.
    pub r1: f64,
    /// See `r1`.
    pub r5: f64,
    /// See `r1`.
    pub r10: f64,
    /// Median first-relevant rank over queries that found one.
    pub median_first_rank: Option<f64>,
}

/// Average per-query metrics; `None` for no queries.
pub fn summarize(m: &[QueryMetrics]) -> Option<Summary> {
    if m.is_empty() {
        return None;
    }
    let n = m.len() as f64;
    let mean = |f: &dyn Fn(&QueryMetrics) -> f64| m.iter().map(f).sum::<f64>() / n;
    let ranks: Vec<f64> = m
        .iter()
        .filter_map(|q| q.first_rank.map(|r| r as f64))
        .collect();
    Some(Summary {
        queries: m.len(),
        map: mean(&|q| q.ap),
        mrr: mean(&|q| q.rr),
        r1: mean(&|q| q.r1 as u8 as f64),
        r5: mean(&|q| q.r5 as u8 as f64),
        r10: mean(&|q| q.r10 as u8 as f64),
        median_first_rank: median(&ranks),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        // Relevant at ranks 1, 3, 6; |D| = 4 (one never retrieved).
        let f = [true, false, true, false, false, true];
        // AP = (1/1 + 2/3 + 3/6) / 4 = (1 + 0.6667 + 0.5) / 4 = 0.541667
        let ap = average_precision(&f, 4).unwrap();
        assert!((ap - (1.0 + 2.0 / 3.0 + 0.5) / 4.0).abs() < 1e-12);
        assert_eq!(reciprocal_rank(&f), 1.0);
        let g = [false, false, true];
        assert!((reciprocal_rank(&g) - 1.0 / 3.0).abs() < 1e-12);
        assert!((average_precision(&g, 1).unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert!(!recall_at(&g, 1) && recall_at(&g, 5));
        assert_eq!(reciprocal_rank(&[false, false]), 0.0);
        assert_eq!(average_precision(&[false], 0), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        let s = summarize(&[evaluate(&f, 4).unwrap(), evaluate(&g, 1).unwrap()]).unwrap();
        assert!((s.mrr - (1.0 + 1.0 / 3.0) / 2.0).abs() < 1e-12);
        assert_eq!(s.r1, 0.5);
        assert_eq!(s.median_first_rank, Some(2.0));
    }
}
