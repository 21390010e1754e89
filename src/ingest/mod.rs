//! Import: files -> parsed takes -> standardised takes -> basic motions with
//! feature vectors -> one store transaction.

pub mod datasets;
pub mod discover;
pub mod file_names;
pub mod labels;
pub mod sensors;
pub mod side_file;

use crate::features::{FeatureParams, Part};
use crate::formats::{FormatError, ReadOptions};
use crate::skeleton::Take;
use crate::skeleton::body_map::BodyMap;
use crate::standardise::{StandardiseError, StandardiseParams, standardise};
use crate::store::{ImportSummary, MotionSource, NewMotion, NewTake, Store, StoreError};
use datasets::{Adapter, Dataset};
use labels::{Label, Labels, LabelsError};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Errors of an import. Each names the file (and line where one applies).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IngestError {
    /// A motion file did not parse.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// A labels file did not parse.
    #[error(transparent)]
    Labels(#[from] LabelsError),
    /// A dataset adapter could not use a file.
    #[error("{file}: {message}")]
    Adapter {
        /// The file.
        file: String,
        /// What was expected.
        message: String,
    },
    /// A file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Standardisation failed.
    #[error("{file}: {error}")]
    Standardise {
        /// The file.
        file: String,
        /// Why (a field, not a `source`: the message holds it, and an error
        /// chain printed with causes shows it once).
        error: StandardiseError,
    },
    /// Files could not be used; nothing was imported (`--skip-bad` imports the rest).
    #[error(
        "{} of {total} files could not be imported, nothing was imported (--skip-bad imports the readable ones):\n{}",
        failures.len(),
        failures.iter().map(|f| format!("  {}", f.reason)).collect::<Vec<_>>().join("\n")
    )]
    BadFiles {
        /// Every failing file with its reason.
        failures: Vec<crate::store::SkippedFile>,
        /// Files tried.
        total: usize,
    },
    /// A label does not fit its take.
    #[error(
        "{labels}:{line}: frames {start}..={end} of take {take} are outside its {frames} frames (0-based, end inclusive)"
    )]
    LabelRange {
        /// Labels file.
        labels: String,
        /// Line.
        line: usize,
        /// Take file.
        take: String,
        /// First frame.
        start: usize,
        /// Last frame.
        end: usize,
        /// Frames in the take.
        frames: usize,
    },
    /// An AMC file has no skeleton.
    #[error(
        "{file}: an AMC file needs its ASF skeleton: pass --skeleton FILE.asf (or a --dataset that knows where it is)"
    )]
    NoSkeleton {
        /// The AMC file.
        file: String,
    },
    /// Labels name takes that are not among the imported files.
    #[error(
        "{labels}: {count} label take name(s) match no imported file: {list}; fix the take column (a path or a file stem) or pass --allow-unmatched-labels"
    )]
    UnmatchedLabels {
        /// The labels file.
        labels: String,
        /// How many take keys matched nothing.
        count: usize,
        /// The first few, with their first line.
        list: String,
    },
    /// A label's take key is the stem of two imported files.
    #[error(
        "{labels}:{line}: take `{key}` is the stem of two imported files, {first} and {second}; name the take by its path in the labels file"
    )]
    AmbiguousLabel {
        /// The labels file.
        labels: String,
        /// The label's line.
        line: usize,
        /// The take key.
        key: String,
        /// One file with that stem.
        first: String,
        /// Another.
        second: String,
    },
    /// Nothing to import.
    #[error("no .bvh, .amc, .gltf or .glb files found in {0}")]
    NoInput(String),
    /// The store refused the batch.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl IngestError {
    /// The file the error is about and the 1-based line, where they are known
    /// (for machine-readable error reports).
    pub fn location(&self) -> (Option<&str>, Option<usize>) {
        match self {
            IngestError::Format(e) => (Some(e.file()), e.pos().map(|p| p.line)),
            IngestError::Labels(e) => (Some(&e.file), (e.line > 0).then_some(e.line)),
            IngestError::Adapter { file, .. }
            | IngestError::Io { file, .. }
            | IngestError::Standardise { file, .. }
            | IngestError::NoSkeleton { file } => (Some(file), None),
            IngestError::LabelRange { labels, line, .. } => (Some(labels), Some(*line)),
            IngestError::UnmatchedLabels { labels, .. } => (Some(labels), None),
            IngestError::AmbiguousLabel { labels, line, .. } => (Some(labels), Some(*line)),
            IngestError::BadFiles { failures, .. } => {
                (failures.first().map(|f| f.file.as_str()), None)
            }
            IngestError::NoInput(_) | IngestError::Store(_) => (None, None),
        }
    }
}

