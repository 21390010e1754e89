//! The database: one SQLite file (WAL) holding collections, takes, standardised
//! frames, basic motions, feature vectors, the trained model and the
//! identification dictionary. This is the only module that knows SQL.
//!
//! Every write that a user sees as one action (an import, a training, a
//! segmentation) is one transaction: an error or a kill part-way leaves the file
//! exactly as it was before.

pub mod blob;
mod candidates;
pub mod dictionary_sink;
pub mod error;
pub mod failpoint;
mod generation;
pub mod index_tables;
pub mod labels;
mod maintenance;
mod motion_snapshot;
pub mod records;
mod row_map;
pub mod schema;
mod sensor_fits;
mod snapshot;
mod synonyms;
mod writes;

pub use dictionary_sink::DictionarySink;
pub use error::StoreError;
pub use generation::DataStamp;
pub use index_tables::{ModelToWrite, StoredIndex};
pub use records::*;

use rusqlite::{Connection, OptionalExtension, params};
use std::path::{Path, PathBuf};

/// Milliseconds a store waits for another process's write lock (see [`set_busy_timeout`]).
static BUSY_TIMEOUT_MS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(10_000);

/// How long the stores this process opens from now on wait for another process's
/// write lock before they say [`StoreError::Busy`] (10 s unless set).
pub fn set_busy_timeout(wait: std::time::Duration) {
    let ms = u64::try_from(wait.as_millis()).unwrap_or(u64::MAX);
    BUSY_TIMEOUT_MS.store(ms, std::sync::atomic::Ordering::Relaxed);
}

fn busy_timeout() -> std::time::Duration {
    std::time::Duration::from_millis(BUSY_TIMEOUT_MS.load(std::sync::atomic::Ordering::Relaxed))
}

/// `path` percent-encoded for an SQLite `file:` URI.
fn uri_path(path: &Path) -> String {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = String::new();
    for b in abs.as_os_str().as_encoded_bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                out.push(*b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

/// An open database.
pub struct Store {
    conn: Connection,
    path: PathBuf,
    /// Inside [`Store::atomically`]: writes nest as savepoints of its transaction.
    in_atomic: bool,
    /// A write inside [`Store::atomically`] changed `motions`: its snapshot
    /// blob is rewritten before the transaction commits.
    motions_dirty: bool,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Store").field("path", &self.path).finish()
    }
}

/// How a command opens its database.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenMode {
    /// Read and write; the file is created when missing (import).
    Create,
    /// Read and write an existing database (train, segment, remove); a missing
    /// file is [`StoreError::Missing`], never a new empty database.
    Existing,
    /// Read only (list, show, search, export, check): nothing is written, no
    /// side file is created where none can be, a missing file is an error.
    ReadOnly,
}

/// `PRAGMA application_id` of a buyofu database ("BYOF"), written when the file
/// is created; a file with another non-zero id is refused before anything is
/// written to it.
pub const APPLICATION_ID: i32 = 0x4259_4F46;

impl Store {
    /// Opens (creating if needed) the database at `path`, migrating an older
    /// schema or refusing a newer or foreign one.
    pub fn open(path: &Path) -> Result<Store, StoreError> {
        Self::open_with(path, OpenMode::Create)
    }

    /// Opens the database at `path` as `mode` says. A foreign SQLite file (other
    /// application id, or tables but no buyofu `meta`) is refused before any
    /// write, so its header stays byte-for-byte as it was.
    pub fn open_with(path: &Path, mode: OpenMode) -> Result<Store, StoreError> {
        use rusqlite::OpenFlags;
        if mode != OpenMode::Create && !path.exists() {
            return Err(StoreError::Missing {
                path: path.to_path_buf(),
            });
        }
        // SQLite opening a FIFO blocks until a writer appears, and a device
        // is no database: refused from the metadata, before any open.
        if let Ok(meta) = std::fs::metadata(path)
            && !meta.is_file()
        {
            return Err(StoreError::Schema {
                path: path.to_path_buf(),
                message: "not a regular file (a FIFO, device, socket or folder); a database is a regular file".into(),
            });
        }
        let conn = match mode {
            OpenMode::ReadOnly => Self::open_read_only(path)?,
            _ => Connection::open_with_flags(
                path,
                OpenFlags::SQLITE_OPEN_READ_WRITE
                    | OpenFlags::SQLITE_OPEN_CREATE
                    | OpenFlags::SQLITE_OPEN_NO_MUTEX
                    | OpenFlags::SQLITE_OPEN_URI,
            )
            .map_err(|e| StoreError::open(path, e))?,
        };
        Self::init(conn, path.to_path_buf(), mode)
    }

