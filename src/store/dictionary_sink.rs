//! Writing a part's dictionary in pieces, so that indexing holds one batch of
//! rows at a time, never the whole dictionary (issue 12: peak memory bounded
//! independently of the number of candidates).
//!
//! [`Store::begin_dictionary`] replaces the part's dictionary by one whose
//! blobs are allocated at their final size (zero filled, SQLite `zeroblob`);
//! [`Store::write_dictionary_rows`] fills them piece by piece with SQLite's
//! incremental blob I/O; [`Store::finish_dictionary`] checks every row was
//! written. The stored layout is the one [`super::index_tables`] reads: one
//! blob per key, the row map in `dict_rows.ids`. It runs inside
//! [`Store::atomically`] only (it refuses otherwise): a failure part-way rolls
//! back with the transaction and leaves the old dictionary as it was. Rows to
//! be kept from the old dictionary are read before it is replaced
//! ([`Store::dictionary_bytes`]).

use super::{Store, StoreError};
use crate::features::Part;
use crate::index::stored::BlobKey;
use rusqlite::blob::ZeroBlob;
use rusqlite::{MAIN_DB, params};
use std::collections::BTreeMap;

/// Refuses a piecewise write outside a transaction: its pieces must commit
/// (or roll back) together.
pub(crate) fn in_transaction(conn: &rusqlite::Connection, what: &str) -> Result<(), StoreError> {
    if conn.is_autocommit() {
        return Err(StoreError::Corrupt(format!(
            "{what} outside a transaction (a bug: run it in Store::atomically)"
        )));
    }
    Ok(())
}

/// A dictionary being written: its blobs' row ids and byte lengths.
#[derive(Debug)]
pub struct DictionarySink {
    part: Part,
    rows: usize,
    /// Rowid in `dict_columns` and bytes per dictionary row of each per-row blob.
    blobs: BTreeMap<BlobKey, (i64, usize)>,
    /// Rowid of the row map in `dict_rows`.
    ids_rowid: i64,
    /// Rows written so far (each row once).
    written: usize,
}

impl DictionarySink {
    /// Rows of the dictionary being written.
    pub fn rows(&self) -> usize {
        self.rows
    }
}

impl Store {
    /// Starts a new dictionary of `rows` rows for `part`: each per-row blob
    /// `(key, bytes per row)` of `per_row` is allocated at `rows x bytes`, each
    /// of `fixed` is written as given. The part's current dictionary is gone
    /// from here on (within the transaction).
    pub fn begin_dictionary(
        &mut self,
        part: Part,
        rows: usize,
        per_row: &[(BlobKey, usize)],
        fixed: &[(BlobKey, Vec<u8>)],
    ) -> Result<DictionarySink, StoreError> {
        in_transaction(&self.conn, "begin_dictionary")?;
        let name = part.name();
        let size = |n: usize| -> Result<u64, StoreError> {
            u64::try_from(n)
                .ok()
                .filter(|&b| b < i32::MAX as u64)
                .ok_or_else(|| {
                    StoreError::Corrupt(format!(
                        "dictionary of part {part}: a blob of {n} bytes is over SQLite's limit"
                    ))
                })
        };
        self.conn
            .execute("DELETE FROM dict_columns WHERE part = ?1", params![name])?;
        self.conn
            .execute("DELETE FROM dict_rows WHERE part = ?1", params![name])?;
        self.conn.execute(
            "INSERT INTO dict_rows(part, rows, ids) VALUES (?1, ?2, ?3)",
            params![name, rows as i64, ZeroBlob(size(rows.saturating_mul(8))?)],
        )?;
        let ids_rowid = self.conn.last_insert_rowid();
        let mut blobs = BTreeMap::new();
        let mut ins = self
            .conn
            .prepare("INSERT INTO dict_columns(part, col, data) VALUES (?1, ?2, ?3)")?;
        for &(key, bytes) in per_row {
            ins.execute(params![
                name,
                key.code(),
                ZeroBlob(size(rows.saturating_mul(bytes))?)
            ])?;
            blobs.insert(key, (self.conn.last_insert_rowid(), bytes));
        }
        for (key, bytes) in fixed {
            ins.execute(params![name, key.code(), bytes])?;
        }
        Ok(DictionarySink {
            part,
            rows,
            blobs,
            ids_rowid,
            written: 0,
        })
    }

