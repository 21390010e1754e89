//! Writing a part's dictionary in pieces, so that indexing holds one batch of
//! rows at a time, never the whole dictionary (peak memory bounded
//! independently of the number of candidates).
//!
//! [`Store::begin_dictionary`] makes a scratch file laid out like the stored
//! dictionary (each per-row blob at its own offset, then the row map);
//! [`DictionarySink::write_rows`] writes each batch's pieces into it;
//! [`Store::finish_dictionary`] replaces the part's stored dictionary with it,
//! one blob at a time (so memory holds at most one column: 40 MB at 10^7 rows).
//! The stored layout is the one [`super::index_tables`] reads: one blob per key,
//! the row map in `dict_rows.ids`.
//!
//! Why a scratch file and not SQLite's incremental blob I/O into zero-filled
//! blobs: every write through one blob handle makes SQLite save the other open
//! cursors on the table, dropping their overflow-page caches, so each piece
//! walked its column's overflow chain from the start: 10^7 candidates took
//! 431 s (24,000/s) against 14.5 s for 10^6, and the zero fill doubled the
//! bytes written. The scratch file is unlinked as soon as it is opened, so a
//! kill leaves nothing behind; the old dictionary stays as it was until the
//! transaction that finishes the new one commits ([`Store::atomically`]).

use super::{Store, StoreError, row_map};
use crate::features::Part;
use crate::index::stored::BlobKey;
use rusqlite::params;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::PathBuf;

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

/// A dictionary being written: the scratch file and where each blob lies in it.
#[derive(Debug)]
pub struct DictionarySink {
    part: Part,
    rows: usize,
    /// Each per-row blob: key, offset in the scratch file, bytes per row.
    blobs: Vec<(BlobKey, u64, usize)>,
    /// Offset of the row map (8 bytes per row) in the scratch file.
    ids_at: u64,
    /// Whether every id written so far fits the narrow stored map
    /// ([`super::row_map`]).
    ids_narrow: bool,
    /// Blobs written as given.
    fixed: Vec<(BlobKey, Vec<u8>)>,
    file: std::fs::File,
    path: PathBuf,
    /// Rows written so far (each row once).
    written: usize,
}

impl Store {
    /// Starts a new dictionary of `rows` rows for `part`: each per-row blob
    /// `(key, bytes per row)` of `per_row` will hold `rows x bytes`, each of
    /// `fixed` is stored as given. Nothing in the database changes until
    /// [`Store::finish_dictionary`].
    pub fn begin_dictionary(
        &self,
        part: Part,
        rows: usize,
        per_row: &[(BlobKey, usize)],
        fixed: &[(BlobKey, Vec<u8>)],
    ) -> Result<DictionarySink, StoreError> {
        let (file, path) = self.scratch_file(part)?;
        let spill = |source| StoreError::Spill {
            path: path.clone(),
            source,
        };
        let mut blobs = Vec::with_capacity(per_row.len());
        let mut at = 0u64;
        for &(key, bytes) in per_row {
            blobs.push((key, at, bytes));
            at += (rows * bytes) as u64;
        }
        let ids_at = at;
        file.set_len(ids_at + rows as u64 * 8).map_err(spill)?;
        Ok(DictionarySink {
            part,
            rows,
            blobs,
            ids_at,
            ids_narrow: true,
            fixed: fixed.to_vec(),
            file,
            path,
            written: 0,
        })
    }

