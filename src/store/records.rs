//! Plain records read from and written to the store.

use crate::features::Part;
use crate::standardise::StandardisedTake;

pub use crate::rank::MotionSource;
use crate::skeleton::SourceFormat;

/// One collection's contents.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CollectionSummary {
    /// Row id.
    #[serde(skip)]
    pub id: i64,
    /// Name.
    pub name: String,
    /// Number of takes.
    pub takes: u64,
    /// Number of basic motions (manual and auto).
    pub basic_motions: u64,
    /// Frames over all takes.
    pub frames: u64,
    /// Distinct performers.
    pub performers: Vec<String>,
}

/// A stored take.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TakeRecord {
    /// Row id.
    pub id: i64,
    /// Collection name.
    pub collection: String,
    /// Source file path as given at import.
    pub source_path: String,
    /// File stem (name without folder and extension).
    pub stem: String,
    /// `bvh`, `amc` or `sensors`.
    pub format: SourceFormat,
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub frames: i64,
    /// Performer, when known.
    pub performer: Option<String>,
    /// Skeleton file (ASF) or `None` when the take holds its own.
    pub skeleton: Option<String>,
    /// Body map used.
    pub body_map: String,
    /// Metres per file unit.
    pub metres_per_unit: f64,
    /// Own median leg length, metres.
    pub own_leg_m: f64,
    /// The file's up axis turned to +y at import (`+y`, `+z`, `-y`, ...).
    pub up_axis: String,
    /// Length unit name (`cm`, `inch`, `cmu`, ..., `measured`, `declared`).
    pub units: String,
}

pub(crate) const TAKE_SELECT: &str = "SELECT t.id, c.name, t.source_path, t.stem, t.format, t.fps, t.frames, t.performer, t.skeleton,
    t.body_map, t.metres_per_unit, t.own_leg_m, COALESCE(a.up_axis, '+y'), a.units
    FROM takes t JOIN collections c ON c.id = t.collection_id LEFT JOIN take_axes a ON a.take_id = t.id";

pub(crate) fn take_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<TakeRecord> {
    Ok(TakeRecord {
        id: r.get(0)?,
        collection: r.get(1)?,
        source_path: r.get(2)?,
        stem: r.get(3)?,
        format: decode(r, 4, SourceFormat::from_name, "take format")?,
        fps: r.get(5)?,
        frames: r.get(6)?,
        performer: r.get(7)?,
        skeleton: r.get(8)?,
        body_map: r.get(9)?,
        metres_per_unit: r.get(10)?,
        own_leg_m: r.get(11)?,
        up_axis: r.get(12)?,
        units: r.get::<_, Option<String>>(13)?.unwrap_or_else(|| {
            crate::standardise::units::name_of(r.get(10).unwrap_or(1.0), "declared").to_string()
        }),
    })
}

/// A motion's place in its take and its name: the `motions` table's own
/// columns, without the take's strings or the words (what a search's
/// catalogue reads for a million candidates).
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSpan {
    /// Row id.
    pub id: i64,
    /// Take id.
    pub take: i64,
    /// First and last frame (0-based, inclusive).
    pub frames: (i64, i64),
    /// Part the label is about.
    pub part: Part,
    /// Name (`None` for auto candidates).
    pub name: Option<String>,
    /// Labelled or automatic.
    pub source: MotionSource,
}

/// A stored text column parsed into its enum, read without copying it; an
/// unknown spelling is a conversion error (the store reports it as corrupt),
/// never a default.
fn decode<T>(
    r: &rusqlite::Row<'_>,
    i: usize,
    parse: impl Fn(&str) -> Option<T>,
    what: &'static str,
) -> rusqlite::Result<T> {
    let s = r.get_ref(i)?.as_str()?;
    parse(s).ok_or_else(|| {
        rusqlite::Error::FromSqlConversionFailure(
            i,
            rusqlite::types::Type::Text,
            format!("unknown {what} `{s}`").into(),
        )
    })
}

pub(crate) const SPAN_SELECT: &str =
    "SELECT id, take_id, start_frame, end_frame, part, name, source FROM motions ORDER BY id";

/// Calls `f` with every row of `motions` as a span, in id order; returns how
/// many there were.
pub(crate) fn for_each_span_in_table(
    conn: &rusqlite::Connection,
    mut f: impl FnMut(MotionSpan),
) -> Result<usize, super::StoreError> {
    let mut stmt = conn.prepare(SPAN_SELECT)?;
    let mut rows = stmt.query([])?;
    let mut n = 0;
    while let Some(r) = rows.next()? {
        f(span_from_row(r)?);
        n += 1;
    }
    Ok(n)
}

