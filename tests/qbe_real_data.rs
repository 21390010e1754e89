//! Query by example on real data (issue 17): the three protocols of `eval::qbe`
//! with floors set from the measured figures (README "Query by example") minus a
//! margin. DTW runs on a strided subset of the queries to keep the test short.
//! mocap6-qbe is left out here: under this machine's load it took 10 minutes
//! (README "Query by example"); run it with `buyofu eval --dataset mocap6-qbe`.

mod common;

use buyofu::eval::Protocol;
use buyofu::eval::qbe::{QbeParams, row, run};

/// (protocol, DTW queries per fold, floor on the default's AP, floor on DTW's AP).
/// Measured: default 0.871 / 0.778, DTW 0.955 / 0.676 (all queries).
const CASES: &[(Protocol, usize, f64, f64)] = &[
    (Protocol::Hdm05Qbe, 20, 0.82, 0.85),
    (Protocol::BandaiQbe, 10, 0.72, 0.55),
];

#[test]
fn qbe_protocols_reach_their_floors() {
    let Some(data) = common::shared_data() else {
        return;
    };
    for &(protocol, dtw_queries, floor, dtw_floor) in CASES {
        let p = QbeParams {
            dtw_queries: Some(dtw_queries),
            ..Default::default()
        };
        let r = run(protocol, &data, &p).unwrap();
        eprint!("{}", buyofu::eval::qbe::markdown(&r));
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
