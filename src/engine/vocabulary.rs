//! A part's trained vocabulary: the object `buyofu words --json` prints and
//! `GET /api/vocabulary` answers (one function, so the two cannot drift).

use super::EngineError;
use crate::features::Part;
use crate::store::Store;
use crate::words::ClassKey;
use std::collections::BTreeMap;

/// One word with its training count.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WordCount {
    /// The word.
    pub word: String,
    /// Training motions whose name holds it.
    pub count: u32,
}

/// One trained word pair with its training count.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairCount {
    /// The two words.
    pub pair: [String; 2],
    /// Training motions whose name holds both.
    pub count: u32,
}

/// What a part's model knows.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrainedWords {
    /// The part's name.
    pub part: String,
    /// Words in the model's order.
    pub words: Vec<WordCount>,
    /// Word pairs, most trained first (ties by words).
    pub pairs: Vec<PairCount>,
    /// User synonyms: typed word -> trained words.
    pub synonyms: BTreeMap<String, String>,
}

/// The vocabulary of `part`'s model; [`EngineError::NoModel`] when untrained.
pub fn vocabulary(store: &Store, part: Part) -> Result<TrainedWords, EngineError> {
    let synonyms = store.synonyms()?.into_iter().collect();
    let (model, _) = store.model(part)?.ok_or(EngineError::NoModel(part))?;
    let words = model
        .vocabulary()
        .iter()
        .map(|(w, c)| WordCount {
            word: w.to_string(),
            count: c,
        })
        .collect();
    let mut pairs: Vec<PairCount> = model
        .classes()
        .iter()
        .filter_map(|c| match &c.key {
            ClassKey::Pair(x, y) => Some(PairCount {
                pair: [x.clone(), y.clone()],
                count: c.count,
            }),
            _ => None,
        })
        .collect();
    pairs.sort_by(|p, q| q.count.cmp(&p.count).then(p.pair.cmp(&q.pair)));
    Ok(TrainedWords {
        part: part.name().into(),
        words,
        pairs,
        synonyms,
    })
}