    /// A new, already unlinked scratch file for `part`: beside the database (the
    /// disk the user chose for it), else in the system's temporary folder.
    fn scratch_file(&self, part: Part) -> Result<(std::fs::File, PathBuf), StoreError> {
        let beside = (self.path != std::path::Path::new(":memory:"))
            .then(|| self.path.parent().map(|d| d.to_path_buf()))
            .flatten()
            .map(|d| {
                if d.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    d
                }
            });
        let stem = self
            .path
            .file_name()
            .map_or("buyofu".into(), |n| n.to_string_lossy().into_owned());
        let name = format!(
            ".{stem}.{}-{}.index-scratch",
            part.name(),
            std::process::id()
        );
        let mut last = None;
        for dir in beside.into_iter().chain([std::env::temp_dir()]) {
            let path = dir.join(&name);
            // `create_new`: never write through an existing file or link.
            let open = || {
                std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create_new(true)
                    .open(&path)
            };
            let opened = match open() {
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    // A scratch file of an earlier process with this pid.
                    let _ = std::fs::remove_file(&path);
                    open()
                }
                r => r,
            };
            match opened {
                Ok(file) => {
                    // Unlinked at once: the open handle keeps it, a kill leaves nothing.
                    let _ = std::fs::remove_file(&path);
                    return Ok((file, path));
                }
                Err(source) => last = Some(StoreError::Spill { path, source }),
            }
        }
        Err(last.unwrap_or(StoreError::Corrupt(
            "no folder for the index's scratch file".into(),
        )))
    }

    /// Replaces the part's stored dictionary with the one written through
    /// `sink` (an error unless every row was written once). Inside
    /// [`Store::atomically`] only.
    pub fn finish_dictionary(&mut self, mut sink: DictionarySink) -> Result<(), StoreError> {
        in_transaction(&self.conn, "finish_dictionary")?;
        let part = sink.part;
        if sink.written != sink.rows {
            return Err(StoreError::Corrupt(format!(
                "dictionary of part {part}: {} rows written of {}",
                sink.written, sink.rows
            )));
        }
        let name = part.name();
        super::generation::bump(&self.conn, super::generation::INDEX)?;
        self.conn
            .execute("DELETE FROM dict_columns WHERE part = ?1", params![name])?;
        self.conn
            .execute("DELETE FROM dict_rows WHERE part = ?1", params![name])?;
        let ids = sink.stored_ids()?;
        self.conn.execute(
            "INSERT INTO dict_rows(part, rows, ids) VALUES (?1, ?2, ?3)",
            params![name, sink.rows as i64, ids],
        )?;
        drop(ids);
        let mut ins = self
            .conn
            .prepare("INSERT INTO dict_columns(part, col, data) VALUES (?1, ?2, ?3)")?;
        for i in 0..sink.blobs.len() {
            let (key, at, per_row) = sink.blobs[i];
            let bytes = sink.read(at, sink.rows * per_row)?;
            ins.execute(params![name, key.code(), bytes])?;
        }
        for (key, bytes) in &sink.fixed {
            ins.execute(params![name, key.code(), bytes])?;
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

    /// The f32 values of a part's column or statistics blob, read straight
    /// into the vector (its first `limit` values when that is `Some`; `None`
    /// when there is no such blob).
    pub fn dictionary_floats(
        &self,
        part: Part,
        key: BlobKey,
        limit: Option<usize>,
    ) -> Result<Option<Vec<f32>>, StoreError> {
        let rowid = self.blob_rowid(
            "SELECT rowid FROM dict_columns WHERE part = ?1 AND col = ?2",
            params![part.name(), key.code()],
        )?;
        self.blob_words(c"dict_columns", c"data", rowid, limit, || {
            format!("dictionary of part {part}: {key:?}")
        })
    }

    /// The part's stored row map (motion id of each dictionary row), read
    /// straight into the vector (`None` when the part has none).
    pub(crate) fn dictionary_ids_direct(&self, part: Part) -> Result<Option<Vec<i64>>, StoreError> {
        let Some((rowid, width)) = self.row_map_at(part)? else {
            return Ok(None);
        };
        let what = || format!("dictionary ids of part {part}");
        if width == row_map::WIDE {
            return self.blob_words::<i64>(c"dict_rows", c"ids", Some(rowid), None, what);
        }
        Ok(self
            .blob_words::<u32>(c"dict_rows", c"ids", Some(rowid), None, what)?
            .map(|v| v.into_iter().map(i64::from).collect()))
    }

    /// The rowid and width (bytes a row) of the part's stored row map (`None`
    /// when the part has none); a damaged length is [`StoreError::Corrupt`].
    fn row_map_at(&self, part: Part) -> Result<Option<(i64, usize)>, StoreError> {
        use rusqlite::OptionalExtension;
        let found: Option<(i64, i64, i64)> = self
            .conn
            .query_row(
                "SELECT rowid, rows, length(ids) FROM dict_rows WHERE part = ?1",
                params![part.name()],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .optional()?;
        let Some((rowid, rows, bytes)) = found else {
            return Ok(None);
        };
        let what = format!("dictionary ids of part {part}");
        let (Ok(rows), Ok(bytes)) = (usize::try_from(rows), usize::try_from(bytes)) else {
            return Err(StoreError::Corrupt(format!(
                "{what}: {bytes} bytes for {rows} rows"
            )));
        };
        Ok(Some((rowid, row_map::width(bytes, rows, &what)?)))
    }

    /// The little-endian words of the blob in `table.column` at `rowid` (its
    /// first `limit` words when that is `Some`; `None` when there is no such
    /// row), read straight into the vector with SQLite's incremental blob I/O:
    /// one copy, and a prefix reads only the blob's first pages. A length that
    /// is not whole words is [`StoreError::Corrupt`], named by `what`.
    fn blob_words<W: LeWord>(
        &self,
        table: &std::ffi::CStr,
        column: &std::ffi::CStr,
        rowid: Option<i64>,
        limit: Option<usize>,
        what: impl FnOnce() -> String,
    ) -> Result<Option<Vec<W>>, StoreError> {
        let Some(rowid) = rowid else {
            return Ok(None);
        };
        let b = self
            .conn
            .blob_open(rusqlite::MAIN_DB, table, column, rowid, true)?;
        let size = std::mem::size_of::<W>();
        let n = b.len();
        if !n.is_multiple_of(size) {
            return Err(StoreError::Corrupt(format!(
                "{}: {n} bytes, not whole {size}-byte values",
                what()
            )));
        }
        let n = limit.map_or(n, |l| n.min(l.saturating_mul(size)));
        let mut v = vec![W::default(); n / size];
        // SAFETY: the byte view covers exactly `v`'s initialised memory, and
        // every bit pattern is a valid `W` (f32, u32 or i64, see `LeWord`).
        let bytes = unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<u8>(), n) };
        b.read_at_exact(bytes, 0)?;
        if cfg!(target_endian = "big") {
            v.iter_mut().for_each(|x| *x = x.le_to_native());
        }
        Ok(Some(v))
    }

    /// The first `n` motion ids of the part's stored row map (`None` when it has
    /// fewer rows or none).
    pub fn dictionary_ids_prefix(
        &self,
        part: Part,
        n: usize,
    ) -> Result<Option<Vec<i64>>, StoreError> {
        let Some((rowid, width)) = self.row_map_at(part)? else {
            return Ok(None);
        };
        let Some(bytes) = self.blob_range(c"dict_rows", c"ids", Some(rowid), 0, n * width)? else {
            return Ok(None);
        };
        Ok(Some(row_map::decode(&bytes, width)))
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
        let b = self
            .conn
            .blob_open(rusqlite::MAIN_DB, table, column, rowid, true)?;
        if b.len() < start + len {
            return Ok(None);
        }
        let mut out = vec![0u8; len];
        b.read_at_exact(&mut out, start)?;
        Ok(Some(out))
    }
}