/// Options of an import; every field's default is stated.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Collection to add to (default `default`).
    pub collection: String,
    /// Dataset conventions (default none).
    pub dataset: Option<Dataset>,
    /// Labels files (default none).
    pub labels: Vec<PathBuf>,
    /// ASF skeleton for AMC files (default: the dataset's, else a lone `.asf` beside the AMC).
    pub skeleton: Option<PathBuf>,
    /// Performer of every take (default: the dataset's, else none).
    pub performer: Option<String>,
    /// Body map file (TOML) (default: built-in maps).
    pub body_map: Option<PathBuf>,
    /// Reader options (default strict, standard limits, AMC at 120 fps).
    pub read: ReadOptions,
    /// Standardisation (default: scale on, detected units).
    pub standardise: StandardiseParams,
    /// Features stored per motion (default [`FeatureParams::default`]).
    pub features: FeatureParams,
    /// Input format (default [`InputFormat::Skeletal`]: `.bvh`, `.amc`, `.gltf`, `.glb`).
    pub format: InputFormat,
    /// Sensor-map TOML renaming sensors onto the 15 segments (default none).
    pub sensor_map: Option<PathBuf>,
    /// Accept labels whose take matches no imported file (default `false`: such
    /// labels are listed and the import fails, since a typo in a take name
    /// would otherwise drop them silently).
    pub allow_unmatched_labels: bool,
    /// Import the readable files and list the others instead of failing (default false).
    pub skip_bad: bool,
    /// Leave out files already in the collection and import the rest (default
    /// false: such a file fails the import). Every file is still read.
    pub skip_existing: bool,
    /// Name each take's whole-take motion from its file name (default none:
    /// a take without labels is one unnamed motion, or the dataset's name).
    pub names_from_files: Option<file_names::NamePattern>,
}

/// Which files an import reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputFormat {
    /// BVH, ASF/AMC and glTF/GLB files (default).
    #[default]
    Skeletal,
    /// buyofu 6-DOF sensor files (`.tsv`, `.sensors`); see `formats::sensors`.
    Sensors,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            collection: "default".into(),
            dataset: None,
            labels: Vec::new(),
            skeleton: None,
            performer: None,
            body_map: None,
            read: ReadOptions::default(),
            standardise: StandardiseParams::default(),
            features: FeatureParams::default(),
            format: InputFormat::Skeletal,
            sensor_map: None,
            allow_unmatched_labels: false,
            skip_bad: false,
            skip_existing: false,
            names_from_files: None,
        }
    }
}

/// One file to read, with what is known of it before parsing.
#[derive(Debug, Clone)]
struct Job {
    path: PathBuf,
    is_amc: bool,
    info: datasets::TakeInfo,
}

/// Splits a name into motion words (see `words`).
pub fn name_words(name: &str) -> Vec<String> {
    crate::words::tokenize(name)
        .into_iter()
        .map(|w| w.text)
        .collect()
}

/// The takes of one file with their names: one unnamed take for BVH and
/// AMC, one per animation (named by it) for glTF.
fn read_takes(
    job: &Job,
    asfs: &BTreeMap<PathBuf, Arc<crate::formats::asf::AsfSkeleton>>,
    opts: &ImportOptions,
) -> Result<Vec<(Option<String>, Take)>, IngestError> {
    if job.is_amc {
        let sk = job
            .info
            .skeleton
            .as_ref()
            .ok_or_else(|| IngestError::NoSkeleton {
                file: job.path.display().to_string(),
            })?;
        let asf = &asfs[sk];
        Ok(vec![(
            None,
            crate::formats::amc::read_amc(&job.path, asf, &opts.read)?,
        )])
    } else if discover::is_gltf(&job.path) {
        Ok(crate::formats::gltf::read_gltf(&job.path, &opts.read)?
            .into_iter()
            .map(|g| (Some(g.name), g.take))
            .collect())
    } else {
        Ok(vec![(
            None,
            crate::formats::bvh::read_bvh(&job.path, &opts.read)?,
        )])
    }
}

fn build_take(
    job: &Job,
    name: Option<&str>,
    take: &Take,
    labels: &Labels,
    body_map_text: Option<&(String, String)>,
    opts: &ImportOptions,
) -> Result<NewTake, IngestError> {
    let file = match name {
        Some(n) => format!("{}#{n}", job.path.display()),
        None => job.path.display().to_string(),
    };
    let st_err = |error| IngestError::Standardise {
        file: file.clone(),
        error,
    };
    let map = match body_map_text {
        Some((text, name)) => {
            Some(BodyMap::from_toml_in_take(take, text, name).map_err(|e| st_err(e.into()))?)
        }
        None => None,
    };
    let frames = standardise(take, &opts.standardise, map.as_ref()).map_err(st_err)?;
    cut_take(
        &job.path,
        name,
        &job.info,
        take.format,
        frames,
        labels,
        opts,
    )
}

