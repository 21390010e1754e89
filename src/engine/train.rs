//! Training every part's model from the labelled basic motions of a database.

use super::EngineError;
use super::register::{Reuse, index_part, motion_features};
use crate::features::{FeatureParams, Part};
use crate::index::model::{Config, Model};
use crate::rank::{TrainingSet, training::TrainingInfo};
use crate::store::MotionRecord;
use crate::store::labels::label_key;
use crate::store::{MotionFilter, MotionSource, Store};

/// What to train; every default is stated.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Collections whose labelled motions train the model (default: all).
    pub from: Vec<String>,
    /// CLAFIC, class and ranking configuration (default [`Config::default_v`]).
    pub config: Config,
    /// Feature parameters (default [`FeatureParams::default`]).
    pub features: FeatureParams,
    /// Parts to train (default: all six).
    pub parts: Vec<Part>,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            from: Vec::new(),
            config: Config::default_v(),
            features: FeatureParams::default(),
            parts: Part::ALL.to_vec(),
        }
    }
}

/// What training produced (the `whole` part's counts when it was trained).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrainSummary {
    /// Word-pair classes of the model.
    pub pairs: usize,
    /// Vocabulary size.
    pub words: usize,
    /// Labelled motions trained on.
    pub training_motions: usize,
    /// Motions indexed (dictionary rows of the reported part).
    pub indexed_motions: usize,
    /// Landmark rows of the reported part's RBF map (absent for linear CLAFIC):
    /// the training rows, or an even spread of `--landmarks` of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub landmarks: Option<usize>,
    /// Wall time, milliseconds.
    pub took_ms: f64,
}

/// Trains every requested part and re-indexes every motion, replacing any
/// earlier model, in one transaction.
pub fn train(store: &mut Store, opts: &TrainOptions) -> Result<TrainSummary, EngineError> {
    train_with_progress(store, opts, &|_, _| {})
}

/// [`train`], calling `progress(done, total)` before each part and
/// `progress(total, total)` before the indexing (progress bars).
pub fn train_with_progress(
    store: &mut Store,
    opts: &TrainOptions,
    progress: &dyn Fn(usize, usize),
) -> Result<TrainSummary, EngineError> {
    let t0 = std::time::Instant::now();
    opts.features.check()?;
    super::check_collections(store, &opts.from)?;
    // Only the labelled motions: the candidates (millions) are indexed batch by
    // batch from the catalogue, never all held at once.
    let all = store.motions(&MotionFilter {
        source: Some(MotionSource::Manual),
        ..Default::default()
    })?;
    let training = training_motions(&all, &opts.from);
    if training.is_empty() {
        let which = if opts.from.is_empty() {
            String::new()
        } else {
            format!(" in {}", opts.from.join(", "))
        };
        return Err(EngineError::NoTraining(which));
    }
    let names: Vec<&str> = training
        .iter()
        .map(|m| m.name.as_deref().unwrap_or(""))
        .collect();
    let units = training_units(store, &training)?;
    let mut trained: Vec<(Part, TrainingInfo, Model)> = Vec::new();
    let mut summary = TrainSummary {
        pairs: 0,
        words: 0,
        training_motions: training.len(),
        indexed_motions: 0,
        landmarks: None,
        took_ms: 0.0,
    };
    for (done, &part) in opts.parts.iter().enumerate() {
        progress(done, opts.parts.len());
        let (feats, dim) = motion_features(store, &training, part, &opts.features)?;
        let model = Model::train(&opts.config, &names, &feats, dim)?;
        let pairs = model
            .classes()
            .iter()
            .filter(|c| {
                matches!(
                    c.key,
                    crate::words::ClassKey::Pair(..) | crate::words::ClassKey::DirectedPair(..)
                )
            })
            .count();
        if part == Part::Whole || summary.pairs == 0 {
            summary.pairs = pairs;
            summary.words = model.vocabulary().len();
            summary.landmarks = model.kernel().map(|k| k.m);
        }
        let info = TrainingInfo {
            version: TrainingInfo::VERSION,
            features: opts.features.clone(),
            config: opts.config,
            from: opts.from.clone(),
            training_motions: training.len(),
            units: units.clone(),
            pairs,
            classes: model.classes().len(),
            words: model.vocabulary().len(),
            dim,
            total_d: model.total_d(),
        };
        trained.push((part, info, model));
    }
    progress(opts.parts.len(), opts.parts.len());
    let learned: Vec<_> = training.iter().map(|m| label_key(m)).collect();
    // The models, then each part's dictionary written batch by batch (never
    // every row at once), all in one transaction.
    let indexed = store.atomically(|store| {
        // The motions as they are at the commit: a label written by another
        // connection while the models were fitted still gets its row.
        let all = store.motions(&MotionFilter {
            source: Some(MotionSource::Manual),
            ..Default::default()
        })?;
        let manual: Vec<&MotionRecord> = all.iter().collect();
        let models: Vec<_> = trained.iter().map(|(p, i, m)| (*p, i, m)).collect();
        store.replace_models(&models)?;
        store.set_trained_labels(&learned)?;
        let counts = store.auto_counts()?;
        let mut indexed = Vec::new();
        for (part, info, model) in &trained {
            let rows = index_part(
                store,
                *part,
                model,
                &info.features,
                &manual,
                &counts,
                Reuse::Nothing,
            )?;
            indexed.push((*part, rows));
        }
        Ok::<_, EngineError>(indexed)
    })?;
    summary.indexed_motions = indexed
        .iter()
        .find(|(p, _)| *p == Part::Whole)
        .or(indexed.first())
        .map_or(0, |(_, n)| *n);
    summary.took_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(summary)
}

/// The labelled motions that train a model: manual, named, in one of `from`
/// (every collection when empty). The one definition of the training set.
pub fn training_motions<'a>(all: &'a [MotionRecord], from: &[String]) -> Vec<&'a MotionRecord> {
    all.iter()
        .filter(|m| {
            m.source == MotionSource::Manual && m.name.as_deref().is_some_and(|n| !n.is_empty())
        })
        .filter(|m| from.is_empty() || from.contains(&m.collection))
        .collect()
}

/// Names and durations (seconds, from each take's frame rate) of training motions.
fn training_units(store: &Store, training: &[&MotionRecord]) -> Result<TrainingSet, EngineError> {
    let mut fps = std::collections::HashMap::new();
    let mut units = TrainingSet::default();
    for m in training {
        let f = match fps.get(&m.take) {
            Some(&f) => f,
            None => {
                let f = store
                    .take(m.take)?
                    .map(|t| t.fps)
                    .filter(|f| *f > 0.0)
                    .unwrap_or(30.0);
                fps.insert(m.take, f);
                f
            }
        };
        units.push(
            m.name.as_deref().unwrap_or(""),
            (m.end_frame + 1 - m.start_frame).max(1) as f64 / f,
        );
    }
    Ok(units)
}
