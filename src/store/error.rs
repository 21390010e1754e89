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
    /// Any other SQLite error.
    #[error("database error: {0}")]
    Sql(#[from] rusqlite::Error),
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
        "{path} is already in collection `{collection}` (take {take}); remove it first or import into another collection"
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

impl StoreError {
    pub(crate) fn open(path: &Path, source: rusqlite::Error) -> Self {
        StoreError::Open {
            path: path.to_path_buf(),
            source,
        }
    }
}