/// Cuts a standardised take into its labelled basic motions with features.
/// `name` is the take's name within a file of several (a glTF animation):
/// its source path and stem are then the file's with `#name` appended, and
/// labels name it that way (`walk.glb#Run` or `walk#Run`).
pub(crate) fn cut_take(
    path: &Path,
    name: Option<&str>,
    info: &datasets::TakeInfo,
    format: crate::skeleton::SourceFormat,
    frames: crate::standardise::StandardisedTake,
    labels: &Labels,
    opts: &ImportOptions,
) -> Result<NewTake, IngestError> {
    let suffix = name.map(|n| format!("#{n}")).unwrap_or_default();
    let file = format!("{}{suffix}", path.display());
    let job = Job {
        path: path.to_path_buf(),
        is_amc: false,
        info: info.clone(),
    };
    let stem = job
        .path
        .file_stem()
        .map(|s| format!("{}{suffix}", s.to_string_lossy()))
        .unwrap_or_default();
    let (segments, labels_file): (Vec<Label>, String) = match labels.for_take(&file, &stem) {
        Some(l) => (l.to_vec(), labels.file.clone()),
        None => match &job.info.segments {
            Some(s) => (s.clone(), "dataset segments".to_string()),
            None => (
                vec![Label {
                    start_frame: 0,
                    end_frame: frames.n_frames - 1,
                    part: Part::Whole,
                    name: job.info.whole_name.clone().unwrap_or_default(),
                    line: 0,
                }],
                String::new(),
            ),
        },
    };
    let mut motions = Vec::with_capacity(segments.len());
    for s in &segments {
        if s.end_frame >= frames.n_frames || s.start_frame > s.end_frame {
            return Err(IngestError::LabelRange {
                labels: labels_file.clone(),
                line: s.line,
                take: file.clone(),
                start: s.start_frame,
                end: s.end_frame,
                frames: frames.n_frames,
            });
        }
        let name = if s.name.is_empty() {
            None
        } else {
            Some(s.name.clone())
        };
        motions.push(NewMotion {
            start_frame: s.start_frame,
            end_frame: s.end_frame,
            part: s.part,
            words: name.as_deref().map(name_words).unwrap_or_default(),
            name,
            source: MotionSource::Manual,
        });
    }
    Ok(NewTake {
        source_path: file.clone(),
        stem,
        format,
        performer: opts
            .performer
            .clone()
            .or_else(|| job.info.performer.clone()),
        skeleton: job.info.skeleton.as_ref().map(|p| p.display().to_string()),
        frames,
        motions,
        sensor_fits: None,
    })
}

/// The whole-take name `pattern` gives `path`'s stem: 1 to 200 printable
/// characters, or an error naming the file and the pattern.
fn name_from_file(pattern: &file_names::NamePattern, path: &Path) -> Result<String, IngestError> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let err = |message: String| IngestError::Adapter {
        file: display(path),
        message,
    };
    let name = pattern.name_of(&stem).ok_or_else(|| {
        err(format!(
            "file name `{stem}` does not match --names-from-files `{}` (see docs/usage.md, names from file names)",
            pattern.as_str()
        ))
    })?;
    let name = name.trim().to_string();
    if name.is_empty() || name.chars().count() > 200 || name.chars().any(char::is_control) {
        return Err(err(format!(
            "--names-from-files `{}` gives `{}`, not a name of 1 to 200 printable characters",
            pattern.as_str(),
            name.escape_debug()
        )));
    }
    Ok(name)
}