impl DictionarySink {
    /// Writes rows `first..first + ids.len()`: their motion ids and, for every
    /// per-row blob, its bytes for those rows (`pieces`, each exactly
    /// `ids.len() x bytes per row` long).
    pub fn write_rows(
        &mut self,
        first: usize,
        ids: &[i64],
        pieces: &[(BlobKey, Vec<u8>)],
    ) -> Result<(), StoreError> {
        let n = ids.len();
        let part = self.part;
        let bad = |what: String| StoreError::Corrupt(format!("dictionary of part {part}: {what}"));
        if first + n > self.rows {
            return Err(bad(format!(
                "rows {first}..{} written to a dictionary of {} rows",
                first + n,
                self.rows
            )));
        }
        if pieces.len() != self.blobs.len() {
            return Err(bad(format!(
                "{} pieces for {} blobs",
                pieces.len(),
                self.blobs.len()
            )));
        }
        if n == 0 {
            return Ok(());
        }
        let bytes: Vec<u8> = ids.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.write_at(self.ids_at + first as u64 * 8, &bytes)?;
        self.ids_narrow &= ids.iter().all(|&id| row_map::fits_narrow(id));
        for (key, data) in pieces {
            let Some(&(_, at, per_row)) = self.blobs.iter().find(|b| b.0 == *key) else {
                return Err(bad(format!("no blob {key:?} was allocated")));
            };
            if data.len() != n * per_row {
                return Err(bad(format!(
                    "blob {key:?}: {} bytes for {n} rows of {per_row}",
                    data.len()
                )));
            }
            self.write_at(at + (first * per_row) as u64, data)?;
        }
        self.written += n;
        Ok(())
    }

