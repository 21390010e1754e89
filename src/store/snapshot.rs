//! Consistent reads for a long-lived reader (the HTTP server): one read
//! transaction per request, and a cheap way to notice other processes' commits.

use super::{Store, StoreError};

impl Store {
    /// Runs `work` inside ONE read transaction (`BEGIN DEFERRED`), so every read
    /// it makes sees the same committed state: an import, train or segment that
    /// commits meanwhile is seen whole by the next call, never half. The
    /// transaction is ended (rolled back: nothing was written) whatever `work`
    /// returns. Must not be nested, nor wrap [`Store::atomically`].
    pub fn read_snapshot<T, E>(&self, work: impl FnOnce(&Store) -> Result<T, E>) -> Result<T, E>
    where
        E: From<StoreError>,
    {
        let sql = |e| StoreError::from(e);
        self.conn.execute_batch("BEGIN DEFERRED").map_err(sql)?;
        let out = work(self);
        let end = self.conn.execute_batch("ROLLBACK").map_err(sql);
        match (out, end) {
            (Ok(v), Ok(())) => Ok(v),
            (Err(e), _) => Err(e),
            (Ok(_), Err(e)) => Err(e.into()),
        }
    }

    /// SQLite's `PRAGMA data_version` of this connection: it changes whenever
    /// another connection (another process's import, train, segment) has
    /// committed since the last call, so a reader can drop what it cached.
    /// The value means nothing across connections.
    pub fn data_version(&self) -> Result<i64, StoreError> {
        Ok(self
            .conn
            .query_row("PRAGMA data_version", [], |r| r.get(0))?)
    }
}
