//! Query by example on real data: the three protocols of `eval::like`
//! with floors set from the measured figures (docs/query-by-example.md) minus a
//! margin. DTW runs on a strided subset of the queries to keep the test short
//! (over every mocap6 query it takes minutes; the default refines only the
//! scan's best 100 hits by DTW, which is seconds).

mod common;

use buyofu::eval::Protocol;
use buyofu::eval::like::{LikeParams, row, run};

/// (protocol, DTW queries per fold, floor on the default's AP, floor on DTW's AP).
/// Measured: default (profile scan, best 100 refined by the standardised sum
/// with DTW) 0.920 / 0.815 / 0.539, the scan alone 0.871 / 0.778 / 0.352, DTW
/// 0.955 / 0.676 / 0.809 (all queries).
const CASES: &[(Protocol, usize, f64, f64)] = &[
    (Protocol::Hdm05Qbe, 20, 0.88, 0.85),
    (Protocol::BandaiQbe, 10, 0.76, 0.55),
    (Protocol::Mocap6Qbe, 2, 0.48, 0.6),
];

#[test]
fn qbe_protocols_reach_their_floors() {
    let Some(data) = common::shared_data() else {
        return;
    };
    for &(protocol, dtw_queries, floor, dtw_floor) in CASES {
        let p = LikeParams {
            dtw_queries: Some(dtw_queries),
            ..Default::default()
        };
        let r = run(protocol, &data, &p).unwrap();
        eprint!("{}", buyofu::eval::like::markdown(&r));
        let default = r.results.iter().find(|x| x.method == "default").unwrap();
        assert!(
            default.queries > 10,
            "{protocol:?}: {} queries",
            default.queries
        );
        assert!(
            default.ap >= floor,
            "{protocol:?}: default AP {:.3} below {floor}",
            default.ap
        );
        // The refinement is what the default adds: it must rank better than the scan.
        let scan = row(&r, "profile (compact)").unwrap().ap;
        assert!(
            default.ap > scan,
            "{protocol:?}: default {:.3} not above the scan alone {scan:.3}",
            default.ap
        );
        let dtw = row(&r, "DTW").unwrap();
        assert!(dtw.ap >= dtw_floor, "{protocol:?}: DTW AP {:.3}", dtw.ap);
        // The compact table ranks about as well as the exact similarity it approximates.
        let exact = row(&r, "profile (exact)").unwrap().ap;
        let compact = row(&r, "profile (compact)").unwrap().ap;
        assert!(
            (exact - compact).abs() < 0.05,
            "{protocol:?}: profile exact {exact:.3} vs compact {compact:.3}"
        );
    }
}
