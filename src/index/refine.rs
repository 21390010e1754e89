//! The refining stage of query by example: the compact scan's best hits
//! re-ordered with their DTW cost to the example ([`crate::features::dtw`]).
//! Which combination ships and how many hits it re-orders were fixed before
//! measuring (docs/query-by-example.md).

/// Hits of the compact scan that DTW re-orders (fixed before measuring).
pub const REFINE_TOP: usize = 100;

/// The refinement the shipped query by example uses (`None`: the scan alone),
/// chosen by the rule of [`crate::index::like::DEFAULT_METHOD`].
pub const DEFAULT_REFINE: Option<Refine> = Some(Refine::Sum);

/// How a refined ranking orders the scan's best hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refine {
    /// By DTW cost alone (lowest first).
    Dtw,
    /// By the sum of the scan score and minus the DTW cost, each standardised
    /// (mean 0, sd 1) over the refined hits.
    Sum,
}

impl Refine {
    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Refine::Dtw => "dtw",
            Refine::Sum => "sum",
        }
    }
}

/// Values standardised to mean 0 and sd 1 over their finite members (sd 1
/// when they are all equal); infinities stay infinite.
pub fn standardised(v: &[f64]) -> Vec<f64> {
    let fin: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = fin.len().max(1) as f64;
    let mean = fin.iter().sum::<f64>() / n;
    let var = fin.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
    v.iter().map(|x| (x - mean) / sd).collect()
}

/// The refined order of `hits` (scan score, DTW cost), the scan's best first:
/// (index into `hits`, key), highest key first. The key is minus the cost
/// ([`Refine::Dtw`]) or the scan score plus minus the cost ([`Refine::Sum`]),
/// each standardised over `hits`. Ties keep the scan order; costs that are not
/// finite go last.
pub fn refine(hits: &[(f32, f64)], how: Refine) -> Vec<(usize, f64)> {
    let cost = standardised(&hits.iter().map(|h| -h.1).collect::<Vec<_>>());
    let key: Vec<f64> = match how {
        Refine::Dtw => cost,
        Refine::Sum => {
            let scan = standardised(&hits.iter().map(|h| h.0 as f64).collect::<Vec<_>>());
            scan.iter().zip(cost).map(|(a, b)| a + b).collect()
        }
    };
    let key: Vec<f64> = key
        .into_iter()
        .map(|k| if k.is_nan() { f64::NEG_INFINITY } else { k })
        .collect();
    let mut order: Vec<usize> = (0..hits.len()).collect();
    order.sort_by(|&a, &b| key[b].total_cmp(&key[a]).then(a.cmp(&b)));
    order.into_iter().map(|i| (i, key[i])).collect()
}

/// Keys for the scan's hits past the refined ones (`rest`: their scan
/// scores, best first), so that one ranking's keys never rise: each gets the
/// lowest finite refined key, lowered by how far its scan score sits below the
/// last refined hit's, in the refined hits' scan-score sd (its DTW term is
/// taken as no better than the worst refined one's).
pub fn keys_past_refined(refined: &[(f32, f64)], keys: &[(usize, f64)], rest: &[f32]) -> Vec<f64> {
    let floor = keys
        .iter()
        .map(|k| k.1)
        .filter(|k| k.is_finite())
        .fold(f64::INFINITY, f64::min);
    let floor = if floor.is_finite() { floor } else { 0.0 };
    let scan: Vec<f64> = refined.iter().map(|h| h.0 as f64).collect();
    let n = scan.len().max(1) as f64;
    let mean = scan.iter().sum::<f64>() / n;
    let var = scan.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
    let last = scan.last().copied().unwrap_or(0.0);
    rest.iter()
        .map(|&s| floor - (last - s as f64).max(0.0) / sd)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refine_orders_by_cost_or_by_the_standardised_sum() {
        // (scan score, DTW cost): the scan prefers 0, DTW prefers 2.
        let hits = [(0.9f32, 0.5), (0.5, 0.4), (0.1, 0.1), (0.8, f64::INFINITY)];
        let order = |v: Vec<(usize, f64)>| v.into_iter().map(|x| x.0).collect::<Vec<_>>();
        assert_eq!(order(refine(&hits, Refine::Dtw)), vec![2, 1, 0, 3]);
        let sum = refine(&hits, Refine::Sum);
        assert_eq!(
            sum.last().map(|x| x.0),
            Some(3),
            "an infinite cost goes last"
        );
        assert!(sum.windows(2).all(|w| w[0].1 >= w[1].1), "keys fall");
        // Equal costs: the scan decides.
        let tie = [(0.2f32, 0.3), (0.7, 0.3)];
        assert_eq!(order(refine(&tie, Refine::Sum)), vec![1, 0]);
        assert_eq!(order(refine(&tie, Refine::Dtw)), vec![0, 1]);
    }

    #[test]
    fn keys_past_the_refined_hits_never_rise() {
        let hits = [(0.9f32, 0.5), (0.8, 0.1), (0.6, 0.3)];
        let keys = refine(&hits, Refine::Sum);
        let rest = keys_past_refined(&hits, &keys, &[0.6, 0.5, 0.1]);
        let low = keys.iter().map(|k| k.1).fold(f64::INFINITY, f64::min);
        assert!(
            rest[0] <= low && rest.windows(2).all(|w| w[0] >= w[1]),
            "{rest:?}"
        );
        assert!(rest[1] < rest[0] && rest[2] < rest[1]);
    }
}
