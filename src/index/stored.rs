//! How a dictionary is stored: named blobs, one per class column and one per
//! piece of the per-row T-norm statistics.
//!
//! The index owns this encoding. [`Dictionary::to_blobs`] gives every blob
//! under its [`BlobKey`]; [`Dictionary::from_blobs`] rebuilds a dictionary from
//! the blobs [`Dictionary::blob_keys`] names. A store keeps the blobs as opaque
//! bytes under [`BlobKey::code`], per body part, and needs to know nothing of
//! what they hold. A query reads only its own classes' columns plus the
//! statistics; the other columns stay empty, and a query that needs them is
//! refused by [`Dictionary::has_columns`].

use super::IndexError;
use super::dictionary::{Dictionary, RowStats};
use super::model::Model;
use crate::words::ClassMode;

/// The class modes that have T-norm statistics (`ClassMode::code()` 0..3).
const MODES: usize = 3;

/// What one stored blob of a dictionary holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BlobKey {
    /// The similarities of class column `j`: one little-endian f32 per row.
    Column(usize),
    /// The per-row T-norm means of class mode `m` (`ClassMode::code()`): f32 per row.
    StatsMean(usize),
    /// The per-row sums of squared deviations (M2) of mode `m`: f32 per row.
    StatsM2(usize),
    /// The cohort size of mode `m`: one little-endian u64.
    Cohort(usize),
}

impl BlobKey {
    /// The number a store files the blob under: column `j` is `j`; the statistics of
    /// mode `m` take negative numbers, `-1 - 2m` the means, `-2 - 2m` M2 and `-100 - m`
    /// the cohort size (the `dict_columns.col` layout of schema 1).
    pub fn code(self) -> i64 {
        let n = |v: usize| i64::try_from(v).unwrap_or(i64::MAX);
        match self {
            BlobKey::Column(j) => n(j),
            BlobKey::StatsMean(m) => -1 - 2 * n(m),
            BlobKey::StatsM2(m) => -2 - 2 * n(m),
            BlobKey::Cohort(m) => -100 - n(m),
        }
    }

    /// The key filed under `code`; `None` for a number no dictionary writes.
    pub fn from_code(code: i64) -> Option<BlobKey> {
        let mode = |m: i64| usize::try_from(m).ok().filter(|&m| m < MODES);
        match code {
            0.. => usize::try_from(code).ok().map(BlobKey::Column),
            -102..=-100 => mode(-100 - code).map(BlobKey::Cohort),
            -6..=-1 if code % 2 != 0 => mode((-1 - code) / 2).map(BlobKey::StatsMean),
            -6..=-1 => mode((-2 - code) / 2).map(BlobKey::StatsM2),
            _ => None,
        }
    }
}

/// Encodes f32 values little-endian (the column and statistics blobs).
pub fn f32_to_bytes(v: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * 4);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// Decodes little-endian f32 values; `None` when the length is not a multiple of 4.
pub fn f32_from_bytes(b: &[u8]) -> Option<Vec<f32>> {
    if !b.len().is_multiple_of(4) {
        return None;
    }
    Some(
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    )
}

/// A stored blob as the store hands it over: its bytes, or, for a blob of
/// f32 values, the values themselves (read straight into place, one copy of a
/// column instead of two).
#[derive(Debug, Clone, PartialEq)]
pub enum StoredBlob {
    /// Little-endian bytes.
    Bytes(Vec<u8>),
    /// The f32 values the bytes hold.
    Floats(Vec<f32>),
}

impl StoredBlob {
    /// The bytes (f32 values back to little-endian bytes).
    pub fn into_bytes(self) -> Vec<u8> {
        match self {
            StoredBlob::Bytes(b) => b,
            StoredBlob::Floats(v) => f32_to_bytes(&v),
        }
    }
}

/// What a partial load of a dictionary reads: these class columns, and the
/// T-norm statistics of these class modes only (a word query reads one mode's
/// two per-row statistics, not all three modes': at 10^6 rows each is 4 MB).
#[derive(Debug, Clone, Copy)]
pub struct Needed<'a> {
    /// Class columns.
    pub columns: &'a [usize],
    /// Class modes whose statistics are loaded.
    pub modes: &'a [ClassMode],
    /// Class columns (not in `columns`) loaded for the first `prefix_rows`
    /// rows only: a query's rival names' columns, which score the labelled
    /// motions alone, when those all lie in the first rows (at 10^6
    /// candidates, 41 columns of 4 MB read as 40 KB each).
    pub prefix_columns: &'a [usize],
    /// Rows of each `prefix_columns` column loaded.
    pub prefix_rows: usize,
}

impl<'a> Needed<'a> {
    /// These columns and modes' statistics, every row of each.
    pub fn whole(columns: &'a [usize], modes: &'a [ClassMode]) -> Needed<'a> {
        Needed {
            columns,
            modes,
            prefix_columns: &[],
            prefix_rows: 0,
        }
    }
}