    /// Writes rows `first..first + ids.len()`: their motion ids and, for every
    /// per-row blob, its bytes for those rows (`pieces`, each exactly
    /// `ids.len() x bytes per row` long).
    pub fn write_dictionary_rows(
        &self,
        sink: &mut DictionarySink,
        first: usize,
        ids: &[i64],
        pieces: &[(BlobKey, Vec<u8>)],
    ) -> Result<(), StoreError> {
        let n = ids.len();
        let bad =
            |what: String| StoreError::Corrupt(format!("dictionary of part {}: {what}", sink.part));
        if first + n > sink.rows {
            return Err(bad(format!(
                "rows {first}..{} written to a dictionary of {} rows",
                first + n,
                sink.rows
            )));
        }
        if n == 0 {
            return Ok(());
        }
        let mut b = self
            .conn
            .blob_open(MAIN_DB, c"dict_rows", c"ids", sink.ids_rowid, false)?;
        let bytes: Vec<u8> = ids.iter().flat_map(|x| x.to_le_bytes()).collect();
        b.write_at(&bytes, first * 8)?;
        drop(b);
        for (key, data) in pieces {
            let Some(&(rowid, per_row)) = sink.blobs.get(key) else {
                return Err(bad(format!("no blob {key:?} was allocated")));
            };
            if data.len() != n * per_row {
                return Err(bad(format!(
                    "blob {key:?}: {} bytes for {n} rows of {per_row}",
                    data.len()
                )));
            }
            if per_row == 0 {
                continue;
            }
            let mut b = self
                .conn
                .blob_open(MAIN_DB, c"dict_columns", c"data", rowid, false)?;
            b.write_at(data, first * per_row)?;
        }
        sink.written += n;
        Ok(())
    }

    /// Ends a dictionary written through `sink`: an error unless every row was
    /// written (once).
    pub fn finish_dictionary(&mut self, sink: DictionarySink) -> Result<(), StoreError> {
        if sink.written != sink.rows {
            return Err(StoreError::Corrupt(format!(
                "dictionary of part {}: {} rows written of {}",
                sink.part, sink.written, sink.rows
            )));
        }
        Ok(())
    }

    /// Bytes `first x per_row .. (first + n) x per_row` of the part's stored blob
    /// under `key` (`None` when the part has no such blob or it is shorter):
    /// rows of a dictionary that did not change are copied, not recomputed.
    pub fn dictionary_bytes(
        &self,
        part: Part,
        key: BlobKey,
        first: usize,
        n: usize,
        per_row: usize,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        let rowid = self.blob_rowid(
            "SELECT rowid FROM dict_columns WHERE part = ?1 AND col = ?2",
            params![part.name(), key.code()],
        )?;
        self.blob_range(
            c"dict_columns",
            c"data",
            rowid,
            first * per_row,
            n * per_row,
        )
    }

    /// The first `n` motion ids of the part's stored row map (`None` when it has
    /// fewer rows or none).
    pub fn dictionary_ids_prefix(
        &self,
        part: Part,
        n: usize,
    ) -> Result<Option<Vec<i64>>, StoreError> {
        let rowid = self.blob_rowid(
            "SELECT rowid FROM dict_rows WHERE part = ?1",
            params![part.name()],
        )?;
        let Some(bytes) = self.blob_range(c"dict_rows", c"ids", rowid, 0, n * 8)? else {
            return Ok(None);
        };
        Ok(Some(
            bytes
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                .collect(),
        ))
    }

    /// The rowid of the one row `sql` selects (`None` when there is none).
    fn blob_rowid(
        &self,
        sql: &str,
        args: impl rusqlite::Params,
    ) -> Result<Option<i64>, StoreError> {
        use rusqlite::OptionalExtension;
        Ok(self.conn.query_row(sql, args, |r| r.get(0)).optional()?)
    }

    /// Bytes `start..start + len` of the blob in `table.column` at `rowid`
    /// (`None` when there is no such row or the blob is shorter).
    fn blob_range(
        &self,
        table: &std::ffi::CStr,
        column: &std::ffi::CStr,
        rowid: Option<i64>,
        start: usize,
        len: usize,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        let Some(rowid) = rowid else {
            return Ok(None);
        };
        let b = self.conn.blob_open(MAIN_DB, table, column, rowid, true)?;
        if b.len() < start + len {
            return Ok(None);
        }
        let mut out = vec![0u8; len];
        b.read_at_exact(&mut out, start)?;
        Ok(Some(out))
    }
}
