//! Write generations: counters in `meta` that every write of this build bumps
//! inside its transaction, so a reader can tell, inside its own read snapshot,
//! whether what it derived earlier (a cached blob, a server's gallery) still
//! describes the data.
//!
//! - `motions_generation`: the `motions` table changed (import, segment, remove).
//! - `index_generation`: a model or a dictionary changed (train, and the
//!   re-indexing of import, segment and remove).

use super::{Store, StoreError};
use rusqlite::{Connection, OptionalExtension, params};

/// `meta` key of the motions' generation.
pub(crate) const MOTIONS: &str = "motions_generation";
/// `meta` key of the models' and dictionaries' generation.
pub(crate) const INDEX: &str = "index_generation";

/// Adds one to the generation under `key` (inside the writing transaction).
pub(crate) fn bump(conn: &Connection, key: &str) -> Result<(), StoreError> {
    conn.execute(
        "INSERT INTO meta(key, value) VALUES (?1, '1')
         ON CONFLICT(key) DO UPDATE SET value = CAST(CAST(value AS INTEGER) + 1 AS TEXT)",
        params![key],
    )?;
    Ok(())
}

/// The generation under `key` (0 before the first write that bumps it).
pub(crate) fn get(conn: &Connection, key: &str) -> Result<i64, StoreError> {
    Ok(conn
        .query_row(
            "SELECT CAST(value AS INTEGER) FROM meta WHERE key = ?1",
            params![key],
            |r| r.get(0),
        )
        .optional()?
        .unwrap_or(0))
}

/// The largest motion id (-1: no motion).
pub(crate) fn max_motion_id(conn: &Connection) -> Result<i64, StoreError> {
    Ok(
        conn.query_row("SELECT COALESCE(MAX(id), -1) FROM motions", [], |r| {
            r.get(0)
        })?,
    )
}

/// Both generations of one committed state, and its largest motion id:
/// equal stamps read in two read snapshots mean the motions, models and
/// dictionaries are the same for files written by this build (an older build
/// bumps no generation; the largest id still moves with its imports).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DataStamp {
    /// `motions_generation`.
    pub motions: i64,
    /// `index_generation`.
    pub index: i64,
    /// The largest motion id (-1: none).
    pub max_motion_id: i64,
}

impl Store {
    /// The write generations of the state this connection reads (call inside
    /// the read snapshot whose data the stamp should describe).
    pub fn data_stamp(&self) -> Result<DataStamp, StoreError> {
        Ok(DataStamp {
            motions: get(&self.conn, MOTIONS)?,
            index: get(&self.conn, INDEX)?,
            max_motion_id: max_motion_id(&self.conn)?,
        })
    }
}
