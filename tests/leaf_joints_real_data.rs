//! Leaf hands, feet and heads without End Sites on real
//! Bandai takes (skipped with a reason when the shared data is absent): the
//! takes stripped of every End Site (so `Hand_L`, `Toes_L` and `Head` are bare
//! leaf joints, as many exporters write them) map structurally, their hand and
//! head-top points are extrapolated along the incoming bone, and
//!
//! - the standardised points and whole-take features stay within a stated
//!   tolerance of the original import's (measured: identical, see docs/formats.md);
//! - the `bandai-performer` protocol on a stripped copy of a subset gives the
//!   same AP as on the original subset.

mod common;

use buyofu::formats::bvh_write::write_bvh;
use buyofu::formats::{ReadOptions, read_bvh};
use buyofu::skeleton::standard_body::Point;
use buyofu::standardise::{StandardiseParams, standardise};
use std::path::{Path, PathBuf};

/// Point tolerance, metres (measured deviation 0; float noise is ~1e-12).
const POINT_TOL_M: f64 = 1e-6;
/// Whole-take feature tolerance, relative L2 (measured deviation 0).
const FEATURE_TOL: f64 = 1e-5;

#[test]
fn bandai_takes_without_end_sites_keep_their_points_and_features() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let files = common::bandai_bvh_files(&d, &["dataset-2"]);
    assert!(!files.is_empty());
    let params = StandardiseParams::default();
    let (mut n, mut worst_point, mut worst_feature) = (0usize, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    // Every 7th take: all contents, styles and session groups, in ~20 s.
    for p in files.iter().step_by(7) {
        let take = read_bvh(p, &ReadOptions::default()).unwrap();
        let bare = common::strip_end_sites(&take);
        assert!(bare.skeleton.joints.iter().all(|j| !j.is_end_site));
        let st = standardise(&take, &params, None).unwrap();
        let sb = match standardise(&bare, &params, None) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{}: {e}", p.display()));
                continue;
            }
        };
        assert_eq!(sb.body_map, "structural", "{}", p.display());
        assert_eq!((sb.units.as_str(), sb.up_axis.as_str()), ("cm", "+y"));
        let mut dp: f64 = 0.0;
        for f in 0..st.n_frames {
            for pt in Point::ALL {
                dp = dp.max((st.point(f, pt) - sb.point(f, pt)).length());
            }
        }
        let df = common::relative_l2(
            &common::whole_take_features(&st),
            &common::whole_take_features(&sb),
        );
        assert!(
            dp <= POINT_TOL_M && df <= FEATURE_TOL,
            "{}: points differ by {dp:.3e} m, features by {df:.3e}",
            p.display()
        );
        worst_point = worst_point.max(dp);
        worst_feature = worst_feature.max(df);
        n += 1;
    }
    eprintln!(
        "{n} Bandai takes stripped of End Sites: worst point deviation {worst_point:.3e} m, worst feature deviation {worst_feature:.3e} (relative L2); {} did not map",
        failures.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `eval --dataset bandai-performer --quick --part whole` on `data`: every
/// number under an `ap` key of the JSON report, in report order.
fn protocol_aps(data: &Path, json: &Path) -> Vec<f64> {
    common::Cli::new()
        .args(["eval", "--dataset", "bandai-performer", "--quick"])
        .args(["--part", "whole", "--data"])
        .arg(data)
        .arg("--json")
        .arg(json)
        .ok();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    match (k.as_str(), x.as_f64()) {
                        ("ap", Some(a)) => out.push(a),
                        _ => walk(x, out),
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
            _ => {}
        }
    }
    let mut aps = Vec::new();
    walk(&v, &mut aps);
    aps
}

#[test]
fn bandai_protocol_on_takes_without_end_sites_gives_the_same_ap() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (orig, bare) = (dir.path().join("orig"), dir.path().join("bare"));
    for root in [&orig, &bare] {
        std::fs::create_dir_all(root.join("bandai-namco/dataset-2/data")).unwrap();
        std::fs::copy(
            d.join("bandai-namco/index.tsv"),
            root.join("bandai-namco/index.tsv"),
        )
        .unwrap();
    }
    // Takes 001 and 002 of every content and style (a third of dataset-2).
    let subset: Vec<PathBuf> = common::bandai_bvh_files(&d, &["dataset-2"])
        .into_iter()
        .filter(|p| {
            let s = p.file_stem().unwrap().to_string_lossy().to_string();
            s.ends_with("_001") || s.ends_with("_002")
        })
        .collect();
    assert!(subset.len() > 50);
    for p in &subset {
        let name = p.file_name().unwrap();
        let rel = Path::new("bandai-namco/dataset-2/data").join(name);
        std::fs::copy(p, orig.join(&rel)).unwrap();
        let take = read_bvh(p, &ReadOptions::default()).unwrap();
        let mut buf = Vec::new();
        write_bvh(&common::strip_end_sites(&take), &mut buf).unwrap();
        assert!(!String::from_utf8_lossy(&buf).contains("End Site"));
        std::fs::write(bare.join(&rel), buf).unwrap();
    }
    let a = protocol_aps(&orig, &dir.path().join("orig.json"));
    let b = protocol_aps(&bare, &dir.path().join("bare.json"));
    eprintln!(
        "bandai-performer on {} takes: AP original {a:?}, without End Sites {b:?}",
        subset.len()
    );
    assert!(!a.is_empty() && a.len() == b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-6, "AP {x} -> {y}");
    }
}
