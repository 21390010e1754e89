//! Sub-query ranking: the motions of the query's own shortest training names first.
//!
//! A partial query's classes are trained on every name holding its words: `walk`'s
//! single-word class is mostly `walk turn left` and `walk turn right` clips, and the
//! pair classes of `walk turn left` hold the turn's walking too. The names decide.
//! The query's *own* names are the training names holding every query word with the
//! fewest words (`walk normal`, `walk active`, ... for `walk`); its *rivals* are all
//! other names (`walk turn left normal`, `run normal`, and for `walk turn left` also
//! the plain walks). Rivals sharing no word matter: keeping only those that share
//! one put `walk` back at AP 0.571, since runs then outrank walks. Each name is scored as its own query on the same
//! scale (eq 11 with the same options, as a weighted mean: times |W| / sum w), and
//! a row loses `SPECIFIC_WEIGHT × max(0, best rival − best own name)`: a row that
//! looks more like a rival name than like any of the query's names drops below those
//! that do not, and keeps its order among them. A query no name holds (words of
//! different names) is left as it is.
//!
//! Measured on `eval --dataset bandai-content` (README): the weight 16 puts `walk`
//! at AP 0.855 (0.22 without); 8 gives 0.830, 64 gives 0.867 but lowers
//! bandai-take.

use super::model::Model;
use super::query::{QueryOptions, Weight};
use crate::words::{ClassMode, Side, Word};

/// Strength of the rival-name penalty (in ZT-normed eq 11 units).
pub const SPECIFIC_WEIGHT: f32 = 16.0;

/// The name queries of a query.
#[derive(Debug, Clone, PartialEq)]
pub struct Specific {
    /// Queries of the query's own (shortest) names.
    pub own: Vec<Weight>,
    /// Queries of the rival names.
    pub rivals: Vec<Weight>,
}

/// Names as slices of their sorted distinct words.
pub type Names<'a> = Vec<&'a [String]>;

/// The query's own names (holding every word of `query`, fewest words) and its
/// rivals (all other names); `None` when either is empty.
/// `query` and every name are sorted distinct words.
pub fn own_and_rivals<'a>(
    names: &'a [(Vec<String>, u32)],
    query: &[String],
) -> Option<(Names<'a>, Names<'a>)> {
    let holds = |n: &[String], q: &String| n.binary_search(q).is_ok();
    let min = names
        .iter()
        .filter(|(n, _)| query.iter().all(|q| holds(n, q)))
        .map(|(n, _)| n.len())
        .min()?;
    let (own, rivals): (Names<'a>, Names<'a>) = names
        .iter()
        .map(|(n, _)| n.as_slice())
        .partition(|n| n.len() == min && query.iter().all(|q| holds(n, q)));
    (!own.is_empty() && !rivals.is_empty()).then_some((own, rivals))
}

/// The name queries for a query's known distinct words, when the mode is pairs.
pub fn build(model: &Model, query: &[String], options: &QueryOptions) -> Option<Specific> {
    if options.mode != ClassMode::Pairs || query.is_empty() {
        return None;
    }
    let (own, rivals) = own_and_rivals(model.names(), query)?;
    let weights = |ns: Vec<&[String]>| -> Vec<Weight> {
        ns.into_iter()
            .map(|n| {
                let words = n
                    .iter()
                    .map(|w| Word {
                        text: w.clone(),
                        side: Side::Both,
                    })
                    .collect();
                Weight::from_words(model, words, options)
            })
            .filter(|w| !w.classes.is_empty())
            .collect()
    };
    let (own, rivals) = (weights(own), weights(rivals));
    (!own.is_empty() && !rivals.is_empty()).then_some(Specific { own, rivals })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(words: &[&str]) -> (Vec<String>, u32) {
        (words.iter().map(|s| s.to_string()).collect(), 1)
    }

    fn q(words: &[&str]) -> Vec<String> {
        words.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn own_names_and_rivals() {
        let names = vec![
            n(&["normal", "walk"]),
            n(&["left", "normal", "turn", "walk"]),
            n(&["normal", "right", "turn", "walk"]),
            n(&["normal", "run"]),
        ];
        let (own, rivals) = own_and_rivals(&names, &q(&["walk"])).unwrap();
        assert_eq!(own, vec![names[0].0.as_slice()]);
        assert_eq!(rivals.len(), 3);
        let (own, rivals) = own_and_rivals(&names, &q(&["left", "turn", "walk"])).unwrap();
        assert_eq!(own, vec![names[1].0.as_slice()]);
        assert_eq!(
            rivals.len(),
            3,
            "the plain walk, the right turn and the run"
        );
        // No name holds both words: nothing to reorder.
        assert!(own_and_rivals(&names, &q(&["run", "turn"])).is_none());
        assert!(own_and_rivals(&names, &q(&["kick"])).is_none());
        assert!(own_and_rivals(&names[3..], &q(&["run"])).is_none());
    }
}
