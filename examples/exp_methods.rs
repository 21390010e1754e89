//! Runs a candidates protocol with the default-family ablation rows only (tuning aid).
use buyofu::eval::{EvalParams, Protocol, candidates, methods};
use buyofu::features::Part;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let p = match args.get(1).map(|s| s.as_str()) {
        Some("mocap6") => Protocol::Mocap6,
        Some("concat-hdm05") => Protocol::ConcatHdm05,
        _ => Protocol::ConcatBandai,
    };
    let specs: Vec<_> = methods::all_methods(Default::default())
        .into_iter()
        .filter(|m| m.label.starts_with("default"))
        .collect();
    let f_max: f64 = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(180.0);
    let only: Option<&String> = args.get(3);
    let specs: Vec<_> = specs
        .into_iter()
        .filter(|s| only.is_none_or(|o| s.label.contains(o.as_str())))
        .collect();
    let segment = buyofu::segment::SegmentParams {
        f_max,
        ..Default::default()
    };
    let params = EvalParams {
        parts: vec![Part::Whole],
        min_pair_count: if p == Protocol::Mocap6 { 1 } else { 5 },
        segment,
        ..Default::default()
    };
    let r = candidates::run(
        p,
        std::path::Path::new("../shared/data"),
        &specs,
        &params,
        1,
    )
    .unwrap();
    for row in r.results {
        println!(
            "{:<32} AP {:.3} RR {:.3} agreement {:.3}",
            row.label,
            row.ap,
            row.rr,
            row.agreement.unwrap_or(f64::NAN)
        );
    }
}