    /// The row map's stored bytes ([`super::row_map`]): narrow when every id
    /// fits, converted a chunk of the scratch file at a time (memory: the
    /// narrow map and one chunk, 40 MB at 10^7 rows), else the wide map as
    /// written.
    fn stored_ids(&mut self) -> Result<Vec<u8>, StoreError> {
        if !self.ids_narrow {
            return self.read(self.ids_at, self.rows * row_map::WIDE);
        }
        const CHUNK: usize = 1 << 16;
        let mut out = Vec::with_capacity(self.rows * row_map::NARROW);
        let mut first = 0;
        while first < self.rows {
            let n = CHUNK.min(self.rows - first);
            let wide = self.read(
                self.ids_at + (first * row_map::WIDE) as u64,
                n * row_map::WIDE,
            )?;
            let narrow = row_map::encode(&row_map::decode(&wide, row_map::WIDE));
            if narrow.len() != n * row_map::NARROW {
                // Checked as written; a scratch file changed under us is refused.
                return Err(StoreError::Corrupt(format!(
                    "dictionary of part {}: scratch row map changed while written ({})",
                    self.part,
                    self.path.display()
                )));
            }
            out.extend_from_slice(&narrow);
            first += n;
        }
        Ok(out)
    }

    fn spill(&self, source: std::io::Error) -> StoreError {
        StoreError::Spill {
            path: self.path.clone(),
            source,
        }
    }

    fn write_at(&mut self, at: u64, data: &[u8]) -> Result<(), StoreError> {
        let r = self
            .file
            .seek(SeekFrom::Start(at))
            .and_then(|_| self.file.write_all(data));
        r.map_err(|e| self.spill(e))
    }

    fn read(&mut self, at: u64, len: usize) -> Result<Vec<u8>, StoreError> {
        let mut out = vec![0u8; len];
        let r = self
            .file
            .seek(SeekFrom::Start(at))
            .and_then(|_| self.file.read_exact(&mut out));
        r.map_err(|e| self.spill(e))?;
        Ok(out)
    }
}

/// A fixed-size value every bit pattern of which is valid, stored little-endian
/// in a blob (the column and row-map words).
trait LeWord: Copy + Default {
    /// The value whose little-endian bytes these native ones are.
    fn le_to_native(self) -> Self;
}

impl LeWord for f32 {
    fn le_to_native(self) -> Self {
        f32::from_bits(u32::from_le(self.to_bits()))
    }
}

impl LeWord for u32 {
    fn le_to_native(self) -> Self {
        u32::from_le(self)
    }
}

impl LeWord for i64 {
    fn le_to_native(self) -> Self {
        i64::from_le(self)
    }
}
