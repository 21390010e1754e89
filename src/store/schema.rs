//! Schema creation, versioning and migration.

use super::StoreError;
use rusqlite::{Connection, OptionalExtension};
use std::path::Path;

/// The schema version this build writes. 2: a dictionary's row map may be
/// stored as u32 ([`super::row_map`]), which a schema-1 reader would misread;
/// schema 1 files are read as they are and marked 2 on the first writable open.
pub const SCHEMA_VERSION: i64 = 2;

const SCHEMA_V1: &str = "
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE collections (id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE);
CREATE TABLE takes (
    id INTEGER PRIMARY KEY,
    collection_id INTEGER NOT NULL REFERENCES collections(id),
    source_path TEXT NOT NULL,
    stem TEXT NOT NULL,
    format TEXT NOT NULL,
    fps REAL NOT NULL,
    frames INTEGER NOT NULL,
    performer TEXT,
    skeleton TEXT,
    body_map TEXT NOT NULL,
    metres_per_unit REAL NOT NULL,
    own_leg_m REAL NOT NULL,
    UNIQUE (collection_id, source_path)
);
CREATE INDEX takes_stem ON takes(stem);
CREATE TABLE take_frames (
    take_id INTEGER PRIMARY KEY REFERENCES takes(id) ON DELETE CASCADE,
    points BLOB NOT NULL,
    rest BLOB NOT NULL
);
CREATE TABLE motions (
    id INTEGER PRIMARY KEY,
    take_id INTEGER NOT NULL REFERENCES takes(id) ON DELETE CASCADE,
    start_frame INTEGER NOT NULL,
    end_frame INTEGER NOT NULL,
    part TEXT NOT NULL,
    name TEXT,
    words TEXT NOT NULL,
    source TEXT NOT NULL CHECK (source IN ('manual', 'auto'))
);
CREATE INDEX motions_take ON motions(take_id);
CREATE TABLE features (
    motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
    part TEXT NOT NULL,
    vector BLOB NOT NULL,
    PRIMARY KEY (motion_id, part)
);
";

/// Read-only check that the file is a buyofu database or an empty one, before
/// anything is written: a foreign SQLite file (another application id, or
/// tables without a buyofu `meta` table) is refused untouched. Returns `true`
/// for an empty database (no tables yet).
pub fn check_ours(conn: &Connection, path: &Path) -> Result<bool, StoreError> {
    let foreign = |message: String| StoreError::Schema {
        path: path.to_path_buf(),
        message,
    };
    let app_id: i32 = conn.query_row("PRAGMA application_id", [], |r| r.get(0))?;
    if app_id != 0 && app_id != super::APPLICATION_ID {
        return Err(foreign(format!(
            "is an SQLite file of another application (application id {app_id:#x}); choose another --db"
        )));
    }
    let tables: i64 = conn.query_row(
        "SELECT COUNT(*) FROM sqlite_master WHERE type='table'",
        [],
        |r| r.get(0),
    )?;
    let has_meta = has_table(conn, "meta")?;
    if tables > 0 && !has_meta {
        return Err(foreign(
            "is an SQLite file but not a buyofu database (no meta table); choose another --db"
                .into(),
        ));
    }
    if tables > 0 {
        // A table named `meta` is not enough (application id 0 and a `meta`
        // table of its own): the file is ours only with a readable schema
        // version, checked before anything (the WAL switch included) writes.
        let version: Result<Option<String>, _> = conn
            .query_row(
                "SELECT value FROM meta WHERE key='schema_version'",
                [],
                |r| r.get(0),
            )
            .optional();
        if !matches!(version, Ok(Some(v)) if v.parse::<i64>().is_ok()) {
            return Err(foreign(
                "is an SQLite file but not a buyofu database (its meta table holds no \
                 schema_version); choose another --db"
                    .into(),
            ));
        }
    }
    Ok(tables == 0)
}

/// Read-only check of the schema version (for read-only opens).
pub fn check_version(conn: &Connection, path: &Path) -> Result<i64, StoreError> {
    let version: Option<String> = conn
        .query_row(
            "SELECT value FROM meta WHERE key='schema_version'",
            [],
            |r| r.get(0),
        )
        .optional()?;
    let version: i64 = version
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| StoreError::Schema {
            path: path.to_path_buf(),
            message: "has no readable schema_version in its meta table".into(),
        })?;
    if version > SCHEMA_VERSION {
        return Err(StoreError::Schema {
            path: path.to_path_buf(),
            message: format!(
                "was written by a newer buyofu (schema {version}); this buyofu reads schema {SCHEMA_VERSION} and older: upgrade buyofu"
            ),
        });
    }
    if version < 1 {
        return Err(StoreError::Schema {
            path: path.to_path_buf(),
            message: format!("has schema {version}, which no buyofu release wrote"),
        });
    }
    Ok(version)
}

/// Creates the schema in an empty database, migrates an older one, refuses a
/// newer or foreign one.
pub fn ensure(conn: &Connection, path: &Path) -> Result<(), StoreError> {
    if check_ours(conn, path)? {
        conn.pragma_update(None, "application_id", super::APPLICATION_ID)?;
        let tx = conn.unchecked_transaction()?;
        tx.execute_batch(SCHEMA_V1)?;
        tx.execute(
            "INSERT INTO meta(key, value) VALUES ('schema_version', ?1)",
            [SCHEMA_VERSION.to_string()],
        )?;
        tx.execute(
            "INSERT INTO meta(key, value) VALUES ('created_by', ?1)",
            [concat!("buyofu ", env!("CARGO_PKG_VERSION"))],
        )?;
        crate::store::writes::create_later_tables(&tx)?;
        tx.commit()?;
        return Ok(());
    }
    let version = check_version(conn, path)?;
    // Tables added without a version bump are created when missing.
    let tx = conn.unchecked_transaction()?;
    crate::store::writes::create_later_tables(&tx)?;
    if version < SCHEMA_VERSION {
        // Schema 1 -> 2 changes no stored bytes (a wide row map stays readable);
        // the mark keeps an older buyofu from misreading a narrow map written later.
        tx.execute(
            "UPDATE meta SET value = ?1 WHERE key = 'schema_version'",
            [SCHEMA_VERSION.to_string()],
        )?;
    }
    tx.commit()?;
    Ok(())
}

/// Whether the file has a table `name`: tables added after schema 1 are created
/// on a read-write open, so a read-only open of an older file may lack them.
pub(crate) fn has_table(conn: &Connection, name: &str) -> Result<bool, rusqlite::Error> {
    conn.query_row(
        "SELECT EXISTS (SELECT 1 FROM sqlite_master WHERE type='table' AND name=?1)",
        [name],
        |r| r.get(0),
    )
}
