//! What the ranking needs of the training set: each training unit's name and
//! duration, for the duration prior of candidates.

use crate::index::duration::NameGroups;
use serde::{Deserialize, Serialize};

/// The training units of a model: names and durations in seconds, parallel.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct TrainingSet {
    /// The name of each training unit.
    pub names: Vec<String>,
    /// Its duration, seconds.
    pub seconds: Vec<f64>,
    /// The names grouped, made on first use by [`TrainingSet::name_groups`]
    /// (a loaded searcher fits every query's duration prior against them).
    #[serde(skip)]
    groups: std::sync::OnceLock<NameGroups>,
}

impl PartialEq for TrainingSet {
    fn eq(&self, other: &Self) -> bool {
        self.names == other.names && self.seconds == other.seconds
    }
}

impl TrainingSet {
    /// Adds one unit.
    pub fn push(&mut self, name: &str, seconds: f64) {
        self.names.push(name.to_string());
        self.seconds.push(seconds);
        self.groups = std::sync::OnceLock::new();
    }

    /// The distinct names with their units (made once; `names` must not be
    /// changed except through [`TrainingSet::push`] after the first call).
    pub fn name_groups(&self) -> &NameGroups {
        self.groups
            .get_or_init(|| NameGroups::new(&self.name_refs()))
    }

    /// The names as string slices.
    pub fn name_refs(&self) -> Vec<&str> {
        self.names.iter().map(String::as_str).collect()
    }

    /// Number of units.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when there is no unit.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

/// What a stored model was trained on and with: the typed, versioned training
/// description kept beside each part's model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// Format version ([`TrainingInfo::VERSION`]); another version is refused.
    pub version: u32,
    /// Feature parameters of the model (re-indexing uses the same).
    pub features: crate::features::FeatureParams,
    /// CLAFIC, class and query configuration.
    pub config: crate::index::model::Config,
    /// Collections whose labelled motions trained it (empty: all).
    pub from: Vec<String>,
    /// Labelled motions trained on.
    pub training_motions: usize,
    /// Training units (labelled motions, plus candidates inside them) with
    /// their durations: the duration prior of candidates.
    pub units: TrainingSet,
    /// Word-pair classes.
    pub pairs: usize,
    /// Classes of every kind.
    pub classes: usize,
    /// Vocabulary size.
    pub words: usize,
    /// Feature dimension.
    pub dim: usize,
    /// Sum of the subspace dimensions.
    pub total_d: usize,
}

impl TrainingInfo {
    /// The current format version.
    pub const VERSION: u32 = 1;
}
