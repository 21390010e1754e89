//! `buyofu serve`: one web page to search, watch and download basic motions,
//! over an HTTP API whose JSON shapes are the CLI's (`search --json`, `show
//! --json`, `list --json`, `words --json`).
//!
//! Layout: [`state`] holds the read-only database connections and the one
//! search call; [`routes`] maps paths to handlers ([`routes::api`]) and puts the
//! limits around them; [`frames`] and [`timeline`] build the payloads that have
//! no CLI counterpart; [`params`] parses query strings strictly; [`limits`]
//! states every bound; [`page`] holds the page's assets, compiled into the
//! binary (no CDN, no build step).
//!
//! Safety: the caller chooses the address (loopback unless `public`); reads
//! use read-only connections, and writes exist only with `allow_writes`, for
//! the token's holder ([`guard`]); no request names a file; query
//! length, `top`, request size and time are bounded; a panicking handler is a
//! 500 and the server goes on.

pub mod error;
pub mod frames;
pub mod guard;
pub mod lanes;
pub mod limits;
pub mod page;
pub mod params;
pub mod routes;
pub mod state;
pub mod timeline;
pub mod training;

pub use error::ApiError;
pub use state::AppState;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// What to serve, and where.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// The database file (opened read-only, lazily: it may appear later).
    pub db: PathBuf,
    /// Address to bind; port 0 picks a free port.
    pub addr: SocketAddr,
    /// Longest time one request may take before it is answered 503.
    pub request_timeout: Duration,
    /// Take label and training writes from the token's holder (default off).
    pub allow_writes: bool,
    /// Serve a non-loopback address, the token needed for reads too (default off).
    pub public: bool,
}

impl ServeOptions {
    /// `db` on `addr` with the default limits.
    pub fn new(db: PathBuf, addr: SocketAddr) -> Self {
        ServeOptions {
            db,
            addr,
            request_timeout: limits::REQUEST_TIMEOUT,
            allow_writes: false,
            public: false,
        }
    }
}

/// Errors of starting the server.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServeError {
    /// The address could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// A non-loopback address without `public`.
    #[error(
        "{0} is not a loopback address: serving it needs --public (and then every request needs the token)"
    )]
    NotLoopback(SocketAddr),
    /// The async runtime or the accept loop failed.
    #[error("server failed: {0}")]
    Io(#[from] std::io::Error),
}

/// A bound, not yet serving, server: its address is known (for printing the
/// URL) before [`Bound::run`] starts answering.
#[derive(Debug)]
pub struct Bound {
    listener: std::net::TcpListener,
    state: Arc<AppState>,
    guard: Arc<guard::Guard>,
}

/// Binds `opts.addr` and prepares the state (no database is opened yet).
pub fn bind(opts: &ServeOptions) -> Result<Bound, ServeError> {
    if !opts.addr.ip().is_loopback() && !opts.public {
        return Err(ServeError::NotLoopback(opts.addr));
    }
    let token = match opts.allow_writes || opts.public {
        true => Some(guard::new_token()?),
        false => None,
    };
    let bind_err = |source| ServeError::Bind {
        addr: opts.addr,
        source,
    };
    let listener = std::net::TcpListener::bind(opts.addr).map_err(bind_err)?;
    listener.set_nonblocking(true).map_err(bind_err)?;
    let local = listener.local_addr()?;
    Ok(Bound {
        guard: Arc::new(guard::Guard::new(
            local,
            token,
            opts.allow_writes,
            opts.public,
        )),
        listener,
        state: Arc::new(AppState::new(
            opts.db.clone(),
            limits::CONNECTIONS,
            opts.request_timeout,
        )?),
    })
}

impl Bound {
    /// The address actually bound (with the port picked for port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, ServeError> {
        Ok(self.listener.local_addr()?)
    }

    /// The token writes (and a public server's reads) must carry.
    pub fn token(&self) -> Option<&str> {
        self.guard.token()
    }

    /// Serves until the process ends, on a runtime of its own (one worker per
    /// core, at most [`limits::WORKERS`]; database reads run on blocking threads).
    pub fn run(self) -> Result<(), ServeError> {
        let workers = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2)
            .min(limits::WORKERS);
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(workers)
            .enable_all()
            .build()?;
        rt.block_on(async move {
            let listener = tokio::net::TcpListener::from_std(self.listener)?;
            axum::serve(listener, routes::router(self.state, self.guard)).await
        })?;
        Ok(())
    }

    /// Starts [`Bound::run`] on a background thread (tests, benches) and returns
    /// the address; the server lives until the process ends.
    pub fn spawn(self) -> Result<SocketAddr, ServeError> {
        let addr = self.local_addr()?;
        std::thread::spawn(move || {
            if let Err(e) = self.run() {
                eprintln!("buyofu serve: {e}");
            }
        });
        Ok(addr)
    }
}
