//! Standardisation checks on the shared real data (skipped when it is absent).
//!
//! The quick self-check of method.md section 11: with correct forward kinematics
//! a planted foot hardly moves (0.02-0.12 m/s); with a wrong rotation order it
//! slides at 0.6-3 m/s.

mod common;

use buyofu::formats::{ReadOptions, read_amc, read_asf, read_bvh};
use buyofu::skeleton::standard_body::Point;
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use std::path::PathBuf;

/// The 10th percentile over frames of the slower ankle's speed, m/s.
fn planted_foot_speed(t: &StandardisedTake) -> f64 {
    // Speed over 0.1 s, so that 120 fps jitter does not dominate.
    let k = ((t.fps / 10.0).round() as usize).max(1);
    let mut v = Vec::new();
    for f in k..t.n_frames {
        let s = |p| (t.point(f, p) - t.point(f - k, p)).length() * t.fps / k as f64;
        v.push(s(Point::LAnkle).min(s(Point::RAnkle)));
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 10]
}

fn check_bones(t: &StandardisedTake) {
    for f in (0..t.n_frames).step_by(7) {
        for p in Point::ALL {
            if let Some(q) = p.parent() {
                let l = (t.point(f, p) - t.point(f, q)).length();
                assert!(
                    (l - p.standard_bone_length()).abs() < 1e-4,
                    "{p:?} frame {f}: {l}"
                );
            }
        }
    }
}

/// The files of `dir` whose names pass `keep`, with their names.
fn files_named(dir: &std::path::Path, keep: impl Fn(&str) -> bool) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if keep(&name) {
            out.push((p, name));
        }
    }
    out
}

/// Standard bones, and a planted foot slower than `max_speed` m/s.
fn check_planted_and_standard(name: &str, st: &StandardisedTake, max_speed: f64) {
    check_bones(st);
    let v = planted_foot_speed(st);
    eprintln!(
        "{name}: planted foot {v:.3} m/s, own leg {:.3} m",
        st.own_leg_m
    );
    assert!(v < max_speed, "{name}: planted foot slides at {v} m/s");
}

#[test]
fn bandai_walk_foot_is_planted_and_bones_are_standard() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let files = files_named(&d.join("bandai-namco/dataset-2/data"), |name| {
        name.contains("_walk_") && name.ends_with(".bvh")
    });
    assert!(!files.is_empty());
    for (p, name) in files {
        let take = read_bvh(&p, &ReadOptions::default()).unwrap();
        let st = standardise(&take, &StandardiseParams::default(), None).unwrap();
        assert!((st.metres_per_unit - 0.01).abs() < 1e-12, "Bandai is in cm");
        check_planted_and_standard(&name, &st, 0.2);
    }
}

#[test]
fn hdm05_jog_foot_is_planted_and_bones_are_standard() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let files = files_named(&d.join("hdm05/amc"), |name| {
        name.contains("jogLeftCircle") || name.contains("sneak")
    });
    let n = files.len();
    for (p, name) in files {
        let actor = name.split('_').nth(1).unwrap();
        let asf = read_asf(
            &d.join(format!("hdm05/asf/HDM_{actor}.asf")),
            &ReadOptions::default(),
        )
        .unwrap();
        let take = read_amc(&p, &asf, &ReadOptions::default()).unwrap();
        let st = standardise(&take, &StandardiseParams::default(), None).unwrap();
        check_planted_and_standard(&name, &st, 0.3);
        assert!(
            (0.7..0.95).contains(&st.own_leg_m),
            "{name}: leg {}",
            st.own_leg_m
        );
    }
    assert!(n > 0);
}