/// True when column `j` is to be loaded: listed in `needed` (every column when `None`)
/// and the dictionary has rows (an empty column needs no blob).
fn loads_column(j: usize, rows: usize, needed: Option<Needed<'_>>) -> bool {
    rows > 0 && needed.is_none_or(|s| s.columns.contains(&j))
}

/// The rows of column `j` to load when it is a prefix column of `needed`.
fn prefix_of(j: usize, rows: usize, needed: Option<Needed<'_>>) -> Option<usize> {
    let s = needed?;
    (rows > 0 && s.prefix_columns.contains(&j)).then_some(s.prefix_rows.min(rows))
}

/// True when mode `m`'s statistics are to be loaded.
fn loads_mode(m: usize, needed: Option<Needed<'_>>) -> bool {
    needed.is_none_or(|s| s.modes.iter().any(|c| c.code() as usize == m))
}

impl Dictionary {
    /// Every blob of the dictionary: each class column, then each mode's means, M2
    /// and cohort size. A dictionary loaded with only some columns gives its empty
    /// columns as empty blobs (store only whole dictionaries).
    pub fn to_blobs(&self) -> Vec<(BlobKey, Vec<u8>)> {
        let mut out: Vec<(BlobKey, Vec<u8>)> = self
            .columns
            .iter()
            .enumerate()
            .map(|(j, c)| (BlobKey::Column(j), f32_to_bytes(c)))
            .collect();
        for (m, s) in self.stats.iter().enumerate() {
            out.push((BlobKey::StatsMean(m), f32_to_bytes(&s.mean)));
            out.push((BlobKey::StatsM2(m), f32_to_bytes(&s.m2)));
            out.push((BlobKey::Cohort(m), (s.cohort as u64).to_le_bytes().to_vec()));
        }
        out
    }

    /// The blobs of a dictionary of `model` that hold one value per row, with
    /// their bytes per row (4 for a column or a mode's statistics, 0 for the
    /// statistics of a mode with an empty cohort): [`Dictionary::to_blobs`]
    /// less [`Dictionary::fixed_blobs`], for writing a dictionary in pieces.
    pub fn row_blob_sizes(model: &Model) -> Vec<(BlobKey, usize)> {
        let mut out: Vec<(BlobKey, usize)> = (0..model.classes().len())
            .map(|j| (BlobKey::Column(j), 4))
            .collect();
        for m in 0..MODES {
            let per_row = if model.cohorts[m].is_empty() { 0 } else { 4 };
            out.push((BlobKey::StatsMean(m), per_row));
            out.push((BlobKey::StatsM2(m), per_row));
        }
        out
    }

    /// The blobs of a dictionary of `model` that do not depend on its rows (each
    /// mode's cohort size).
    pub fn fixed_blobs(model: &Model) -> Vec<(BlobKey, Vec<u8>)> {
        (0..MODES)
            .map(|m| {
                (
                    BlobKey::Cohort(m),
                    (model.cohorts[m].len() as u64).to_le_bytes().to_vec(),
                )
            })
            .collect()
    }

    /// This dictionary's per-row blobs ([`Dictionary::row_blob_sizes`]'s keys,
    /// in that order): the piece of a larger dictionary these rows fill.
    pub fn row_pieces(&self) -> Vec<(BlobKey, Vec<u8>)> {
        self.to_blobs()
            .into_iter()
            .filter(|(k, _)| !matches!(k, BlobKey::Cohort(_)))
            .collect()
    }

    /// The blobs [`Dictionary::from_blobs`] reads for a dictionary of `rows` rows of
    /// `model` with the columns `needed` (all when `None`).
    pub fn blob_keys(model: &Model, rows: usize, needed: Option<Needed<'_>>) -> Vec<BlobKey> {
        let mut keys: Vec<BlobKey> = (0..model.classes().len())
            .filter(|&j| loads_column(j, rows, needed))
            .map(BlobKey::Column)
            .collect();
        for m in (0..MODES).filter(|&m| loads_mode(m, needed)) {
            keys.extend([
                BlobKey::StatsMean(m),
                BlobKey::StatsM2(m),
                BlobKey::Cohort(m),
            ]);
        }
        keys
    }

