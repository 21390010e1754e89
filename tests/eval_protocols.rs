//! The evaluation harness: the synthetic protocol (always) and the real-data
//! targets of the evaluation issue (skipped with a reason when the data is absent).

mod common;

use buyofu::eval::{EvalParams, MethodSet, Protocol};
use buyofu::features::Part;
use std::path::Path;

/// Rows of the main methods through the library's one evaluation entry point.
fn rows(protocol: Protocol, data: &Path, parts: &[Part]) -> Vec<buyofu::eval::ResultRow> {
    let params = EvalParams {
        parts: parts.to_vec(),
        methods: MethodSet::Main,
        ..Default::default()
    };
    buyofu::eval::run(protocol, Some(data), &params)
        .unwrap()
        .results
}

fn get<'a>(rows: &'a [buyofu::eval::ResultRow], method: &str) -> &'a buyofu::eval::ResultRow {
    rows.iter().find(|r| r.method == method).unwrap()
}

#[test]
fn synthetic_protocol_full_method_beats_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let set = buyofu::synth::generate(&buyofu::synth::SynthParams {
        seed: 1,
        ..Default::default()
    });
    buyofu::synth::write_set(&set, dir.path()).unwrap();
    let r = rows(Protocol::Synthetic, dir.path(), &[Part::Whole]);
    let (b, p, d) = (get(&r, "baseline"), get(&r, "paper"), get(&r, "default"));
    eprintln!(
        "synthetic AP: baseline {:.3}, paper {:.3}, default {:.3} ({} queries)",
        b.ap, p.ap, d.ap, d.queries
    );
    assert!(d.queries > 20);
    assert!(
        d.ap > b.ap + 0.1 && p.ap > b.ap,
        "default {} paper {} baseline {}",
        d.ap,
        p.ap,
        b.ap
    );
}

/// Targets: AP >= 0.95 on hdm05, >= 0.88 on bandai-performer, >= 0.82 on bandai-take.
#[test]
fn clip_protocol_targets_on_real_data() {
    let Some(d) = common::shared_data() else {
        return;
    };
    for (p, target, queries) in [
        (Protocol::Hdm05, 0.95, 55),
        (Protocol::BandaiPerformer, 0.88, 30),
        (Protocol::BandaiTake, 0.82, 189),
        (Protocol::BandaiContent, 0.97, 30),
    ] {
        let r = rows(p, &d, &[Part::Whole]);
        let (b, d0) = (get(&r, "baseline"), get(&r, "default"));
        eprintln!(
            "{}: default AP {:.3} RR {:.3}; baseline AP {:.3}",
            p.name(),
            d0.ap,
            d0.rr,
            b.ap
        );
        assert_eq!(d0.queries, queries, "{}", p.name());
        assert!(d0.ap >= target, "{}: AP {} below {target}", p.name(), d0.ap);
        assert!(d0.ap > b.ap && d0.rr > b.rr);
        // Sub-query ranking: no content below 0.85, `walk` included.
        if p == Protocol::BandaiContent {
            for (q, ap) in &d0.per_query_ap {
                assert!(*ap >= 0.85, "bandai-content `{q}`: AP {ap}");
            }
            assert!(d0.per_query_ap.contains_key("walk"));
        }
    }
}

/// Targets of the candidates protocols for the shipped ranking (the `default`
/// method's `fused` row): AP >= 0.65 and agreement >= 0.70, and better than the
/// plain whole-body default.
#[test]
fn candidates_protocol_targets_on_real_data() {
    let Some(d) = common::shared_data() else {
        return;
    };
    for p in [
        Protocol::Mocap6,
        Protocol::ConcatHdm05,
        Protocol::ConcatBandai,
    ] {
        let params = EvalParams {
            parts: vec![Part::Whole],
            methods: MethodSet::Default,
            ..Default::default()
        };
        let r = buyofu::eval::run(p, Some(&d), &params).unwrap().results;
        let whole = r.iter().find(|r| r.part == "whole").unwrap();
        let fused = r.iter().find(|r| r.part == "fused").unwrap();
        let (fa, wa) = (fused.agreement.unwrap(), whole.agreement.unwrap());
        eprintln!(
            "{}: fused AP {:.3} agreement {fa:.3}; whole AP {:.3} agreement {wa:.3}",
            p.name(),
            fused.ap,
            whole.ap
        );
        assert_eq!(fused.method, "default");
        assert_eq!(fused.queries, whole.queries, "{}", p.name());
        assert!(fused.ap >= 0.65, "{}: AP {}", p.name(), fused.ap);
        assert!(fa >= 0.70, "{}: agreement {fa}", p.name());
        assert!(fused.ap > whole.ap, "{}", p.name());
    }
}
