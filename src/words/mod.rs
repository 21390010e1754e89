//! Motion names -> words -> classes (single words and word pairs), paper section 3.4.
//!
//! ```
//! use buyofu::words::{tokenize, classes_of, ClassMode, ClassKey};
//! let w = tokenize("attention -> chair sit");
//! let pairs = classes_of(&w, ClassMode::Pairs);
//! assert_eq!(pairs.len(), 3);
//! assert_eq!(pairs[0], ClassKey::Pair("attention".into(), "chair".into()));
//! ```

pub mod pairs;
pub mod query;
pub mod related;
pub mod spelling;
pub mod stem;
pub mod synonyms;
pub mod tokenize;
pub mod vocabulary;

pub use pairs::{
    ClassKey, ClassMode, Term, classes_of, distinct_terms, distinct_words, query_classes,
    term_pairs, word_pairs,
};
pub use query::{Correction, ParsedQuery, Reason, parse_query};
pub use related::{Groups, GroupsError, describe_unknown, related_words};
pub use stem::stem;
pub use synonyms::{SynonymError, Synonyms};
pub use tokenize::{ArrowSide, Word, tokenize, tokenize_with};
pub use vocabulary::Vocabulary;
