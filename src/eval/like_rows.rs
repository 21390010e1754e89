//! The rows of a query-by-example report: which similarities, first stages
//! and refinements [`super::qbe`] measures, their labels and their JSON
//! settings, in row order. The report's rows and the fold's measurements are
//! matched by position, so both read the lists here.

use super::like::{DEFAULT_METHOD, DEFAULT_PIECES, PIECE_TOP};
use crate::features::dtw::{BAND, DTW_FPS};
use crate::index::like::LikeMethod;
use crate::index::refine::{DEFAULT_REFINE, REFINE_TOP, Refine};
use serde_json::json;

/// The rows a report has, in order: (method, label, kind).
pub(super) fn row_specs() -> Vec<(String, String, serde_json::Value)> {
    let mut out = Vec::new();
    for m in [
        LikeMethod::Profile,
        LikeMethod::Features,
        LikeMethod::Combined,
    ] {
        out.push((
            "ablation".to_string(),
            format!("{} (exact)", m.name()),
            json!({"similarity": m.name(), "table": "exact"}),
        ));
    }
    for m in [
        LikeMethod::Profile,
        LikeMethod::Features,
        LikeMethod::Combined,
    ] {
        out.push((
            if m == DEFAULT_METHOD && !DEFAULT_PIECES && DEFAULT_REFINE.is_none() {
                "default"
            } else {
                "ablation"
            }
            .to_string(),
            format!("{} (compact)", m.name()),
            json!({"similarity": m.name(), "table": "compact", "rank": crate::index::like::RANK}),
        ));
    }
    for m in [
        LikeMethod::Profile,
        LikeMethod::Features,
        LikeMethod::Combined,
    ] {
        out.push((
            if m == DEFAULT_METHOD && DEFAULT_PIECES {
                "default"
            } else {
                "ablation"
            }
            .to_string(),
            format!("{} + pieces (compact)", m.name()),
            json!({"similarity": m.name(), "table": "compact", "rank": crate::index::like::RANK, "pieces": "the example's candidates, best of them and the example"}),
        ));
    }
    for (m, how, top) in refines() {
        out.push((
            if m == DEFAULT_METHOD
                && DEFAULT_REFINE == Some(how)
                && top == REFINE_TOP
                && !DEFAULT_PIECES
            {
                "default"
            } else {
                "ablation"
            }
            .to_string(),
            format!(
                "{} (compact) {} DTW top {top}",
                m.name(),
                match how {
                    Refine::Dtw => "->",
                    Refine::Sum => "+",
                }
            ),
            json!({"similarity": m.name(), "table": "compact", "rank": crate::index::like::RANK,
                   "refine": how.name(), "refine_top": top, "fps": DTW_FPS, "band": BAND}),
        ));
    }
    for (how, name) in [("->", "dtw"), ("+", "sum")] {
        out.push((
            "ablation".to_string(),
            format!(
                "{} (compact) top {REFINE_TOP} and pieces' top {PIECE_TOP} {how} DTW",
                DEFAULT_METHOD.name()
            ),
            json!({"similarity": DEFAULT_METHOD.name(), "table": "compact", "refine": name,
                   "refine_top": REFINE_TOP, "piece_top": PIECE_TOP,
                   "pieces": "the example's candidates, each one's best hits added to the refined set"}),
        ));
    }
    for (m, compact, kind) in pose_rows() {
        let table = if compact { "compact" } else { "exact" };
        out.push((
            "ablation".to_string(),
            match kind {
                None => format!("{} ({table})", pose_name(m)),
                Some((how, top)) => format!(
                    "{} ({table}) {} DTW top {top}",
                    pose_name(m),
                    match how {
                        Refine::Dtw => "->",
                        Refine::Sum => "+",
                    }
                ),
            },
            json!({"similarity": pose_name(m), "table": table,
                   "pose_stats": "mean and sd of each DTW pose value over the motion",
                   "refine": kind.map(|k| k.0.name()), "refine_top": kind.map(|k| k.1)}),
        ));
    }
    for terms in fusion_rows() {
        out.push((
            "ablation".to_string(),
            format!(
                "profile top {REFINE_TOP} and poses top {REFINE_TOP}: {}",
                Term::joined(&terms)
            ),
            json!({"first_stage": "union of the compact profile and pose-statistics scans' best",
                   "refine_top": REFINE_TOP,
                   "key": terms.iter().map(|t| t.name()).collect::<Vec<_>>(),
                   "combination": "each term standardised over the union, added"}),
        ));
    }
    for terms in DTW_FUSIONS {
        out.push((
            "ablation".to_string(),
            format!(
                "DTW + {} over the whole gallery (exact views)",
                Term::joined(terms)
            ),
            json!({"key": terms.iter().map(|t| t.name()).chain(["DTW"]).collect::<Vec<_>>(),
                   "combination": "each term standardised over the gallery, added",
                   "fps": DTW_FPS, "band": BAND}),
        ));
    }
    out.push((
        "dtw".to_string(),
        "DTW".to_string(),
        json!({"fps": DTW_FPS, "band": BAND, "frame_distance": "euclidean, 20 points, waist-relative, facing frame"}),
    ));
    out
}

