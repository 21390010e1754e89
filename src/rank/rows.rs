//! What the ranking knows of each row besides its dictionary scores.

/// Where a basic motion came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionSource {
    /// Cut by hand (a labels file, a dataset's labels, or a whole labelled take).
    Manual,
    /// A candidate found by automatic segmentation.
    Auto,
}

impl MotionSource {
    /// `manual` or `auto` (the stored and JSON spelling).
    pub fn as_str(self) -> &'static str {
        match self {
            MotionSource::Manual => "manual",
            MotionSource::Auto => "auto",
        }
    }

    /// Parses `manual` / `auto`.
    pub fn from_name(s: &str) -> Option<MotionSource> {
        [MotionSource::Manual, MotionSource::Auto]
            .into_iter()
            .find(|m| m.as_str() == s)
    }
}

impl std::fmt::Display for MotionSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One ranked row: its source, where it lies (suppression compares candidates of
/// one take) and how long it lasts (the duration prior).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowInfo {
    /// Labelled motion or automatic candidate.
    pub source: MotionSource,
    /// The take it lies in: any number (not near `i64::MIN`) equal for the rows
    /// of one take.
    pub take: i64,
    /// First frame.
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
    /// Duration, seconds.
    pub seconds: f64,
}

use crate::index::duration::ln_seconds;

