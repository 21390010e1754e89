//! Names for a span nobody named yet: the ranking that `search` uses, read
//! backwards. Each name the part's model was trained on is parsed as a word query
//! and scores the span's dictionary row (eq 11: the -log P-weighted mean of its
//! classes' ZT-normed similarities); the best few are offered, so that labelling a
//! library is mostly confirming a name.

use super::EngineError;
use crate::features::{Part, PartFrames};
use crate::index::{Dictionary, QueryOptions, RowFilter, Weight};
use crate::store::{Store, StoreError};
use std::collections::BTreeMap;

/// One name offered for a span.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NameSuggestion {
    /// The trained name.
    pub name: String,
    /// The span's score for the name as a query (eq 11; higher fits better, in
    /// standard deviations of the model's other classes).
    pub score: f64,
    /// Training motions with this name.
    pub count: usize,
}

/// The names offered for frames `start_frame..=end_frame` of a take.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Suggestions {
    /// The take.
    pub take: i64,
    /// First frame, 0-based.
    pub start_frame: usize,
    /// Last frame, inclusive.
    pub end_frame: usize,
    /// The part whose model scored it.
    pub part: Part,
    /// Best first, at most the number asked for.
    pub names: Vec<NameSuggestion>,
}

/// The `top` trained names that fit frames `start..=end` of take `take` best, by
/// `part`'s model. An error when the part has no model, the take does not exist
/// or the span is not inside it.
pub fn suggest_names(
    store: &Store,
    take: i64,
    start: usize,
    end: usize,
    part: Part,
    top: usize,
) -> Result<Suggestions, EngineError> {
    let (model, info) = store.model(part)?.ok_or(EngineError::NoModel(part))?;
    store.take(take)?.ok_or(StoreError::NoSuchTake(take))?;
    let frames = store.take_frames(take)?;
    if start >= end || end >= frames.n_frames {
        return Err(EngineError::Param {
            name: "end_frame",
            expected: format!(
                "a span of at least 2 frames inside the take's {} frames (0..={}), got {start}..={end}",
                frames.n_frames,
                frames.n_frames.saturating_sub(1)
            ),
        });
    }
    let pf = PartFrames::new(&frames, part, &info.features);
    let mut x = vec![0f32; pf.dim()];
    pf.vector_into(start, end, &mut x)
        .map_err(|source| EngineError::Span {
            file: format!("take {take}"),
            source,
        })?;
    let dict = Dictionary::compute(&model, &x, pf.dim())?;
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for n in &info.units.names {
        *counts.entry(n.as_str()).or_default() += 1;
    }
    let options = QueryOptions::from_config(model.config());
    let mut names = Vec::with_capacity(counts.len());
    for (name, count) in counts {
        let w = Weight::new(&model, name, &options);
        if let Some(h) = w.search(&dict, 1, &RowFilter::All)?.first() {
            names.push(NameSuggestion {
                name: name.to_string(),
                score: h.score as f64,
                count,
            });
        }
    }
    names.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.name.cmp(&b.name)));
    names.truncate(top);
    Ok(Suggestions {
        take,
        start_frame: start,
        end_frame: end,
        part,
        names,
    })
}
