//! `buyofu._native`: the Rust side of the Python package. A thin layer over
//! the library's engine: every call opens the database in the mode it needs
//! (import creates it, train and segment write, the rest read), releases the
//! GIL for its work, and answers with the JSON contract shapes of the CLI,
//! which the pure-Python layer (`buyofu/__init__.py`) turns into objects.
//! Errors become the package's exceptions with their causes' fields
//! (`FormatError.file/line/column`); nothing here panics on any input.

use buyofu::engine::{
    self, EngineError, LikeExample, SearchOptions, SegmentOptions, TrainOptions, listing,
};
use buyofu::features::Part;
use buyofu::ingest::{ImportOptions, IngestError, datasets::Dataset};
use buyofu::store::{MotionSource, OpenMode, Store, StoreError};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

create_exception!(_native, BuyofuError, PyException, "Any failure of buyofu.");
create_exception!(
    _native,
    FormatError,
    BuyofuError,
    "A file did not parse: `file`, `line` and `column` say where (None when unknown)."
);
create_exception!(
    _native,
    StoreError_,
    BuyofuError,
    "The database could not be opened, read or written."
);

/// A Python exception for an error, with its position where it has one.
fn format_error(py: Python<'_>, message: String, file: &str, pos: Option<(usize, usize)>) -> PyErr {
    let err = FormatError::new_err(message);
    let v = err.value(py);
    let _ = v.setattr("file", file);
    let _ = v.setattr("line", pos.map(|p| p.0));
    let _ = v.setattr("column", pos.map(|p| p.1));
    err
}

fn ingest_err(e: &IngestError) -> PyErr {
    Python::attach(|py| match e {
        IngestError::Format(f) => format_error(
            py,
            e.to_string(),
            f.file(),
            f.pos().map(|p| (p.line, p.column)),
        ),
        IngestError::Labels(_) | IngestError::Adapter { .. } | IngestError::Standardise { .. } => {
            format_error(py, e.to_string(), "", None)
        }
        IngestError::Io { file, .. } => format_error(py, e.to_string(), file, None),
        IngestError::Store(_) => StoreError_::new_err(e.to_string()),
        _ => BuyofuError::new_err(e.to_string()),
    })
}

fn engine_err(e: EngineError) -> PyErr {
    match &e {
        EngineError::Store(_) => StoreError_::new_err(e.to_string()),
        EngineError::Param { .. }
        | EngineError::Label { .. }
        | EngineError::UnknownCollection { .. }
        | EngineError::Rank(_)
        | EngineError::Features(_)
        | EngineError::Segment(_) => PyValueError::new_err(e.to_string()),
        EngineError::Format(f) => Python::attach(|py| {
            format_error(
                py,
                e.to_string(),
                f.file(),
                f.pos().map(|p| (p.line, p.column)),
            )
        }),
        EngineError::Import(i) => ingest_err(i),
        EngineError::File { file, .. }
        | EngineError::Span { file, .. }
        | EngineError::Io { file, .. } => {
            Python::attach(|py| format_error(py, e.to_string(), file, None))
        }
        _ => BuyofuError::new_err(e.to_string()),
    }
}

fn store_err(e: StoreError) -> PyErr {
    StoreError_::new_err(e.to_string())
}

fn json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| BuyofuError::new_err(e.to_string()))
}

fn part_of(p: Option<&str>) -> PyResult<Part> {
    match p {
        None => Ok(Part::Whole),
        Some(s) => Part::from_name(s).ok_or_else(|| {
            PyValueError::new_err(format!(
                "part `{s}`: expected one of whole, head, right-arm, left-arm, chest, legs"
            ))
        }),
    }
}

fn source_of(s: Option<&str>) -> PyResult<Option<MotionSource>> {
    match s {
        None | Some("all") => Ok(None),
        Some(x) => MotionSource::from_name(x).map(Some).ok_or_else(|| {
            PyValueError::new_err(format!("source `{x}`: expected manual, auto or all"))
        }),
    }
}

/// Calls `progress(done, total)` with the GIL taken back; a failing callback
/// is reported once it returns (the work goes on).
fn report(progress: &Option<Py<PyAny>>, done: usize, total: usize) {
    if let Some(cb) = progress {
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (done, total)) {
                e.print(py);
            }
        });
    }
}

/// A database file (created by the first import).
#[pyclass(module = "buyofu._native", frozen)]
struct Database {
    path: PathBuf,
}

impl Database {
    fn open(&self, mode: OpenMode) -> PyResult<Store> {
        Store::open_with(&self.path, mode).map_err(store_err)
    }
}

#[pymethods]
impl Database {
    #[new]
    fn new(path: PathBuf) -> Self {
        Database { path }
    }