pub(crate) fn span_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<MotionSpan> {
    Ok(MotionSpan {
        id: r.get(0)?,
        take: r.get(1)?,
        frames: (r.get(2)?, r.get(3)?),
        part: decode(r, 4, Part::from_name, "motion part")?,
        name: r.get(5)?,
        source: decode(r, 6, MotionSource::from_name, "motion source")?,
    })
}

/// A stored basic motion.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionRecord {
    /// Row id.
    pub id: i64,
    /// Take id.
    pub take: i64,
    /// Take source path.
    pub take_path: String,
    /// Collection name.
    pub collection: String,
    /// Performer of the take.
    pub performer: Option<String>,
    /// First frame, 0-based.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// Part the label is about.
    pub part: Part,
    /// Name (`None` for auto candidates).
    pub name: Option<String>,
    /// Motion words of the name.
    pub words: Vec<String>,
    /// `manual` or `auto`.
    pub source: MotionSource,
}

pub(crate) const MOTION_SELECT: &str = "SELECT m.id, m.take_id, t.source_path, c.name, t.performer, m.start_frame, m.end_frame,
    m.part, m.name, m.words, m.source FROM motions m JOIN takes t ON t.id = m.take_id JOIN collections c ON c.id = t.collection_id";

pub(crate) fn motion_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<MotionRecord> {
    let words: String = r.get(9)?;
    Ok(MotionRecord {
        id: r.get(0)?,
        take: r.get(1)?,
        take_path: r.get(2)?,
        collection: r.get(3)?,
        performer: r.get(4)?,
        start_frame: r.get(5)?,
        end_frame: r.get(6)?,
        part: decode(r, 7, Part::from_name, "motion part")?,
        name: r.get(8)?,
        words: serde_json::from_str(&words).map_err(|e| {
            rusqlite::Error::FromSqlConversionFailure(9, rusqlite::types::Type::Text, Box::new(e))
        })?,
        source: decode(r, 10, MotionSource::from_name, "motion source")?,
    })
}

/// Which motions to read.
#[derive(Debug, Clone, Default)]
pub struct MotionFilter {
    /// Only these collections (all when empty).
    pub collections: Vec<String>,
    /// Only this source.
    pub source: Option<MotionSource>,
    /// Only this take.
    pub take: Option<i64>,
}

/// A basic motion to add. Its feature vectors are not stored: every index
/// computes them from the take's standardised frames, with the parameters of
/// its own model (the `features` table of schema 1 stays empty).
#[derive(Debug, Clone)]
pub struct NewMotion {
    /// First frame, 0-based.
    pub start_frame: usize,
    /// Last frame, inclusive.
    pub end_frame: usize,
    /// The part the label is about.
    pub part: Part,
    /// Its name, when labelled.
    pub name: Option<String>,
    /// Motion words of the name.
    pub words: Vec<String>,
    /// Manual or auto.
    pub source: MotionSource,
}

/// A take to add, with its basic motions.
#[derive(Debug, Clone)]
pub struct NewTake {
    /// Source path as given.
    pub source_path: String,
    /// File stem.
    pub stem: String,
    /// `bvh`, `amc`, `sensors`.
    pub format: SourceFormat,
    /// Performer.
    pub performer: Option<String>,
    /// Skeleton file, for ASF/AMC.
    pub skeleton: Option<String>,
    /// Standardised frames.
    pub frames: StandardisedTake,
    /// Basic motions.
    pub motions: Vec<NewMotion>,
    /// A sensor take's offsets (`standardise::stored_fits` text), `None` for
    /// skeletal takes.
    pub sensor_fits: Option<String>,
}

/// What an import added.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct ImportSummary {
    /// Collection name.
    pub collection: String,
    /// Takes added.
    pub takes_added: u64,
    /// Basic motions added.
    pub basic_motions_added: u64,
    /// Frames added.
    pub frames_added: u64,
    /// Ids of the new takes.
    pub take_ids: Vec<i64>,
    /// Files left out by `--skip-bad`, with why (filled by `ingest`).
    pub skipped: Vec<SkippedFile>,
    /// Warnings about the imported takes (filled by `ingest`).
    pub warnings: Vec<String>,
}

/// A file an import could not use.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct SkippedFile {
    /// The file.
    pub file: String,
    /// Why (the full error message).
    pub reason: String,
}
