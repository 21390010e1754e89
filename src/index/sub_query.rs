//! Sub-query ranking: the motions of the query's own most specific training names first.
//!
//! A partial query's classes are trained on every name holding its words: `walk`'s
//! single-word class is mostly `walk turn left` and `walk turn right` clips, and the
//! pair classes of `walk turn left` hold the turn's walking too. The names decide.
//!
//! The *holders* are the training names holding every query word. The query's *own*
//! names are the holders that strictly contain no other holder: `walk normal`,
//! `walk active`, ... for `walk`, but not `walk turn left normal`, which adds words
//! to an own name the user could equally have meant. Containment, not word count,
//! decides: in a library of several vocabularies `kick normal` (two words) and
//! `kick left front 1 reps` (five) are both own names of `kick`, since neither holds
//! the other; counting words made the longer kicks rivals of `kick` and pushed them
//! below motions that have nothing to do with kicking. Within one vocabulary the two
//! rules agree wherever a longer name extends a shorter one.
//!
//! Every other name is a *rival*: the less specific holders, and the names lacking a
//! query word. Rivals sharing no word matter: keeping only those that share one put
//! `walk` back at AP 0.571, since runs then outrank walks. Each name is scored as its
//! own query on the same scale (eq 11 with the same options, as a weighted mean:
//! times |W| / sum w), and a row loses `SPECIFIC_WEIGHT × max(0, best rival − best
//! own name)`. That one margin is both demotions at once: with `A` the best own name,
//! `T` the best less specific holder and `O` the best name lacking a word,
//! `max(0, max(O, T) − A) = max(0, O − max(A, T)) + max(0, T − A)`, the margin by
//! which the row looks more like a name lacking a query word than like any holder,
//! plus the margin by which it looks more like a less specific holder than like an
//! own name. A query no name holds (words of different names) is left as it is.
//!
//! Labelled motions whose stored names are known are first put in name tiers by
//! those names (the ranking's `names` module); this penalty orders rows within a tier and
//! ranks rows whose name is unknown.
//!
//! Measured on `eval --dataset bandai-content` (docs/evaluation.md): the weight 16 puts `walk`
//! at AP 0.855 (0.22 without); 8 gives 0.830, 64 gives 0.867 but lowers
//! bandai-take.

use super::model::Model;
use super::query::{QueryOptions, Weight};
use crate::words::{ArrowSide, ClassMode, Word};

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

/// The query's own names (holding every word of `query` and strictly containing
/// no other name that does) and its rivals (all other names); `None` when either
/// is empty. `query` and every name are sorted distinct words.
pub fn own_and_rivals<'a>(
    names: &'a [(Vec<String>, u32)],
    query: &[String],
) -> Option<(Names<'a>, Names<'a>)> {
    let holds = |n: &[String], q: &[String]| q.iter().all(|w| n.binary_search(w).is_ok());
    let holders: Vec<&[String]> = names
        .iter()
        .map(|(n, _)| n.as_slice())
        .filter(|n| holds(n, query))
        .collect();
    if holders.is_empty() {
        return None;
    }
    // A holder that strictly contains another holder is less specific.
    let own_name =
        |n: &[String]| holds(n, query) && !holders.iter().any(|h| h.len() < n.len() && holds(n, h));
    let (own, rivals): (Names<'a>, Names<'a>) = names
        .iter()
        .map(|(n, _)| n.as_slice())
        .partition(|n| own_name(n));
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
                        side: ArrowSide::Both,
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

    /// `kick` in a library of two vocabularies: `kick normal` and the longer
    /// `kick left front 1 reps` are both its own names (neither holds the
    /// other), so the longer kicks are no rivals of `kick`.
    #[test]
    fn kick_in_two_vocabularies_owns_every_kick_name() {
        let names = vec![
            n(&["kick", "normal"]),
            n(&["1", "front", "kick", "left", "reps"]),
            n(&["1", "front", "kick", "reps", "right"]),
            n(&["normal", "walk"]),
            n(&["knee", "raise"]),
        ];
        let (own, rivals) = own_and_rivals(&names, &q(&["kick"])).unwrap();
        assert_eq!(own.len(), 3, "every kick name: {own:?}");
        assert_eq!(rivals, vec![names[3].0.as_slice(), names[4].0.as_slice()]);
        // A longer kick that extends an own name is still less specific.
        let mut more = names.clone();
        more.push(n(&["fast", "kick", "normal"]));
        let (own, rivals) = own_and_rivals(&more, &q(&["kick"])).unwrap();
        assert_eq!(own.len(), 3);
        assert!(rivals.contains(&more[5].0.as_slice()));
    }
}