/// [`prepare`], also returning the files `skip_bad` left out.
pub fn prepare_report(
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Prepared, IngestError> {
    if opts.format == InputFormat::Sensors {
        return sensors::prepare_sensors(paths, opts, progress).map(|(t, _)| Prepared {
            takes: t,
            skipped: Vec::new(),
        });
    }
    let files = discover::motion_files(paths)?;
    if files.is_empty() {
        return Err(IngestError::NoInput(
            paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    let mut labels = Labels::default();
    for l in &opts.labels {
        let read = Labels::read(l)?;
        labels.file = read.file.clone();
        labels.merge(read);
    }
    let body_map_text = match &opts.body_map {
        Some(p) => Some((
            side_file::read_side_text(p).map_err(|e| IngestError::Io {
                file: p.display().to_string(),
                source: e,
            })?,
            p.display().to_string(),
        )),
        None => None,
    };
    if !opts.allow_unmatched_labels {
        check_labels_match(&labels, &files)?;
    }
    check_label_stems_unique(&labels, &files)?;
    let mut adapter = Adapter::new(opts.dataset);
    let mut jobs = Vec::with_capacity(files.len());
    for path in files {
        let mut info = adapter.info(&path)?;
        if let Some(p) = &opts.names_from_files {
            info.whole_name = Some(name_from_file(p, &path)?);
        }
        let is_amc = discover::is_amc(&path);
        if is_amc {
            if let Some(s) = &opts.skeleton {
                info.skeleton = Some(s.clone());
            }
            if info.skeleton.is_none() {
                info.skeleton = discover::lone_asf_beside(&path);
            }
        }
        jobs.push(Job { path, is_amc, info });
    }
    let mut asfs = BTreeMap::new();
    for j in &jobs {
        if let Some(sk) = &j.info.skeleton
            && !asfs.contains_key(sk)
        {
            let a = crate::formats::asf::read_asf(sk, &opts.read)?;
            asfs.insert(sk.clone(), Arc::new(a));
        }
    }
    let results: Vec<Result<Vec<NewTake>, IngestError>> = jobs
        .par_iter()
        .map(|job| {
            let t = read_takes(job, &asfs, opts).and_then(|takes| {
                takes
                    .iter()
                    .map(|(name, take)| {
                        build_take(
                            job,
                            name.as_deref(),
                            take,
                            &labels,
                            body_map_text.as_ref(),
                            opts,
                        )
                    })
                    .collect()
            });
            progress();
            t
        })
        .collect();
    let total = results.len();
    let mut takes = Vec::with_capacity(total);
    let mut failed: Vec<(PathBuf, IngestError)> = Vec::new();
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(t) => takes.extend(t),
            Err(e) => failed.push((job.path.clone(), e)),
        }
    }
    let skipped: Vec<crate::store::SkippedFile> = failed
        .iter()
        .map(|(p, e)| crate::store::SkippedFile {
            file: display(p),
            reason: e.to_string(),
        })
        .collect();
    if !failed.is_empty() && !opts.skip_bad {
        if failed.len() == 1 {
            // One bad file: its own typed error.
            if let Some((_, e)) = failed.pop() {
                return Err(e);
            }
        }
        return Err(IngestError::BadFiles {
            failures: skipped,
            total,
        });
    }
    Ok(Prepared { takes, skipped })
}

/// Takes ready to store and the files left out (`skip_bad`).
#[derive(Debug, Default)]
pub struct Prepared {
    /// The takes.
    pub takes: Vec<NewTake>,
    /// Files that could not be used, with why.
    pub skipped: Vec<crate::store::SkippedFile>,
}

/// Reads, standardises and cuts every file under `paths` (files or folders,
/// recursive), in parallel, without touching any store. `progress` is called
/// once per finished file. Any file failing fails the whole call (listing every
/// failing file) unless `opts.skip_bad`.
pub fn prepare(
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<NewTake>, IngestError> {
    prepare_report(paths, opts, progress).map(|p| p.takes)
}

/// Fails when a label's take key is the stem of two of `files` and the path
/// of neither: its labels would land on both.
fn check_label_stems_unique(labels: &Labels, files: &[PathBuf]) -> Result<(), IngestError> {
    if labels.by_take.is_empty() {
        return Ok(());
    }
    let paths: std::collections::HashSet<String> =
        files.iter().map(|f| f.display().to_string()).collect();
    let mut by_stem: BTreeMap<String, Vec<&PathBuf>> = BTreeMap::new();
    for f in files {
        if let Some(stem) = f.file_stem() {
            by_stem
                .entry(stem.to_string_lossy().into_owned())
                .or_default()
                .push(f);
        }
    }
    for (key, v) in &labels.by_take {
        if paths.contains(key) {
            continue;
        }
        if let Some(both) = by_stem.get(key).filter(|b| b.len() >= 2) {
            return Err(IngestError::AmbiguousLabel {
                labels: labels.file.clone(),
                line: v.first().map(|l| l.line).unwrap_or(0),
                key: key.clone(),
                first: both[0].display().to_string(),
                second: both[1].display().to_string(),
            });
        }
    }
    Ok(())
}

/// Fails when a label's take key (a path as given or a stem) names none of `files`.
fn check_labels_match(labels: &Labels, files: &[PathBuf]) -> Result<(), IngestError> {
    if labels.by_take.is_empty() {
        return Ok(());
    }
    let mut known = std::collections::HashSet::new();
    for f in files {
        known.insert(f.display().to_string());
        if let Some(stem) = f.file_stem() {
            known.insert(stem.to_string_lossy().into_owned());
        }
    }
    // A glTF take is named `file#animation`: its file part must be known.
    let unmatched: Vec<(&String, usize)> = labels
        .by_take
        .iter()
        .filter(|(k, _)| {
            !known.contains(k.as_str())
                && !k.rsplit_once('#').is_some_and(|(f, _)| known.contains(f))
        })
        .map(|(k, v)| (k, v.first().map(|l| l.line).unwrap_or(0)))
        .collect();
    if unmatched.is_empty() {
        return Ok(());
    }
    const SHOWN: usize = 10;
    let mut list: Vec<String> = unmatched
        .iter()
        .take(SHOWN)
        .map(|(k, line)| format!("`{k}` (line {line})"))
        .collect();
    if unmatched.len() > SHOWN {
        list.push(format!("and {} more", unmatched.len() - SHOWN));
    }
    Err(IngestError::UnmatchedLabels {
        labels: labels.file.clone(),
        count: unmatched.len(),
        list: list.join(", "),
    })
}

/// Imports files into `store` in one transaction; nothing is written on error.
pub fn import(
    store: &mut Store,
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<ImportSummary, IngestError> {
    let mut opts = opts.clone();
    if let Some(stored) = store.feature_params()? {
        // Vectors already stored decide: every motion of a database is comparable.
        opts.features = stored;
    }
    let mut prepared = prepare_report(paths, &opts, progress)?;
    leave_out_existing(store, &mut prepared, &opts)?;
    let mut summary = store.atomically(|store| store_takes(store, &prepared.takes, &opts))?;
    annotate(&mut summary, prepared);
    Ok(summary)
}

/// With [`ImportOptions::skip_existing`], moves the prepared takes already in
/// the collection (same source path) to the skipped files.
pub fn leave_out_existing(
    store: &Store,
    prepared: &mut Prepared,
    opts: &ImportOptions,
) -> Result<(), IngestError> {
    if !opts.skip_existing {
        return Ok(());
    }
    let mut kept = Vec::with_capacity(prepared.takes.len());
    for t in std::mem::take(&mut prepared.takes) {
        match store.take_in_collection(&opts.collection, &t.source_path)? {
            Some(id) => prepared.skipped.push(crate::store::SkippedFile {
                file: t.source_path.clone(),
                reason: format!(
                    "{}: already in collection `{}` (take {id})",
                    t.source_path, opts.collection
                ),
            }),
            None => kept.push(t),
        }
    }
    prepared.takes = kept;
    Ok(())
}

/// Adds what the preparation passed over (skipped files) and noticed (reader
/// and standardisation warnings) to an import's summary. Every warning names
/// its take's file (a folder's warnings would otherwise be identical lines):
/// those that do not start with it get it in front.
pub fn annotate(summary: &mut ImportSummary, prepared: Prepared) {
    summary.warnings = prepared
        .takes
        .iter()
        .flat_map(|t| {
            t.frames
                .warnings
                .iter()
                .map(|w| naming_file(&t.source_path, w))
        })
        .collect();
    summary.skipped = prepared.skipped;
}

/// `w` with `file: ` in front unless it already names the file first.
fn naming_file(file: &str, w: &str) -> String {
    match w.strip_prefix(file) {
        Some(rest) if rest.starts_with(':') => w.to_string(),
        _ => format!("{file}: {w}"),
    }
}

/// Writes prepared takes (and, on a first import, the feature parameters) to
/// `store`; call inside [`Store::atomically`] to commit with other writes.
pub fn store_takes(
    store: &mut Store,
    takes: &[NewTake],
    opts: &ImportOptions,
) -> Result<ImportSummary, IngestError> {
    store.set_feature_params(&opts.features)?;
    Ok(store.import(&opts.collection, takes, |_| {})?)
}

/// Label a path for messages.
pub fn display(p: &Path) -> String {
    p.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::naming_file;

    #[test]
    fn every_warning_names_its_file_once() {
        assert_eq!(
            naming_file("a/walk.bvh", "the rest pose says +y, the take +z"),
            "a/walk.bvh: the rest pose says +y, the take +z"
        );
        assert_eq!(
            naming_file("a/walk.bvh", "a/walk.bvh: line 9: 1 frame row(s) ignored"),
            "a/walk.bvh: line 9: 1 frame row(s) ignored"
        );
        assert_eq!(naming_file("a/w", "a/walk: x"), "a/w: a/walk: x");
    }
}