    /// The database's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// Imports files or folders as one transaction; returns the import JSON.
    #[pyo3(signature = (paths, collection=None, labels=None, dataset=None, performer=None, skeleton=None, skip_bad=false, skip_existing=false, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn import_takes(
        &self,
        py: Python<'_>,
        paths: Vec<PathBuf>,
        collection: Option<String>,
        labels: Option<Vec<PathBuf>>,
        dataset: Option<String>,
        performer: Option<String>,
        skeleton: Option<PathBuf>,
        skip_bad: bool,
        skip_existing: bool,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<String> {
        if paths.is_empty() {
            return Err(PyValueError::new_err(
                "paths: give at least one file or folder",
            ));
        }
        let dataset = match dataset.as_deref() {
            None => None,
            Some(d) => Some(Dataset::from_name(d).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "dataset `{d}`: expected one of bandai, hdm05, mocap6, synth"
                ))
            })?),
        };
        let mut opts = ImportOptions {
            dataset,
            labels: labels.unwrap_or_default(),
            performer,
            skeleton,
            skip_bad,
            skip_existing,
            ..Default::default()
        };
        if let Some(c) = collection {
            opts.collection = c;
        }
        let path = self.path.clone();
        py.detach(move || {
            let mut store = Store::open_with(&path, OpenMode::Create).map_err(store_err)?;
            let done = std::sync::atomic::AtomicUsize::new(0);
            let tick = || {
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                report(&progress, d, 0);
            };
            // Imported and, when the database is trained, indexed at once.
            let s = engine::register::import_and_index(&mut store, &paths, &opts, &tick)
                .map_err(|e| ingest_err(&e))?;
            json(&s)
        })
    }

    /// Learns the word-pair subspaces; returns the train JSON.
    #[pyo3(signature = (collections=None, parts=None, progress=None))]
    fn train(
        &self,
        py: Python<'_>,
        collections: Option<Vec<String>>,
        parts: Option<Vec<String>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<String> {
        let mut opts = TrainOptions {
            from: collections.unwrap_or_default(),
            ..Default::default()
        };
        if let Some(ps) = parts {
            opts.parts = ps
                .iter()
                .map(|p| part_of(Some(p)))
                .collect::<PyResult<Vec<_>>>()?;
        }
        let mut store = self.open(OpenMode::Existing)?;
        py.detach(move || {
            let s = engine::train_with_progress(&mut store, &opts, &|d, t| report(&progress, d, t))
                .map_err(engine_err)?;
            json(&s)
        })
    }

    /// Cuts candidate motions from the takes; returns the segment JSON.
    #[pyo3(signature = (collections=None, progress=None))]
    fn segment(
        &self,
        py: Python<'_>,
        collections: Option<Vec<String>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<String> {
        let opts = SegmentOptions {
            collections: collections.unwrap_or_default(),
            ..Default::default()
        };
        let mut store = self.open(OpenMode::Existing)?;
        py.detach(move || {
            let s =
                engine::segment_with_progress(&mut store, &opts, &|d, t| report(&progress, d, t))
                    .map_err(engine_err)?;
            json(&s)
        })
    }

    /// A word query; returns the search JSON.
    #[pyo3(signature = (query, top=10, source=None, part=None, collections=None, explain=false))]
    #[allow(clippy::too_many_arguments)]
    fn search(
        &self,
        py: Python<'_>,
        query: String,
        top: usize,
        source: Option<String>,
        part: Option<String>,
        collections: Option<Vec<String>>,
        explain: bool,
    ) -> PyResult<String> {
        let opts = search_options(top, source, part, collections, explain)?;
        let store = self.open(OpenMode::ReadOnly)?;
        py.detach(move || json(&engine::search(&store, &query, &opts).map_err(engine_err)?))
    }

    /// Query by example: a stored motion id or a BVH/AMC file; returns the search JSON.
    #[pyo3(signature = (motion=None, path=None, skeleton=None, frames=None, top=10, source=None, part=None, collections=None))]
    #[allow(clippy::too_many_arguments)]
    fn like(
        &self,
        py: Python<'_>,
        motion: Option<i64>,
        path: Option<PathBuf>,
        skeleton: Option<PathBuf>,
        frames: Option<(usize, usize)>,
        top: usize,
        source: Option<String>,
        part: Option<String>,
        collections: Option<Vec<String>>,
    ) -> PyResult<String> {
        let example = match (motion, path) {
            (Some(id), None) => LikeExample::Motion(id),
            (None, Some(path)) => LikeExample::File {
                path,
                skeleton,
                frames,
            },
            _ => {
                return Err(PyValueError::new_err(
                    "like: give a motion id or a file path, not both",
                ));
            }
        };
        if let Some((a, b)) = frames
            && b < a
        {
            return Err(PyValueError::new_err(format!(
                "frames ({a}, {b}): the last frame is before the first"
            )));
        }
        let opts = search_options(top, source, part, collections, false)?;
        let store = self.open(OpenMode::ReadOnly)?;
        py.detach(move || json(&engine::search_like(&store, &example, &opts).map_err(engine_err)?))
    }

    /// Lists motions; returns a JSON list (the `motions --json` rows).
    #[pyo3(signature = (collections=None, name=None, take=None, auto=false))]
    fn motions(
        &self,
        py: Python<'_>,
        collections: Option<Vec<String>>,
        name: Option<String>,
        take: Option<i64>,
        auto: bool,
    ) -> PyResult<String> {
        let opts = listing::ListOptions {
            collections: collections.unwrap_or_default(),
            name,
            take,
            auto,
        };
        let store = self.open(OpenMode::ReadOnly)?;
        py.detach(move || json(&listing::list_motions(&store, &opts).map_err(engine_err)?))
    }

    /// The words, pairs and synonyms a part's model knows; returns the words JSON.
    #[pyo3(signature = (part=None))]
    fn words(&self, part: Option<String>) -> PyResult<String> {
        let part = part_of(part.as_deref())?;
        let store = self.open(OpenMode::ReadOnly)?;
        json(&engine::vocabulary::vocabulary(&store, part).map_err(engine_err)?)
    }

    /// A motion with its take; returns the `show --json` object.
    fn show(&self, motion: i64) -> PyResult<String> {
        let store = self.open(OpenMode::ReadOnly)?;
        json(&engine::show::motion_detail(&store, motion).map_err(engine_err)?)
    }

    /// A motion's standard-body frames: (bytes of f32 frames x points x 3, frames, point names, fps).
    fn frames<'py>(
        &self,
        py: Python<'py>,
        motion: i64,
    ) -> PyResult<(Bound<'py, PyBytes>, usize, Vec<String>, f64)> {
        let store = self.open(OpenMode::ReadOnly)?;
        let p =
            py.detach(move || engine::frames::motion_points(&store, motion).map_err(engine_err))?;
        let bytes: Vec<u8> = p.data.iter().flat_map(|x| x.to_le_bytes()).collect();
        Ok((PyBytes::new(py, &bytes), p.frames, p.points, p.fps))
    }

    /// Writes a motion as BVH; returns the export JSON.
    #[pyo3(signature = (motion, path, from_source=false, overwrite=false))]
    fn export(
        &self,
        py: Python<'_>,
        motion: i64,
        path: PathBuf,
        from_source: bool,
        overwrite: bool,
    ) -> PyResult<String> {
        let store = self.open(OpenMode::ReadOnly)?;
        py.detach(move || {
            let s = engine::export::export_with(
                &store,
                motion,
                &path,
                &engine::export::ExportOptions {
                    from_source,
                    overwrite,
                },
            )
            .map_err(engine_err)?;
            json(&s)
        })
    }
}

