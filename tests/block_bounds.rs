//! Block score bounds (`index::block_bounds`): every row of a block scores at
//! most its block's bound, for one-column, many-column and out-of-cohort
//! queries; the bounds are close enough to skip blocks; and a bound is refused
//! for a dictionary it was not built from.

mod common;

use buyofu::index::{BOUND_ROWS, BlockBounds};
use buyofu::rank::{self, RankParams};
use buyofu::words::{ClassMode, Synonyms};
use common::random_model::random_model_rows;

const QUERIES: [&str; 8] = [
    "kick",
    "walk left",
    "run punch",
    "walk left arm",
    "run punch leg",
    "right kick leg",
    "arm",
    "left right walk run",
];

#[test]
fn every_row_scores_at_most_its_blocks_bound() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let (mut checked, mut finite, mut tight) = (0usize, 0usize, 0usize);
    for (seed, mode) in [
        (1u64, ClassMode::Pairs),
        (2, ClassMode::Pairs),
        (3, ClassMode::Words),
        (4, ClassMode::DirectedPairs),
        (5, ClassMode::Pairs),
    ] {
        let (model, dict, _) = random_model_rows(seed, true, mode, 2000 + 37 * seed as usize);
        let bounds = BlockBounds::build(&model, &dict);
        assert_eq!(bounds.rows(), dict.rows());
        for q in QUERIES {
            let w = rank::parse_query(&model, q, &params, &syn).without_rivals();
            let scorer = w.scorer(&dict).unwrap();
            let Some(sb) = bounds.scan_bound(&scorer) else {
                continue;
            };
            let ub = sb.upper_all();
            assert_eq!(ub.len(), dict.rows().div_ceil(BOUND_ROWS));
            for (b, &u) in ub.iter().enumerate() {
                assert_eq!(u.to_bits(), sb.upper(b).to_bits());
                let rows = b * BOUND_ROWS..((b + 1) * BOUND_ROWS).min(dict.rows());
                let best = rows
                    .map(|r| scorer.score_one(r))
                    .fold(f32::NEG_INFINITY, f32::max);
                assert!(best <= u, "seed {seed} {q:?} block {b}: {best} > bound {u}");
                checked += 1;
                if u.is_finite() {
                    finite += 1;
                    if u - best < 1.0 {
                        tight += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 1000, "{checked} blocks checked");
    // A bound that is always infinite would be sound and useless.
    // (A query of many cohort columns over a small cohort may leave the
    // denominator unbounded.)
    assert!(finite * 2 >= checked, "{finite} of {checked} finite");
    assert!(
        tight * 2 >= finite,
        "{tight} of {finite} within 1 of the best row"
    );
    println!("{checked} blocks, {finite} bounded, {tight} within 1 of their best row");
}

#[test]
fn a_bound_is_refused_for_another_dictionary() {
    let params = RankParams::default().check().unwrap();
    let syn = Synonyms::default();
    let (model, dict, _) = random_model_rows(7, true, ClassMode::Pairs, 1500);
    let copy = dict.clone();
    let bounds = BlockBounds::build(&model, &dict);
    let w = rank::parse_query(&model, "walk left", &params, &syn).without_rivals();
    assert!(bounds.scan_bound(&w.scorer(&dict).unwrap()).is_some());
    // The same values at other addresses: not the dictionary the bounds describe.
    assert!(bounds.scan_bound(&w.scorer(&copy).unwrap()).is_none());
    // No T-norm: nothing to bound.
    let (model, dict, _) = random_model_rows(7, false, ClassMode::Pairs, 1500);
    let bounds = BlockBounds::build(&model, &dict);
    let w = rank::parse_query(&model, "walk left", &params, &syn).without_rivals();
    assert!(bounds.scan_bound(&w.scorer(&dict).unwrap()).is_none());
}