    /// A read-only connection. In a folder where the WAL side files can be
    /// neither found nor created (a read-only share), SQLite cannot open a WAL
    /// database normally; no writer can exist there either, so the file is then
    /// opened `immutable`.
    fn open_read_only(path: &Path) -> Result<Connection, StoreError> {
        use rusqlite::OpenFlags;
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_NO_MUTEX
            | OpenFlags::SQLITE_OPEN_URI;
        let conn =
            Connection::open_with_flags(path, flags).map_err(|e| StoreError::open(path, e))?;
        let probe: Result<i64, _> =
            conn.query_row("SELECT COUNT(*) FROM sqlite_master", [], |r| r.get(0));
        match probe {
            Ok(_) => Ok(conn),
            Err(rusqlite::Error::SqliteFailure(e, _))
                if matches!(
                    e.code,
                    rusqlite::ErrorCode::CannotOpen | rusqlite::ErrorCode::ReadOnly
                ) =>
            {
                drop(conn);
                let uri = format!("file:{}?immutable=1", uri_path(path));
                Connection::open_with_flags(uri, flags).map_err(|e| StoreError::open(path, e))
            }
            Err(e) => Err(StoreError::from_sql(path, e)),
        }
    }

    /// A private in-memory database (tests, evaluation).
    pub fn open_in_memory() -> Result<Store, StoreError> {
        let conn =
            Connection::open_in_memory().map_err(|e| StoreError::open(Path::new(":memory:"), e))?;
        Self::init(conn, PathBuf::from(":memory:"), OpenMode::Create)
    }

