//! Store errors.

use std::path::{Path, PathBuf};

/// Errors of the database layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// The file could not be opened as a database.
    #[error("cannot open database {}: {source}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// SQLite's error.
        source: rusqlite::Error,
    },
    /// The schema is newer, foreign or damaged.
    #[error("database {}: {message}", path.display())]
    Schema {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// SQLite failed while opening or committing the file.
    #[error("database {}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// SQLite's error.
        #[source]
        source: rusqlite::Error,
    },
    /// Any other SQLite error.
    #[error("database error: {0}")]
    Sql(#[source] rusqlite::Error),
    /// Another process holds the write lock past the busy timeout.
    #[error(
        "the database is busy: another buyofu process is writing to it (waited the busy timeout, 10 s unless set otherwise, e.g. with BUYOFU_BUSY_TIMEOUT_MS); wait for that import, train or segment to finish (or stop it), then run this again"
    )]
    Busy,
    /// A command that reads found no database file.
    #[error(
        "no database at {}: import takes first (`buyofu import --db {} ...`) or pass the right --db",
        path.display(), path.display()
    )]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// The scratch file of a dictionary being written (beside the database)
    /// could not be created, written or read.
    #[error("cannot write the index's scratch file {}: {source} (is the disk full?)", path.display())]
    Spill {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A stored blob does not decode.
    #[error("database is damaged: {0}")]
    Corrupt(String),
    /// No take with this id.
    #[error("no take with id {0}")]
    NoSuchTake(i64),
    /// No basic motion with this id.
    #[error("no basic motion with id {0}")]
    NoSuchMotion(i64),
    /// A take is already in the collection.
    #[error(
        "{path} is already in collection `{collection}` (take {take}); remove it first, import into another collection, or pass --skip-existing to import only the new files"
    )]
    Duplicate {
        /// Source path.
        path: String,
        /// Collection.
        collection: String,
        /// Existing take id.
        take: i64,
    },
}

impl From<rusqlite::Error> for StoreError {
    fn from(e: rusqlite::Error) -> Self {
        if is_busy(&e) {
            StoreError::Busy
        } else {
            StoreError::Sql(e)
        }
    }
}

/// SQLITE_BUSY or SQLITE_LOCKED: another connection holds the lock.
fn is_busy(e: &rusqlite::Error) -> bool {
    matches!(
        e,
        rusqlite::Error::SqliteFailure(f, _)
            if matches!(f.code, rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
    )
}

impl StoreError {
    pub(crate) fn open(path: &Path, source: rusqlite::Error) -> Self {
        if is_busy(&source) {
            return StoreError::Busy;
        }
        StoreError::Open {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An SQLite error met while opening or committing `path`.
    pub(crate) fn from_sql(path: &Path, e: rusqlite::Error) -> Self {
        match StoreError::from(e) {
            StoreError::Sql(source) => StoreError::File {
                path: path.to_path_buf(),
                source,
            },
            other => other,
        }
    }

    /// Names the file in a bare SQLite error.
    pub(crate) fn with_path(self, path: &Path) -> Self {
        match self {
            StoreError::Sql(source) => StoreError::File {
                path: path.to_path_buf(),
                source,
            },
            other => other,
        }
    }
}