    /// Rebuilds a dictionary of `rows` rows of `model` from its blobs (`blob` gives
    /// the bytes stored under a key, at most the given number of f32 values of it
    /// when that is `Some`, `None` when there are none), loading only the
    /// columns `needed` (all when `None`). A needed column must be present; missing
    /// statistics are empty (no cohort).
    pub fn from_blobs(
        model: &Model,
        rows: usize,
        needed: Option<Needed<'_>>,
        mut blob: impl FnMut(BlobKey, Option<usize>) -> Option<StoredBlob>,
    ) -> Result<Self, IndexError> {
        let bad = |key: BlobKey, what: &str| IndexError::Stored(format!("{key:?}: {what}"));
        let mut floats =
            |key: BlobKey, limit: Option<usize>, required: bool| -> Result<Vec<f32>, IndexError> {
                let mut v = match blob(key, limit) {
                    Some(StoredBlob::Floats(v)) => v,
                    Some(StoredBlob::Bytes(b)) => {
                        f32_from_bytes(&b).ok_or_else(|| bad(key, "not whole f32 values"))?
                    }
                    None if required => return Err(bad(key, "missing")),
                    None => Vec::new(),
                };
                if let Some(n) = limit {
                    v.truncate(n);
                }
                Ok(v)
            };
        let mut columns = Vec::with_capacity(model.classes().len());
        let mut lengths = Vec::with_capacity(model.classes().len());
        for j in 0..model.classes().len() {
            let prefix = prefix_of(j, rows, needed);
            lengths.push(prefix.unwrap_or(rows));
            columns.push(if loads_column(j, rows, needed) {
                lengths[j] = rows;
                Some(floats(BlobKey::Column(j), None, true)?)
            } else if let Some(n) = prefix {
                Some(floats(BlobKey::Column(j), Some(n), true)?)
            } else if rows == 0 {
                Some(Vec::new())
            } else {
                None
            });
        }
        // A mode not loaded keeps no statistics and no cohort (a query of
        // that mode would be refused by its check, never scored without them).
        let mut stats: [RowStats; MODES] = Default::default();
        for (m, s) in stats.iter_mut().enumerate() {
            if loads_mode(m, needed) {
                s.mean = floats(BlobKey::StatsMean(m), None, false)?;
                s.m2 = floats(BlobKey::StatsM2(m), None, false)?;
            }
        }
        for (m, s) in stats
            .iter_mut()
            .enumerate()
            .filter(|(m, _)| loads_mode(*m, needed))
        {
            s.cohort = match blob(BlobKey::Cohort(m), None).map(StoredBlob::into_bytes) {
                Some(b) => match <[u8; 8]>::try_from(b.as_slice()) {
                    Ok(a) => usize::try_from(u64::from_le_bytes(a))
                        .map_err(|_| bad(BlobKey::Cohort(m), "too large"))?,
                    Err(_) => 0,
                },
                None => 0,
            };
        }
        Dictionary::from_parts(model, rows, columns, &lengths, stats)
    }

    /// A dictionary of `rows` rows from its parts: `columns[j]` is `Some` for the
    /// loaded classes (each `lengths[j]` long: `rows`, or fewer for a prefix
    /// column), `None` for the others.
    fn from_parts(
        model: &Model,
        rows: usize,
        columns: Vec<Option<Vec<f32>>>,
        lengths: &[usize],
        stats: [RowStats; MODES],
    ) -> Result<Self, IndexError> {
        if columns.len() != model.classes().len() {
            return Err(IndexError::Columns {
                expected: model.classes().len(),
                got: columns.len(),
            });
        }
        if columns
            .iter()
            .zip(lengths)
            .any(|(c, &n)| c.as_ref().is_some_and(|c| c.len() != n))
        {
            return Err(IndexError::Config(
                "stored column length differs from the row count",
            ));
        }
        if stats
            .iter()
            .any(|s| s.cohort > 0 && (s.mean.len() != rows || s.m2.len() != rows))
        {
            return Err(IndexError::Config(
                "stored T-norm statistics differ from the row count",
            ));
        }
        Ok(Dictionary {
            rows,
            columns: columns.into_iter().map(|c| c.unwrap_or_default()).collect(),
            stats,
            with_stats: true,
        })
    }

    /// True when every listed column is loaded (for every row).
    pub fn has_columns(&self, cols: &[usize]) -> bool {
        cols.iter()
            .all(|&j| j < self.columns.len() && self.columns[j].len() == self.rows)
    }

    /// True when every listed column is loaded at least up to row `row`
    /// (a prefix column covers the rows it was loaded for).
    pub fn has_columns_at(&self, cols: &[usize], row: usize) -> bool {
        row < self.rows
            && cols
                .iter()
                .all(|&j| j < self.columns.len() && self.columns[j].len() > row)
    }

    /// Moves the columns out (to extend them).
    pub fn into_columns(self) -> (usize, Vec<Vec<f32>>, [RowStats; 3]) {
        (self.rows, self.columns, self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_has_its_own_code_and_back() {
        let mut keys = vec![BlobKey::Column(0), BlobKey::Column(7)];
        for m in 0..MODES {
            keys.extend([
                BlobKey::StatsMean(m),
                BlobKey::StatsM2(m),
                BlobKey::Cohort(m),
            ]);
        }
        let codes: Vec<i64> = keys.iter().map(|k| k.code()).collect();
        assert_eq!(
            codes,
            [0, 7, -1, -2, -100, -3, -4, -101, -5, -6, -102],
            "the schema-1 layout"
        );
        for k in keys {
            assert_eq!(BlobKey::from_code(k.code()), Some(k));
        }
        for code in [-7, -99, -103, i64::MIN] {
            assert_eq!(BlobKey::from_code(code), None, "{code}");
        }
    }

    #[test]
    fn float_blobs_round_trip_bit_for_bit() {
        let v = [0.0f32, -0.0, 1.5, f32::MIN_POSITIVE, -3.25e-7, f32::MAX];
        let back = f32_from_bytes(&f32_to_bytes(&v)).unwrap();
        assert_eq!(
            back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(f32_from_bytes(&[1, 2, 3]), None);
    }
}
