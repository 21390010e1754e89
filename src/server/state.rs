//! The server's state: a few read-only connections to the database, kept open,
//! each noticing other processes' commits, and the one place that searches.
//!
//! Every request runs inside one read transaction on one connection
//! ([`Store::read_snapshot`]), so it sees one committed state: an import that
//! commits meanwhile is seen whole by the next request, never half. A
//! connection's cache is dropped when `PRAGMA data_version` says another
//! process committed; a connection whose file was replaced (another inode, or
//! gone) is reopened; a missing database is retried at every request, so the
//! page starts explaining what to run and works once the data is there.

use super::error::ApiError;
use super::lanes::{LaneError, Lanes};
use crate::engine::like::{LikeExample, LikeGallery};
use crate::engine::vocabulary::TrainedWords;
use crate::engine::{EngineError, SearchOptions, SearchOutput, Searcher};
use crate::features::Part;
use crate::store::{DataStamp, OpenMode, Store, failpoint};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::time::Duration;

/// What a connection keeps between requests; dropped when the data changes.
#[derive(Debug, Default)]
pub struct Cache {
    /// Each part's vocabulary (the page asks for it at every load).
    pub vocabulary: HashMap<Part, Arc<TrainedWords>>,
}

/// One pooled connection.
#[derive(Debug, Default)]
struct Slot {
    store: Option<Store>,
    /// The file's identity when opened (device, inode), to notice a replaced file.
    file_id: Option<(u64, u64)>,
    /// `PRAGMA data_version` at the last request.
    seen: Option<i64>,
    cache: Cache,
}

/// The loaded searcher and the connection that notices commits for it.
#[derive(Debug, Default)]
struct Hot {
    store: Option<Store>,
    file_id: Option<(u64, u64)>,
    /// `PRAGMA data_version` of `store` when `searcher` was loaded.
    seen: Option<i64>,
    searcher: Option<Arc<Searcher>>,
}

/// The "more like this" gallery of one part, with the committed state it was
/// loaded from.
#[derive(Debug)]
struct LikeCache {
    stamp: DataStamp,
    gallery: Arc<LikeGallery>,
}

/// The file's (device, inode), or `None` when it is missing.
fn file_id(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::metadata(path).ok().map(|m| (m.len(), 0))
    }
}

/// The answer to a request whose handler panicked (the server goes on).
fn panicked() -> ApiError {
    ApiError::internal("the request failed inside the server (a panic); the server goes on")
}

/// Shared by every handler.
#[derive(Debug)]
pub struct AppState {
    db: PathBuf,
    slots: Vec<Mutex<Slot>>,
    next: AtomicUsize,
    hot: Mutex<Hot>,
    /// The last "more like this" gallery (one part at a time: at 10^6
    /// candidates it holds about 0.6 GB).
    like: Mutex<Option<LikeCache>>,
    /// Galleries loaded so far (`/api/status` reports it).
    like_loads: AtomicUsize,
    request_timeout: Duration,
    /// Where word searches run, in arrival order (see [`super::lanes`]).
    lanes: Lanes,
    /// The training started from the page (see [`super::training`]).
    training: Arc<super::training::Training>,
}