    fn init(conn: Connection, path: PathBuf, mode: OpenMode) -> Result<Store, StoreError> {
        conn.busy_timeout(busy_timeout())?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        let sql = |e| StoreError::from_sql(&path, e);
        // Read-only checks first: nothing is written to a file that is not ours.
        let fresh = schema::check_ours(&conn, &path).map_err(|e| e.with_path(&path))?;
        if mode == OpenMode::ReadOnly {
            if fresh {
                return Err(StoreError::Schema {
                    path,
                    message: "is empty: not a buyofu database yet (run `buyofu import` first)"
                        .into(),
                });
            }
            schema::check_version(&conn, &path).map_err(|e| e.with_path(&path))?;
            return Ok(Store::wrap(conn, path));
        }
        if path.as_os_str() != ":memory:" {
            let mode: String = conn
                .query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))
                .map_err(sql)?;
            if !mode.eq_ignore_ascii_case("wal") {
                return Err(StoreError::Schema {
                    path,
                    message: format!("could not switch to WAL (journal mode is {mode})"),
                });
            }
        }
        conn.pragma_update(None, "synchronous", "NORMAL")
            .map_err(sql)?;
        schema::ensure(&conn, &path).map_err(|e| e.with_path(&path))?;
        Ok(Store::wrap(conn, path))
    }

    fn wrap(conn: Connection, path: PathBuf) -> Store {
        Store {
            conn,
            path,
            in_atomic: false,
            motions_dirty: false,
        }
    }

    /// After a write to `motions` inside `conn`'s transaction (taken before the
    /// savepoint as `in_atomic`): bumps the generation, and rewrites the
    /// snapshot now unless [`Store::atomically`] will before it commits.
    /// Returns whether it is left to `atomically`.
    fn motions_written(conn: &Connection, in_atomic: bool) -> Result<bool, StoreError> {
        generation::bump(conn, generation::MOTIONS)?;
        if !in_atomic {
            motion_snapshot::write(conn)?;
        }
        Ok(in_atomic)
    }

    /// Runs `work` as ONE write transaction (`BEGIN IMMEDIATE`): every store
    /// write inside it (they nest as savepoints) commits together when `work`
    /// returns `Ok`, and is rolled back when it returns `Err` or the process
    /// dies first. An import with its dictionary rows, a segmentation with its
    /// re-indexing: each is whole or absent.
    pub fn atomically<T, E>(
        &mut self,
        work: impl FnOnce(&mut Store) -> Result<T, E>,
    ) -> Result<T, E>
    where
        E: From<StoreError>,
    {
        let path = self.path.clone();
        self.conn
            .execute_batch("BEGIN IMMEDIATE")
            .map_err(|e| StoreError::from_sql(&path, e))?;
        self.in_atomic = true;
        self.motions_dirty = false;
        let out = work(self);
        let dirty = std::mem::take(&mut self.motions_dirty);
        self.in_atomic = false;
        match out {
            Ok(v) => {
                if dirty && let Err(e) = motion_snapshot::write(&self.conn) {
                    let _ = self.conn.execute_batch("ROLLBACK");
                    return Err(e.with_path(&path).into());
                }
                failpoint::hit(failpoint::armed("before-commit"), 1);
                if let Err(e) = self.conn.execute_batch("COMMIT") {
                    let _ = self.conn.execute_batch("ROLLBACK");
                    return Err(StoreError::from_sql(&path, e).into());
                }
                Ok(v)
            }
            Err(e) => {
                let _ = self.conn.execute_batch("ROLLBACK");
                Err(e)
            }
        }
    }

    /// The file path (`:memory:` for an in-memory store).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every collection's name, in name order (as [`Store::collections`]
    /// lists them, without counting their motions).
    pub fn collection_names(&self) -> Result<Vec<String>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT name FROM collections ORDER BY name")?;
        let names = stmt
            .query_map([], |r| r.get(0))?
            .collect::<Result<Vec<String>, _>>()?;
        Ok(names)
    }

    /// Summaries of every collection (or just `only`).
    pub fn collections(&self, only: Option<&str>) -> Result<Vec<CollectionSummary>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT c.id, c.name,
                    (SELECT COUNT(*) FROM takes t WHERE t.collection_id = c.id),
                    (SELECT COUNT(*) FROM motions m JOIN takes t ON m.take_id = t.id WHERE t.collection_id = c.id),
                    (SELECT COALESCE(SUM(frames), 0) FROM takes t WHERE t.collection_id = c.id)
             FROM collections c WHERE (?1 IS NULL OR c.name = ?1) ORDER BY c.name",
        )?;
        let rows = stmt.query_map(params![only], |r| {
            Ok(CollectionSummary {
                id: r.get(0)?,
                name: r.get(1)?,
                takes: r.get::<_, i64>(2)? as u64,
                basic_motions: r.get::<_, i64>(3)? as u64,
                frames: r.get::<_, i64>(4)? as u64,
                performers: Vec::new(),
            })
        })?;
        let mut out: Vec<CollectionSummary> = rows.collect::<Result<_, _>>()?;
        let mut perf = self.conn.prepare(
            "SELECT DISTINCT performer FROM takes WHERE collection_id = ?1 AND performer IS NOT NULL ORDER BY performer",
        )?;
        for c in &mut out {
            c.performers = perf
                .query_map(params![c.id], |r| r.get(0))?
                .collect::<Result<_, _>>()?;
        }
        Ok(out)
    }

    /// The take of `collection` read from `source_path`, if there is one.
    pub fn take_in_collection(
        &self,
        collection: &str,
        source_path: &str,
    ) -> Result<Option<i64>, StoreError> {
        Ok(self
            .conn
            .query_row(
                "SELECT t.id FROM takes t JOIN collections c ON c.id = t.collection_id \
                 WHERE c.name = ?1 AND t.source_path = ?2",
                params![collection, source_path],
                |r| r.get(0),
            )
            .optional()?)
    }

    /// The id of a collection by name.
    pub fn collection_id(&self, name: &str) -> Result<Option<i64>, StoreError> {
        Ok(self
            .conn
            .query_row(
                "SELECT id FROM collections WHERE name = ?1",
                params![name],
                |r| r.get(0),
            )
            .optional()?)
    }

    /// One take's record.
    pub fn take(&self, id: i64) -> Result<Option<TakeRecord>, StoreError> {
        self.record_by_id(records::TAKE_SELECT, "t", id, records::take_from_row)
    }

    /// The row of `select` (a query over table alias `alias`) whose id is `id`.
    fn record_by_id<T>(
        &self,
        select: &str,
        alias: &str,
        id: i64,
        from_row: fn(&rusqlite::Row<'_>) -> rusqlite::Result<T>,
    ) -> Result<Option<T>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(&format!("{select} WHERE {alias}.id = ?1"))?;
        Ok(stmt.query_row(params![id], from_row).optional()?)
    }

    /// Every take of the given collections (all when empty), by id.
    pub fn takes(&self, collections: &[String]) -> Result<Vec<TakeRecord>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(&format!("{} ORDER BY t.id", records::TAKE_SELECT))?;
        let all: Vec<TakeRecord> = stmt
            .query_map([], records::take_from_row)?
            .collect::<Result<_, _>>()?;
        Ok(all
            .into_iter()
            .filter(|t| collections.is_empty() || collections.contains(&t.collection))
            .collect())
    }

    /// A take's standardised frames.
    pub fn take_frames(
        &self,
        take_id: i64,
    ) -> Result<crate::standardise::StandardisedTake, StoreError> {
        let t = self.take(take_id)?.ok_or(StoreError::NoSuchTake(take_id))?;
        let (points, rest): (Vec<u8>, Vec<u8>) = self.conn.query_row(
            "SELECT points, rest FROM take_frames WHERE take_id = ?1",
            params![take_id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )?;
        let points = blob::points_from_bytes(&points)
            .ok_or(StoreError::Corrupt(format!("take {take_id}: frames blob")))?;
        let rest = blob::points_from_bytes(&rest)
            .ok_or(StoreError::Corrupt(format!("take {take_id}: rest blob")))?;
        Ok(crate::standardise::StandardisedTake {
            fps: t.fps,
            n_frames: t.frames as usize,
            points,
            rest,
            own_leg_m: t.own_leg_m,
            metres_per_unit: t.metres_per_unit,
            body_map: t.body_map.clone(),
            up_axis: t.up_axis.clone(),
            units: t.units.clone(),
            warnings: Vec::new(),
        })
    }

    /// One basic motion.
    pub fn motion(&self, id: i64) -> Result<Option<MotionRecord>, StoreError> {
        self.record_by_id(records::MOTION_SELECT, "m", id, records::motion_from_row)
    }

    /// Basic motions matching a filter, by id.
    pub fn motions(&self, filter: &MotionFilter) -> Result<Vec<MotionRecord>, StoreError> {
        let mut sql = format!("{} WHERE 1=1", records::MOTION_SELECT);
        if let Some(s) = filter.source {
            sql.push_str(&format!(" AND m.source = '{}'", s.as_str()));
        }
        if let Some(t) = filter.take {
            sql.push_str(&format!(" AND m.take_id = {t}"));
        }
        sql.push_str(" ORDER BY m.id");
        let mut stmt = self.conn.prepare(&sql)?;
        let all: Vec<MotionRecord> = stmt
            .query_map([], records::motion_from_row)?
            .collect::<Result<_, _>>()?;
        Ok(all
            .into_iter()
            .filter(|m| filter.collections.is_empty() || filter.collections.contains(&m.collection))
            .collect())
    }

    /// Every motion's span and name, ascending id (one pass over `motions`,
    /// no join: the catalogue of a search).
    pub fn motion_spans(&self) -> Result<Vec<MotionSpan>, StoreError> {
        let mut all = Vec::new();
        self.for_each_motion_span(|m| all.push(m))?;
        Ok(all)
    }

    /// Every motion's span in id order, handed to `f` one at a time (a
    /// catalogue of 10^6 motions is built without a second list of them).
    /// Returns how many there were.
    pub fn for_each_motion_span(&self, mut f: impl FnMut(MotionSpan)) -> Result<usize, StoreError> {
        if let Some(n) = motion_snapshot::for_each(&self.conn, &mut f)? {
            return Ok(n);
        }
        self.for_each_motion_span_in_table(f)
    }

    /// [`Store::for_each_motion_span`] in one pass, for a caller that can
    /// start over: `start` is called before the first span of each attempt
    /// (with the count of spans to follow when it is known) and must drop
    /// whatever the attempt before handed over. A snapshot blob found damaged
    /// part-way is abandoned for the table that way, with no second pass
    /// over a sound one.
    pub fn for_each_motion_span_restartable(
        &self,
        mut start: impl FnMut(Option<usize>),
        mut f: impl FnMut(MotionSpan),
    ) -> Result<usize, StoreError> {
        if let Some(n) = motion_snapshot::for_each_restartable(&self.conn, &mut start, &mut f)? {
            return Ok(n);
        }
        start(None);
        self.for_each_motion_span_in_table(f)
    }

    /// [`Store::for_each_motion_span`] from the `motions` table itself, never
    /// its snapshot blob (tests compare the two).
    pub fn for_each_motion_span_in_table(
        &self,
        f: impl FnMut(MotionSpan),
    ) -> Result<usize, StoreError> {
        records::for_each_span_in_table(&self.conn, f)
    }

    /// A value from the `meta` table.
    pub fn meta(&self, key: &str) -> Result<Option<String>, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT value FROM meta WHERE key = ?1", params![key], |r| {
                r.get(0)
            })
            .optional()?)
    }

    /// Database file size in bytes (main file plus WAL), 0 in memory.
    pub fn file_bytes(&self) -> u64 {
        let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
        let mut wal = self.path.clone().into_os_string();
        wal.push("-wal");
        size(&self.path) + size(Path::new(&wal))
    }
}
