//! Temporal non-maximum suppression of ranked hits.

/// Keeps hits in rank order, dropping any whose interval agrees (eq 15) with an
/// already kept hit of the same take by more than `threshold`; stops at `k` kept.
/// Input: `(take, start, end)` per hit, best first. Returns the kept indices.
pub fn suppress_overlaps(hits: &[(i64, usize, usize)], threshold: f64, k: usize) -> Vec<usize> {
    let spans: Vec<Option<(i64, usize, usize)>> = hits.iter().copied().map(Some).collect();
    survivors(&spans, Some(threshold), k)
}

/// The suppression every ranking applies (word queries and query by example): the
/// first `k` hits, best first, that survive [`suppress_overlaps`] at `threshold`
/// (`None`: no suppression, the first `k`). A hit without a span (`None`: a
/// labelled motion) is never suppressed and suppresses nothing. Returns the kept
/// indices.
pub fn survivors(
    hits: &[Option<(i64, usize, usize)>],
    threshold: Option<f64>,
    k: usize,
) -> Vec<usize> {
    let Some(threshold) = threshold else {
        return (0..hits.len().min(k)).collect();
    };
    let mut kept: Vec<usize> = Vec::with_capacity(k.min(hits.len()));
    for (i, h) in hits.iter().enumerate() {
        if kept.len() >= k {
            break;
        }
        let clash = h.is_some_and(|h| {
            kept.iter().any(|&j| {
                hits[j].is_some_and(|o| {
                    o.0 == h.0 && super::agreement((o.1, o.2), (h.1, h.2)) > threshold
                })
            })
        });
        if !clash {
            kept.push(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_copies_are_dropped() {
        let hits = [
            (1, 0, 100),
            (1, 2, 98),
            (2, 0, 100),
            (1, 200, 300),
            (1, 0, 20),
        ];
        assert_eq!(suppress_overlaps(&hits, 0.5, 10), vec![0, 2, 3, 4]);
        assert_eq!(suppress_overlaps(&hits, 0.5, 2), vec![0, 2]);
    }

    #[test]
    fn hits_without_a_span_are_never_suppressed() {
        let hits = [Some((1, 0, 100)), None, Some((1, 2, 98)), None];
        assert_eq!(survivors(&hits, Some(0.5), 10), vec![0, 1, 3]);
        assert_eq!(survivors(&hits, None, 3), vec![0, 1, 2]);
    }
}