impl AppState {
    /// State over `db` with `connections` pooled connections (at least one)
    /// and one search lane per core (at most [`super::limits::LANES`]).
    /// Fails only when the OS refuses the lanes' threads.
    pub fn new(
        db: PathBuf,
        connections: usize,
        request_timeout: Duration,
    ) -> std::io::Result<Self> {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2);
        let lanes = Lanes::new(
            cores.min(super::limits::LANES),
            super::limits::MAX_QUEUED_SEARCHES,
        )?;
        Ok(AppState {
            db,
            slots: (0..connections.max(1))
                .map(|_| Mutex::new(Slot::default()))
                .collect(),
            next: AtomicUsize::new(0),
            hot: Mutex::new(Hot::default()),
            like: Mutex::new(None),
            like_loads: AtomicUsize::new(0),
            request_timeout,
            lanes,
            training: Arc::default(),
        })
    }

    /// The database file served.
    pub fn db(&self) -> &Path {
        &self.db
    }

    /// A free connection slot if there is one, else the next one in turn
    /// (waiting for it). A slot poisoned by a panic is reset (reopened).
    fn slot(&self) -> MutexGuard<'_, Slot> {
        let n = self.slots.len();
        let first = self.next.fetch_add(1, Ordering::Relaxed) % n;
        for k in 0..n {
            match self.slots[(first + k) % n].try_lock() {
                Ok(g) => return g,
                Err(TryLockError::Poisoned(p)) => {
                    let mut g = p.into_inner();
                    *g = Slot::default();
                    return g;
                }
                Err(TryLockError::WouldBlock) => {}
            }
        }
        self.slots[first].lock().unwrap_or_else(|p| {
            let mut g = p.into_inner();
            *g = Slot::default();
            g
        })
    }

    /// Runs `work` on one connection inside one read transaction, with that
    /// connection's cache (emptied first when another process has committed).
    /// Blocking: call it through [`AppState::blocking`].
    pub fn read<T>(
        &self,
        work: impl FnOnce(&Store, &mut Cache) -> Result<T, ApiError>,
    ) -> Result<T, ApiError> {
        let mut guard = self.slot();
        let slot = &mut *guard;
        let now = file_id(&self.db);
        if slot.store.is_some() && slot.file_id != now {
            *slot = Slot::default();
        }
        if slot.store.is_none() {
            slot.store = Some(Store::open_with(&self.db, OpenMode::ReadOnly)?);
            slot.file_id = now;
        }
        let Slot {
            store: Some(store),
            seen,
            cache,
            ..
        } = slot
        else {
            return Err(ApiError::internal("database connection lost"));
        };
        let version = store.data_version()?;
        if *seen != Some(version) {
            *cache = Cache::default();
            *seen = Some(version);
        }
        failpoint::pause("serve-read");
        store.read_snapshot(|s| work(s, cache))
    }

    /// Runs `work` on a blocking thread, answering 503 when it takes longer
    /// than the request time limit and 500 when it panics (the server goes on).
    pub async fn blocking<T: Send + 'static>(
        self: &Arc<Self>,
        work: impl FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let st = Arc::clone(self);
        let task = tokio::task::spawn_blocking(move || work(&st));
        match tokio::time::timeout(self.request_timeout, task).await {
            Err(_) => Err(self.over_time()),
            Ok(Err(_)) => Err(panicked()),
            Ok(Ok(r)) => r,
        }
    }

    /// The answer to a request that took longer than the time limit.
    fn over_time(&self) -> ApiError {
        ApiError::unavailable(format!(
            "the request took longer than the server's limit of {} ms; try a narrower query",
            self.request_timeout.as_millis()
        ))
    }

    /// Runs `work` in a search lane (queued behind every search asked
    /// before it; see [`super::lanes`]), with the same answers as
    /// [`AppState::blocking`] for a time-out and a panic, and 503 when the
    /// queue is full.
    pub async fn in_lane<T: Send + 'static>(
        self: &Arc<Self>,
        work: impl FnOnce(&AppState) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let st = Arc::clone(self);
        let task = self.lanes.run(move || work(&st));
        match tokio::time::timeout(self.request_timeout, task).await {
            Err(_) => Err(self.over_time()),
            Ok(Err(LaneError::Full)) => Err(ApiError::unavailable(format!(
                "the server already has {} searches waiting; try again in a moment",
                super::limits::MAX_QUEUED_SEARCHES
            ))),
            Ok(Err(LaneError::Panicked)) => Err(panicked()),
            Ok(Err(LaneError::Closed)) => Err(ApiError::unavailable("the server is stopping")),
            Ok(Ok(r)) => r,
        }
    }

    /// The one search call of the server: CLAFIC queries rank in the loaded
    /// [`Searcher`] (every part's columns in memory, reloaded when another
    /// process has committed); the baseline, which re-trains from frames,
    /// runs on `store`.
    pub fn search(
        &self,
        store: &Store,
        query: &str,
        opts: &SearchOptions,
    ) -> Result<SearchOutput, EngineError> {
        if opts.rank.method != crate::rank::Method::Clafic {
            return crate::engine::search(store, query, opts);
        }
        self.searcher()?.search(query, opts)
    }

    /// The searcher of the newest committed state, loaded on first use and
    /// again after another process's commit (requests wait for a reload; a
    /// reload reads one snapshot, so it never holds half of an import).
    pub fn searcher(&self) -> Result<Arc<Searcher>, EngineError> {
        let mut guard = self.hot.lock().unwrap_or_else(|p| {
            let mut g = p.into_inner();
            *g = Hot::default();
            g
        });
        let hot = &mut *guard;
        let now = file_id(&self.db);
        if hot.store.is_some() && hot.file_id != now {
            *hot = Hot::default();
        }
        if hot.store.is_none() {
            hot.file_id = now;
        }
        let store: &Store = match &mut hot.store {
            Some(s) => s,
            none => none.insert(Store::open_with(&self.db, OpenMode::ReadOnly)?),
        };
        let version = store.data_version()?;
        match &hot.searcher {
            Some(s) if hot.seen == Some(version) => Ok(Arc::clone(s)),
            _ => {
                // Drop the old one first: two loaded states at once would double the memory.
                hot.searcher = None;
                let s = Arc::new(Searcher::load(store)?);
                hot.searcher = Some(Arc::clone(&s));
                hot.seen = Some(version);
                Ok(s)
            }
        }
    }

    /// "More like this" stored motion `id`, from the gallery kept for the
    /// committed state `store`'s snapshot reads (loaded, and kept, when there
    /// is none for that state and part: the first query after a commit pays
    /// the load, about 1.1 s at 10^6 candidates, the others about 20 ms).
    ///
    /// The gallery is matched by the state's [`DataStamp`] read inside this
    /// request's snapshot, so a request never mixes a gallery of one state
    /// with motions or poses of another, whichever connection it runs on.
    pub fn like(
        &self,
        store: &Store,
        id: i64,
        opts: &SearchOptions,
    ) -> Result<SearchOutput, EngineError> {
        let stamp = store.data_stamp()?;
        let method = crate::index::like::DEFAULT_METHOD;
        // Held while loading: concurrent first queries wait for one load
        // instead of each holding a gallery.
        let mut guard = self.like.lock().unwrap_or_else(|p| {
            let mut g = p.into_inner();
            *g = None;
            g
        });
        let (gallery, load_ms) = match &*guard {
            Some(c)
                if c.stamp == stamp
                    && c.gallery.part() == opts.part
                    && c.gallery.method() == method =>
            {
                (Arc::clone(&c.gallery), 0.0)
            }
            _ => {
                // Drop the old one first: two galleries at once would double the memory.
                *guard = None;
                crate::engine::check_collections(store, &opts.collections)?;
                opts.check()?;
                let g = Arc::new(LikeGallery::load(store, opts.part, method)?);
                self.like_loads.fetch_add(1, Ordering::Relaxed);
                let ms = g.load_ms();
                *guard = Some(LikeCache {
                    stamp,
                    gallery: Arc::clone(&g),
                });
                (g, ms)
            }
        };
        drop(guard);
        crate::engine::like::search_like_in(
            store,
            &gallery,
            &LikeExample::Motion(id),
            opts,
            crate::index::refine::DEFAULT_REFINE,
            load_ms,
        )
    }

    /// How many search lanes answer word searches (one per core).
    pub fn search_lanes(&self) -> usize {
        self.lanes.lanes()
    }

    /// How many "more like this" galleries were loaded since the start (one
    /// per committed state and part asked for).
    pub fn like_loads(&self) -> usize {
        self.like_loads.load(Ordering::Relaxed)
    }

    /// The vocabulary of `part`, from the connection's cache when the data
    /// has not changed.
    pub fn vocabulary(
        &self,
        store: &Store,
        cache: &mut Cache,
        part: Part,
    ) -> Result<Arc<TrainedWords>, EngineError> {
        if let Some(v) = cache.vocabulary.get(&part) {
            return Ok(Arc::clone(v));
        }
        let v = Arc::new(crate::engine::vocabulary::vocabulary(store, part)?);
        cache.vocabulary.insert(part, Arc::clone(&v));
        Ok(v)
    }
}

impl AppState {
    /// The longest time one request may take.
    pub fn request_timeout(&self) -> Duration {
        self.request_timeout
    }

    /// The server's training job.
    pub fn training(&self) -> &Arc<super::training::Training> {
        &self.training
    }
}
