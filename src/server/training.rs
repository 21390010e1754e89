//! Training from the page: one job at a time, in the server's process on a
//! thread of its own (never a search lane or a request's thread), so searches
//! go on answering from the old model until the new one commits (the read
//! connections see the last committed state; `PRAGMA data_version` then
//! reloads the searcher). `GET /api/train` reads the job's state.

use crate::engine::TrainOptions;
use crate::features::Part;
use crate::store::{OpenMode, Store};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A job's state, as `GET /api/train` says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TrainState {
    /// No training was started since the server started.
    Idle,
    /// Training now.
    Running,
    /// The last training committed.
    Done,
    /// The last training failed (nothing was changed).
    Failed,
}

/// What `GET /api/train` answers (besides the labels count it adds).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrainStatus {
    /// The state.
    pub state: TrainState,
    /// What it is doing: `fitting part whole (1 of 6)`, `indexing`, ...
    pub phase: Option<String>,
    /// How far, 0 to 100.
    pub percent: f64,
    /// Why it failed.
    pub error: Option<String>,
    /// Seconds since it started.
    pub elapsed_s: Option<f64>,
    /// Estimated seconds left (from the time per part so far).
    pub eta_s: Option<f64>,
}

#[derive(Debug)]
struct Job {
    status: TrainStatus,
    started: Option<Instant>,
}

/// The server's training job.
#[derive(Debug)]
pub struct Training {
    job: Mutex<Job>,
}

impl Default for Training {
    fn default() -> Self {
        Training {
            job: Mutex::new(Job {
                status: TrainStatus {
                    state: TrainState::Idle,
                    phase: None,
                    percent: 0.0,
                    error: None,
                    elapsed_s: None,
                    eta_s: None,
                },
                started: None,
            }),
        }
    }
}

/// Share of the progress bar the fitting of the parts takes (the indexing
/// takes the rest).
const FIT_SHARE: f64 = 80.0;

impl Training {
    fn lock(&self) -> std::sync::MutexGuard<'_, Job> {
        self.job.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The job's state now.
    pub fn status(&self) -> TrainStatus {
        let j = self.lock();
        let mut s = j.status.clone();
        if let (TrainState::Running, Some(t0)) = (s.state, j.started) {
            let el = t0.elapsed().as_secs_f64();
            s.elapsed_s = Some(el);
            s.eta_s = (s.percent > 0.0).then(|| el * (100.0 - s.percent) / s.percent);
        }
        s
    }

    /// Starts training `db` with the options of its last training (or the
    /// defaults), unless a training runs; `false` when one already runs.
    pub fn start(self: &Arc<Self>, db: PathBuf) -> bool {
        {
            let mut j = self.lock();
            if j.status.state == TrainState::Running {
                return false;
            }
            j.status = TrainStatus {
                state: TrainState::Running,
                phase: Some("reading the labelled motions".into()),
                percent: 0.0,
                error: None,
                elapsed_s: None,
                eta_s: None,
            };
            j.started = Some(Instant::now());
        }
        let me = Arc::clone(self);
        let spawned = std::thread::Builder::new()
            .name("buyofu-train".into())
            .spawn(move || {
                let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| me.run(&db)))
                    .unwrap_or_else(|_| Err("training panicked inside the server".into()));
                let mut j = me.lock();
                let elapsed = j.started.map(|t| t.elapsed().as_secs_f64());
                j.status.elapsed_s = elapsed;
                j.status.eta_s = None;
                match out {
                    Ok(()) => {
                        j.status.state = TrainState::Done;
                        j.status.percent = 100.0;
                        j.status.phase = Some("committed".into());
                    }
                    Err(e) => {
                        j.status.state = TrainState::Failed;
                        j.status.error = Some(e);
                    }
                }
            });
        if let Err(e) = spawned {
            let mut j = self.lock();
            j.status.state = TrainState::Failed;
            j.status.error = Some(format!("could not start the training thread: {e}"));
        }
        true
    }

    fn run(&self, db: &std::path::Path) -> Result<(), String> {
        // Tests of a running training: `BUYOFU_PAUSE=serve-train=MS`.
        crate::store::failpoint::pause("serve-train");
        let mut store = Store::open_with(db, OpenMode::Existing).map_err(|e| e.to_string())?;
        let opts = options_of(&store).map_err(|e| e.to_string())?;
        let parts: Vec<&'static str> = opts.parts.iter().map(|p| p.name()).collect();
        let progress = |done: usize, total: usize| {
            let mut j = self.lock();
            if done < total {
                j.status.phase = Some(format!(
                    "fitting part {} ({} of {total})",
                    parts[done],
                    done + 1
                ));
                j.status.percent = FIT_SHARE * done as f64 / total.max(1) as f64;
            } else {
                j.status.phase = Some("indexing every motion".into());
                j.status.percent = FIT_SHARE;
            }
        };
        crate::engine::train_with_progress(&mut store, &opts, &progress)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

/// The options of the database's last training (its features, CLAFIC
/// configuration, collections and parts), or the defaults of `buyofu train`.
fn options_of(store: &Store) -> Result<TrainOptions, crate::store::StoreError> {
    let mut opts = TrainOptions::default();
    let parts = store.indexed_parts()?;
    let first = parts
        .iter()
        .find(|p| **p == Part::Whole)
        .or(parts.first())
        .copied();
    if let Some(p) = first
        && let Some((_, info)) = store.model(p)?
    {
        opts.config = info.config;
        opts.features = info.features.clone();
        opts.from = info.from.clone();
        opts.parts = parts;
    }
    Ok(opts)
}
