//! The ranking of a query by example, in one place: `search --like` (a stored
//! motion or a clip file), the page's "more like this" and eval's qbe protocols
//! all rank through [`rank_like_rank`], so the shipped ranking is the one measured.
//!
//! Two stages: the compact scan ([`CompactTable::search`]) over the rows a caller
//! allows, then its first hits re-ordered with their DTW cost to the example
//! ([`refine`]); the scan's other hits follow with keys below the refined ones
//! ([`keys_past_refined`]), so one ranking's keys never rise.

use super::IndexError;
use super::like::CompactTable;
use super::query::RowFilter;
use super::refine::{Refine, keys_past_refined, refine};

/// How many of the scan's hits DTW re-orders, and how.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Refining {
    /// The order of the refined hits.
    pub how: Refine,
    /// The scan's first hits that are refined (the rest keep the scan's order).
    pub top: usize,
}

/// The best `fetch` rows of `filter` for the compact query `w` (from
/// [`CompactTable::query`]) as (row, key), highest key first: with `refining`,
/// the scan's first `refining.top` hits re-ordered with their DTW costs to the
/// example, which `costs(rows)` gives (one cost per row asked, lower is closer;
/// a caller may cache them across calls), then the rest of the scan; without, the
/// scan's order and scores.
pub fn rank_like_rank<E: From<IndexError>>(
    table: &CompactTable,
    w: &[f32],
    fetch: usize,
    filter: &RowFilter,
    refining: Option<Refining>,
    costs: impl FnOnce(&[usize]) -> Result<Vec<f64>, E>,
) -> Result<Vec<(usize, f64)>, E> {
    let found = table.search(w, fetch, filter)?;
    let Some(Refining { how, top }) = refining else {
        return Ok(found
            .iter()
            .map(|h| (h.row as usize, h.score as f64))
            .collect());
    };
    let n = found.len().min(top);
    let rows: Vec<usize> = found[..n].iter().map(|h| h.row as usize).collect();
    let cost = costs(&rows)?;
    if cost.len() != n {
        return Err(IndexError::Costs {
            got: cost.len(),
            rows: n,
        }
        .into());
    }
    let scored: Vec<(f32, f64)> = found[..n].iter().map(|h| h.score).zip(cost).collect();
    let keys = refine(&scored, how);
    let rest: Vec<f32> = found[n..].iter().map(|h| h.score).collect();
    let past = keys_past_refined(&scored, &keys, &rest);
    Ok(keys
        .iter()
        .map(|&(i, k)| (rows[i], k))
        .chain(found[n..].iter().map(|h| h.row as usize).zip(past))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::like::LikeMethod;
    use crate::index::like::tests::random_views;

    #[test]
    fn the_refined_prefix_is_reordered_by_cost_and_the_rest_follows_below_it() {
        let v = random_views(11, 200);
        let table = CompactTable::build(&v).unwrap();
        let w = table.query(v.profile(3), v.shape(3), LikeMethod::Combined);
        let scan: Vec<usize> = table
            .search(&w, 50, &RowFilter::All)
            .unwrap()
            .iter()
            .map(|h| h.row as usize)
            .collect();
        let plain = rank_like_rank::<IndexError>(&table, &w, 50, &RowFilter::All, None, |_| {
            panic!("no refinement asks no costs")
        })
        .unwrap();
        assert_eq!(plain.iter().map(|x| x.0).collect::<Vec<_>>(), scan);
        let refining = Refining {
            how: Refine::Dtw,
            top: 10,
        };
        // The cost is the row number: the refined ten come lowest row first.
        let ranked =
            rank_like_rank::<IndexError>(&table, &w, 50, &RowFilter::All, Some(refining), |rows| {
                Ok(rows.iter().map(|&r| r as f64).collect())
            })
            .unwrap();
        let order: Vec<usize> = ranked.iter().map(|x| x.0).collect();
        let mut want = scan[..10].to_vec();
        want.sort_unstable();
        want.extend_from_slice(&scan[10..]);
        assert_eq!(order, want);
        assert!(ranked.windows(2).all(|p| p[0].1 >= p[1].1), "keys fall");
        let short =
            rank_like_rank::<IndexError>(&table, &w, 50, &RowFilter::All, Some(refining), |_| {
                Ok(vec![0.0])
            });
        assert!(short.is_err(), "a missing cost is an error");
    }
}
