//! A dictionary rebuilt from storage with only some columns loaded.
//!
//! A query reads only its own classes' columns plus the per-row T-norm
//! statistics, so the store loads just those; the other columns stay empty and
//! a query that needs them is refused by [`Dictionary::has_columns`].

use super::IndexError;
use super::dictionary::{Dictionary, RowStats};
use super::model::Model;

impl Dictionary {
    /// Rebuilds a dictionary of `rows` rows from stored parts: `columns[j]` is
    /// `Some` for the loaded classes (each `rows` long), `None` for the others.
    pub fn from_stored(
        model: &Model,
        rows: usize,
        columns: Vec<Option<Vec<f32>>>,
        stats: [RowStats; 3],
    ) -> Result<Self, IndexError> {
        if columns.len() != model.classes().len() {
            return Err(IndexError::Columns {
                expected: model.classes().len(),
                got: columns.len(),
            });
        }
        if columns.iter().flatten().any(|c| c.len() != rows) {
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

    /// True when every listed column is loaded.
    pub fn has_columns(&self, cols: &[usize]) -> bool {
        cols.iter()
            .all(|&j| j < self.columns.len() && self.columns[j].len() == self.rows)
    }

    /// The three per-row statistics sets (by `ClassMode::code()`), for storage.
    pub fn all_stats(&self) -> &[RowStats; 3] {
        &self.stats
    }

    /// Moves the columns out (for storage).
    pub fn into_columns(self) -> (usize, Vec<Vec<f32>>, [RowStats; 3]) {
        (self.rows, self.columns, self.stats)
    }
}