/// The pose-statistics view's name for a method over the pose views (the
/// feature half holds [`pose_stats`]).
pub(super) fn pose_name(m: LikeMethod) -> &'static str {
    match m {
        LikeMethod::Profile => "profile",
        LikeMethod::Features => "poses",
        LikeMethod::Combined => "profile + poses",
    }
}

/// A refinement and how many of the scan's best hits it re-orders.
pub(super) type Refined = Option<(Refine, usize)>;

/// The pose-statistics rows, in order: (method over the pose views, compact
/// table, refinement).
pub(super) fn pose_rows() -> Vec<(LikeMethod, bool, Refined)> {
    let mut out = Vec::new();
    for compact in [false, true] {
        for m in [LikeMethod::Features, LikeMethod::Combined] {
            out.push((m, compact, None));
        }
    }
    for m in [LikeMethod::Features, LikeMethod::Combined] {
        for how in [Refine::Dtw, Refine::Sum] {
            out.push((m, true, Some((how, REFINE_TOP))));
        }
    }
    out
}

/// A term of the fused key of the `profile top .. and poses top ..` rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Term {
    /// The compact profile score.
    Profile,
    /// The compact pose-statistics score.
    Poses,
    /// Minus the DTW cost to the example.
    Dtw,
    /// The exact feature-vector score (the hits' full feature vectors).
    Features,
}

impl Term {
    /// The names of `terms`, joined by " + " (a row's label).
    pub(super) fn joined(terms: &[Term]) -> String {
        terms
            .iter()
            .map(|t| t.name())
            .collect::<Vec<_>>()
            .join(" + ")
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            Term::Profile => "profile",
            Term::Poses => "poses",
            Term::Dtw => "DTW",
            Term::Features => "features (exact)",
        }
    }
}

/// The exact views fused with DTW over the whole gallery, after DTW's row:
/// each view's score standardised over the gallery, added to DTW's (minus
/// the cost, standardised). They show whether any view adds to DTW itself.
pub(super) const DTW_FUSIONS: [&[Term]; 4] = [
    &[Term::Profile],
    &[Term::Features],
    &[Term::Poses],
    &[Term::Features, Term::Poses],
];

/// The fused rows' keys (fixed before measuring them).
pub(super) fn fusion_rows() -> Vec<Vec<Term>> {
    vec![
        vec![Term::Profile, Term::Dtw],
        vec![Term::Profile, Term::Poses, Term::Dtw],
        vec![Term::Profile, Term::Dtw, Term::Features],
        vec![Term::Profile, Term::Poses, Term::Dtw, Term::Features],
    ]
}

/// How many of the scan's best hits a report's refined rows re-order: the
/// shipped [`REFINE_TOP`] and larger ones, to show the trend.
pub(super) const REFINE_TOPS: [usize; 3] = [REFINE_TOP, 300, 1000];

/// The refinements every report measures, in row order: (how, top).
pub(super) fn refines() -> Vec<(LikeMethod, Refine, usize)> {
    let firsts = [LikeMethod::Features, LikeMethod::Combined]
        .into_iter()
        .flat_map(|m| [(m, Refine::Dtw, REFINE_TOP), (m, Refine::Sum, REFINE_TOP)]);
    REFINE_TOPS
        .iter()
        .flat_map(|&t| {
            [
                (DEFAULT_METHOD, Refine::Dtw, t),
                (DEFAULT_METHOD, Refine::Sum, t),
            ]
        })
        .chain(firsts)
        .collect()
}