/// Rows a ranking may return.
#[derive(Debug, Clone, Copy, Default)]
pub enum RowSet<'a> {
    /// Every row.
    #[default]
    All,
    /// These rows, strictly ascending.
    Rows(&'a [u32]),
    /// These half-open ranges of rows, ascending and disjoint (a loaded
    /// searcher's filters: a collection's takes, one source).
    Ranges(&'a [std::ops::Range<u32>]),
}

/// What a ranking precomputes of its rows once, for every query over them (a
/// loaded searcher keeps one per part): each source's rows as ascending ranges
/// and each row's natural log duration, so a query over a million candidates
/// neither partitions the rows nor takes a million logarithms.
#[derive(Debug, Clone, Default)]
pub struct RowIndex {
    /// Labelled motions' rows.
    pub manual: Vec<std::ops::Range<u32>>,
    /// Automatic candidates' rows.
    pub auto: Vec<std::ops::Range<u32>>,
    /// `ln(max(seconds, 1e-9))` of each row (the duration prior's argument).
    pub ln_seconds: Vec<f32>,
    /// The rows as runs of one take: run `i` starts at row `take_starts[i]`
    /// (ascending, the first 0) and its rows lie in take `takes[i]`, so the
    /// take of a row is a binary search in a few kilobytes instead of a read
    /// of its [`RowInfo`] (the suppression floor of a ranking looks up the
    /// take of every row that enters its top).
    pub take_starts: Vec<u32>,
    /// The take of each run of `take_starts`.
    pub takes: Vec<i64>,
}

impl RowIndex {
    /// The index of `rows`.
    pub fn new(rows: &[RowInfo]) -> RowIndex {
        let mut ix = RowIndex {
            ln_seconds: rows.iter().map(|r| ln_seconds(r.seconds) as f32).collect(),
            ..RowIndex::default()
        };
        for (r, info) in rows.iter().enumerate() {
            let list = match info.source {
                MotionSource::Manual => &mut ix.manual,
                MotionSource::Auto => &mut ix.auto,
            };
            push_row(list, r as u32);
            if ix.takes.last() != Some(&info.take) {
                ix.take_starts.push(r as u32);
                ix.takes.push(info.take);
            }
        }
        ix
    }

    /// The take of row `row` (`None`: past the rows).
    pub fn take_of(&self, row: u32) -> Option<i64> {
        self.take_run(row).map(|(_, take)| take)
    }

    /// The run of rows of one take that holds row `row`, and that take
    /// (`None`: past the rows).
    pub fn take_run(&self, row: u32) -> Option<(std::ops::Range<u32>, i64)> {
        if row as usize >= self.len() {
            return None;
        }
        let i = self
            .take_starts
            .partition_point(|&s| s <= row)
            .checked_sub(1)?;
        let end = self
            .take_starts
            .get(i + 1)
            .copied()
            .unwrap_or(self.len() as u32);
        Some((self.take_starts[i]..end, *self.takes.get(i)?))
    }

    /// Rows this index was made for.
    pub fn len(&self) -> usize {
        self.ln_seconds.len()
    }

    /// Whether it indexes no row.
    pub fn is_empty(&self) -> bool {
        self.ln_seconds.is_empty()
    }
}

/// Appends row `r` (greater than every row already in `list`) to ranges.
pub(crate) fn push_row(list: &mut Vec<std::ops::Range<u32>>, r: u32) {
    match list.last_mut() {
        Some(last) if last.end == r => last.end = r + 1,
        _ => list.push(r..r + 1),
    }
}

/// The rows in both `a` and `b` (each ascending and disjoint), as ranges.
pub fn intersect_ranges(
    a: &[std::ops::Range<u32>],
    b: &[std::ops::Range<u32>],
) -> Vec<std::ops::Range<u32>> {
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::new();
    while i < a.len() && j < b.len() {
        let lo = a[i].start.max(b[j].start);
        let hi = a[i].end.min(b[j].end);
        if lo < hi {
            out.push(lo..hi);
        }
        if a[i].end < b[j].end {
            i += 1;
        } else {
            j += 1;
        }
    }
    out
}

/// `ranges` sorted by start, overlapping or touching ones joined.
pub fn merge_ranges(mut ranges: Vec<std::ops::Range<u32>>) -> Vec<std::ops::Range<u32>> {
    ranges.sort_by_key(|r| r.start);
    let mut out: Vec<std::ops::Range<u32>> = Vec::with_capacity(ranges.len());
    for r in ranges {
        match out.last_mut() {
            Some(last) if r.start <= last.end => last.end = last.end.max(r.end),
            _ => out.push(r),
        }
    }
    out
}

/// The rows in `a` or `b` (each ascending and disjoint), as ascending ranges.
pub fn union_ranges(
    a: &[std::ops::Range<u32>],
    b: &[std::ops::Range<u32>],
) -> Vec<std::ops::Range<u32>> {
    merge_ranges(a.iter().chain(b).cloned().collect())
}

/// The rows of `a` not in `b` (each ascending and disjoint), as ranges.
pub fn subtract_ranges(
    a: &[std::ops::Range<u32>],
    b: &[std::ops::Range<u32>],
) -> Vec<std::ops::Range<u32>> {
    let mut out = Vec::with_capacity(a.len());
    let mut j = 0;
    for r in a {
        let mut lo = r.start;
        while j < b.len() && b[j].end <= lo {
            j += 1;
        }
        let mut k = j;
        while lo < r.end {
            match b.get(k) {
                Some(x) if x.start < r.end => {
                    if x.start > lo {
                        out.push(lo..x.start);
                    }
                    lo = lo.max(x.end);
                    k += 1;
                }
                _ => {
                    out.push(lo..r.end);
                    break;
                }
            }
        }
    }
    out
}

/// Whether `ranges` are non-empty, ascending, disjoint and end at most at `n`.
pub fn ranges_are_valid(ranges: &[std::ops::Range<u32>], n: usize) -> bool {
    ranges.iter().all(|r| r.start < r.end)
        && ranges.windows(2).all(|w| w[0].end <= w[1].start)
        && ranges.last().is_none_or(|r| r.end as usize <= n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intersection_of_ranges_is_the_rows_in_both() {
        let a = [0..5, 8..12, 20..30];
        let b = [3..9, 11..25];
        let got = intersect_ranges(&a, &b);
        assert_eq!(got, vec![3..5, 8..9, 11..12, 20..25]);
        let rows = |v: &[std::ops::Range<u32>]| v.iter().cloned().flatten().collect::<Vec<_>>();
        let want: Vec<u32> = rows(&a)
            .into_iter()
            .filter(|r| rows(&b).contains(r))
            .collect();
        assert_eq!(rows(&got), want);
        assert!(intersect_ranges(&a, &[]).is_empty());
        assert!(ranges_are_valid(&a, 30) && !ranges_are_valid(&a, 29));
        assert!(!ranges_are_valid(&[0..5, 4..6], 10) && !ranges_are_valid(&[3..3, 4..5], 10));
    }

    /// Union and difference of ranges are those of their rows.
    #[test]
    fn union_and_difference_of_ranges_are_those_of_their_rows() {
        let rows = |v: &[std::ops::Range<u32>]| v.iter().cloned().flatten().collect::<Vec<_>>();
        let a = [0..5, 8..12, 20..30];
        let b = [3..9, 11..25, 29..31];
        let minus: Vec<u32> = rows(&a)
            .into_iter()
            .filter(|r| !rows(&b).contains(r))
            .collect();
        let got = subtract_ranges(&a, &b);
        assert_eq!(rows(&got), minus);
        assert!(ranges_are_valid(&got, 30));
        let c = [5..8, 12..13];
        assert_eq!(union_ranges(&a, &c), vec![0..13, 20..30]);
        assert_eq!(merge_ranges(vec![4..6, 0..2, 1..3]), vec![0..3, 4..6]);
    }

    /// The runs of takes give every row's own take, with runs of one row, a
    /// take that comes back after another, labelled motions and candidates.
    #[test]
    fn take_of_is_each_rows_take() {
        let mut rows = Vec::new();
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for i in 0..3000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let take = if (s >> 60) == 0 {
                (s >> 40) as i64 % 7
            } else {
                i / 37
            };
            rows.push(RowInfo {
                source: if i % 5 == 0 {
                    MotionSource::Manual
                } else {
                    MotionSource::Auto
                },
                take,
                start: 0,
                end: 10,
                seconds: 1.0,
            });
        }
        let ix = RowIndex::new(&rows);
        assert!(ix.take_starts.len() < rows.len() && ix.take_starts.first() == Some(&0));
        for (r, info) in rows.iter().enumerate() {
            assert_eq!(ix.take_of(r as u32), Some(info.take), "row {r}");
            let (run, _) = ix.take_run(r as u32).unwrap();
            assert!(run.contains(&(r as u32)), "row {r}: {run:?}");
            assert!(
                rows[run.start as usize..run.end as usize]
                    .iter()
                    .all(|x| x.take == info.take)
            );
        }
        assert_eq!(ix.take_of(rows.len() as u32), None);
        assert_eq!(RowIndex::new(&[]).take_of(0), None);
    }
}
