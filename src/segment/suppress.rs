//! Temporal non-maximum suppression of ranked hits.

/// Keeps hits in rank order, dropping any whose interval agrees (eq 15) with an
/// already kept hit of the same take by more than `threshold`; stops at `k` kept.
/// Input: `(take, start, end)` per hit, best first. Returns the kept indices.
pub fn suppress_overlaps(hits: &[(i64, usize, usize)], threshold: f64, k: usize) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::with_capacity(k.min(hits.len()));
    for (i, h) in hits.iter().enumerate() {
        if kept.len() >= k {
            break;
        }
        let clash = kept.iter().any(|&j| {
            let o = hits[j];
            o.0 == h.0 && super::agreement((o.1, o.2), (h.1, h.2)) > threshold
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
}