fn search_options(
    top: usize,
    source: Option<String>,
    part: Option<String>,
    collections: Option<Vec<String>>,
    explain: bool,
) -> PyResult<SearchOptions> {
    if !(1..=100_000).contains(&top) {
        return Err(PyValueError::new_err(format!(
            "top {top}: expected 1 to 100000"
        )));
    }
    Ok(SearchOptions {
        part: part_of(part.as_deref())?,
        top,
        collections: collections.unwrap_or_default(),
        source: source_of(source.as_deref())?,
        explain,
        ..Default::default()
    })
}

/// Writes buyofu's synthetic performers (the demo's takes, with labels) to `dir`.
#[pyfunction]
#[pyo3(signature = (dir, seed=1))]
fn synthesise(py: Python<'_>, dir: PathBuf, seed: u64) -> PyResult<usize> {
    py.detach(move || {
        let params = buyofu::synth::SynthParams {
            seed,
            ..Default::default()
        };
        let set = buyofu::synth::generate(&params);
        buyofu::synth::write_set(&set, &dir).map_err(|e| {
            Python::attach(|py| format_error(py, e.to_string(), &dir.display().to_string(), None))
        })?;
        Ok(set.takes.len())
    })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Database>()?;
    m.add_function(wrap_pyfunction!(synthesise, m)?)?;
    m.add("BuyofuError", m.py().get_type::<BuyofuError>())?;
    m.add("FormatError", m.py().get_type::<FormatError>())?;
    m.add("StoreError", m.py().get_type::<StoreError_>())?;
    Ok(())
}
