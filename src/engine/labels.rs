//! Naming motions without a labels file: add a labelled basic motion from a
//! take's frame span and a name, rename it, move its span, delete it, and
//! export every label in the labels import format.
//!
//! Each write is ONE store transaction ([`Store::atomically`]): the take is
//! read, the span checked and the motion written inside it, and in a trained
//! database every part's dictionary is rebuilt in the same transaction, so a
//! label is searchable as soon as it commits. A write that meets another
//! process's write (an import) waits the busy timeout and is then refused
//! whole ([`crate::store::StoreError::Busy`]).

use super::EngineError;
use crate::features::Part;
use crate::store::labels::{LabelKey, label_key};
use crate::store::{MotionFilter, MotionRecord, MotionSource, Store, StoreError};

/// Longest name, in characters.
pub const MAX_NAME_CHARS: usize = 200;
/// Shortest span, in frames (a motion has a start and an end posture).
pub const MIN_SPAN_FRAMES: i64 = 2;

/// A label to add.
#[derive(Debug, Clone, PartialEq)]
pub struct NewLabel {
    /// Take id.
    pub take: i64,
    /// First frame, 0-based.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// The part the name is about (default whole).
    pub part: Part,
    /// The name, e.g. `hikite -> mae geri`.
    pub name: String,
}

/// What to change in a label; `None` keeps the stored value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelChange {
    /// New name.
    pub name: Option<String>,
    /// New first frame.
    pub start_frame: Option<i64>,
    /// New last frame.
    pub end_frame: Option<i64>,
    /// New part.
    pub part: Option<Part>,
}

fn bad(field: &'static str, message: impl Into<String>) -> EngineError {
    EngineError::Label {
        field,
        message: message.into(),
    }
}

/// The name as stored: trimmed, 1 to [`MAX_NAME_CHARS`] printable characters
/// (no control characters: a tab or a line break would break the labels file).
pub fn check_name(name: &str) -> Result<String, EngineError> {
    let t = name.trim();
    if t.is_empty() {
        return Err(bad("name", "is empty; give the motion's name"));
    }
    let n = t.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(bad(
            "name",
            format!("is {n} characters long; at most {MAX_NAME_CHARS}"),
        ));
    }
    if let Some(c) = t.chars().find(|c| c.is_control()) {
        return Err(bad(
            "name",
            format!(
                "holds the control character U+{:04X}; only printable text",
                c as u32
            ),
        ));
    }
    Ok(t.to_string())
}

/// Checks a span against a take of `frames` frames.
pub fn check_span(start: i64, end: i64, frames: i64) -> Result<(), EngineError> {
    if start < 0 {
        return Err(bad(
            "start_frame",
            format!("is {start}; frames count from 0"),
        ));
    }
    if end >= frames {
        return Err(bad(
            "end_frame",
            format!(
                "is {end}, past the take's last frame {} (frames 0 to {})",
                frames - 1,
                frames - 1
            ),
        ));
    }
    if end < start {
        return Err(bad(
            "end_frame",
            format!("{end} is before start_frame {start}"),
        ));
    }
    if end - start + 1 < MIN_SPAN_FRAMES {
        return Err(bad(
            "end_frame",
            format!(
                "the span {start}..={end} is {} frame; a motion needs at least {MIN_SPAN_FRAMES}",
                end - start + 1
            ),
        ));
    }
    Ok(())
}

/// The take's frame count, or [`EngineError::Label`] on `take`.
fn take_frames(store: &Store, take: i64) -> Result<i64, EngineError> {
    match store.take(take)? {
        Some(t) => Ok(t.frames),
        None => Err(bad("take", format!("no take with id {take}"))),
    }
}

/// A labelled motion of `store`, or why it cannot be edited.
fn label_of(store: &Store, id: i64) -> Result<MotionRecord, EngineError> {
    let m = store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?;
    if m.source != MotionSource::Manual {
        return Err(EngineError::Conflict(format!(
            "motion {id} is a candidate cut by `segment`, not a label; add a label over its frames ({}..={}) instead",
            m.start_frame, m.end_frame
        )));
    }
    Ok(m)
}

/// Rebuilds every trained part's dictionary (inside the write's transaction).
fn reindex_if_trained(store: &mut Store) -> Result<(), EngineError> {
    if !store.indexed_parts()?.is_empty() {
        super::register::reindex(store)?;
    }
    Ok(())
}

fn no_duplicate(store: &Store, l: &NewLabel, except: Option<i64>) -> Result<(), EngineError> {
    let same = store
        .motions(&MotionFilter {
            take: Some(l.take),
            source: Some(MotionSource::Manual),
            ..Default::default()
        })?
        .into_iter()
        .find(|m| {
            Some(m.id) != except
                && m.start_frame == l.start_frame
                && m.end_frame == l.end_frame
                && m.part == l.part
                && m.name.as_deref() == Some(l.name.as_str())
        });
    match same {
        Some(m) => Err(EngineError::Conflict(format!(
            "take {} already has the label `{}` over frames {}..={} (motion {})",
            l.take, l.name, l.start_frame, l.end_frame, m.id
        ))),
        None => Ok(()),
    }
}

/// Adds a label in one transaction and returns the stored motion.
pub fn add_label(store: &mut Store, label: &NewLabel) -> Result<MotionRecord, EngineError> {
    let name = check_name(&label.name)?;
    let l = NewLabel {
        name,
        ..label.clone()
    };
    store.atomically(|store| {
        let frames = take_frames(store, l.take)?;
        check_span(l.start_frame, l.end_frame, frames)?;
        no_duplicate(store, &l, None)?;
        let words = crate::ingest::name_words(&l.name);
        let id = store.insert_label(
            l.take,
            (l.start_frame, l.end_frame),
            l.part,
            &l.name,
            &words,
        )?;
        reindex_if_trained(store)?;
        Ok(store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?)
    })
}

/// Renames a label, moves its span or changes its part, in one transaction;
/// returns the stored motion. A rename keeps the dictionary rows (a row
/// depends on the frames only); a new span or part rebuilds them.
pub fn change_label(
    store: &mut Store,
    id: i64,
    change: &LabelChange,
) -> Result<MotionRecord, EngineError> {
    let name = change.name.as_deref().map(check_name).transpose()?;
    store.atomically(|store| {
        let m = label_of(store, id)?;
        let l = NewLabel {
            take: m.take,
            start_frame: change.start_frame.unwrap_or(m.start_frame),
            end_frame: change.end_frame.unwrap_or(m.end_frame),
            part: change.part.unwrap_or(m.part),
            name: match (&name, &m.name) {
                (Some(n), _) => n.clone(),
                (None, Some(n)) => n.clone(),
                (None, None) => {
                    return Err(bad(
                        "name",
                        format!("motion {id} has no name yet; give one"),
                    ));
                }
            },
        };
        check_span(l.start_frame, l.end_frame, take_frames(store, l.take)?)?;
        no_duplicate(store, &l, Some(id))?;
        let words = crate::ingest::name_words(&l.name);
        store.update_label(id, (l.start_frame, l.end_frame), l.part, &l.name, &words)?;
        if (l.start_frame, l.end_frame, l.part) != (m.start_frame, m.end_frame, m.part) {
            reindex_if_trained(store)?;
        }
        Ok(store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?)
    })
}

/// Deletes a label (and its dictionary rows) in one transaction; returns the
/// motion as it was.
pub fn remove_label(store: &mut Store, id: i64) -> Result<MotionRecord, EngineError> {
    store.atomically(|store| {
        let m = label_of(store, id)?;
        store.delete_label(id)?;
        reindex_if_trained(store)?;
        Ok(m)
    })
}

/// The labels a training learns from now (manual, named), as keys.
fn current_labels(store: &Store) -> Result<Vec<LabelKey>, EngineError> {
    let all = store.motions(&MotionFilter {
        source: Some(MotionSource::Manual),
        ..Default::default()
    })?;
    Ok(super::train::training_motions(&all, &[])
        .into_iter()
        .map(label_key)
        .collect())
}

/// How many labels were added, changed or removed since the last training
/// (`None`: no training recorded its labels).
pub fn labels_since_training(store: &Store) -> Result<Option<usize>, EngineError> {
    let Some(trained) = store.trained_labels()? else {
        return Ok(None);
    };
    let now = current_labels(store)?;
    let was: std::collections::HashSet<&LabelKey> = trained.iter().collect();
    let is: std::collections::HashSet<&LabelKey> = now.iter().collect();
    let added = is.difference(&was).count();
    let ids: std::collections::HashSet<i64> = now.iter().map(|k| k.0).collect();
    // A changed label counts once (as added), a removed one by its missing id.
    let removed = trained
        .iter()
        .filter(|k| !is.contains(k) && !ids.contains(&k.0))
        .count();
    Ok(Some(added + removed))
}

/// A field of the labels file that it could not read back as written.
fn unrepresentable(what: &str, value: &str, why: &str) -> EngineError {
    EngineError::Conflict(format!(
        "{what} `{}` cannot be written to a labels file ({why})",
        value.escape_debug()
    ))
}

/// Every label of `collections` (all when empty) in the labels import format
/// (`take<TAB>start_frame<TAB>end_frame<TAB>part<TAB>name`, a header line
/// first), the take named by its path as imported, sorted by take path,
/// frames, part and name: importing the file with the same takes into a
/// fresh database and exporting again gives the same bytes.
pub fn export_labels(store: &Store, collections: &[String]) -> Result<String, EngineError> {
    super::check_collections(store, collections)?;
    let all = store.motions(&MotionFilter {
        source: Some(MotionSource::Manual),
        collections: collections.to_vec(),
        ..Default::default()
    })?;
    let mut take_collection: std::collections::HashMap<&str, &str> = Default::default();
    let mut rows: Vec<(&str, i64, i64, &str, &str)> = Vec::new();
    for m in super::train::training_motions(&all, &[]) {
        let path = m.take_path.as_str();
        if let Some(c) = take_collection.insert(path, &m.collection)
            && c != m.collection
        {
            return Err(EngineError::Conflict(format!(
                "take path `{path}` is in collections `{c}` and `{}`; a labels file cannot tell them apart: export one collection (--collection)",
                m.collection
            )));
        }
        if path.is_empty()
            || path.trim() != path
            || path.starts_with('#')
            || path == "take"
            || path.chars().any(|c| c.is_control())
        {
            return Err(unrepresentable(
                "take path",
                path,
                "empty, padded, a comment, the header word or holding control characters",
            ));
        }
        let name = m.name.as_deref().unwrap_or("");
        if name.trim() != name || name.chars().any(|c| c.is_control()) {
            return Err(unrepresentable(
                "name",
                name,
                "padded or holding control characters",
            ));
        }
        rows.push((path, m.start_frame, m.end_frame, m.part.name(), name));
    }
    rows.sort_unstable();
    let mut out = String::from("take\tstart_frame\tend_frame\tpart\tname\n");
    for (path, s, e, part, name) in rows {
        out.push_str(&format!("{path}\t{s}\t{e}\t{part}\t{name}\n"));
    }
    Ok(out)
}
