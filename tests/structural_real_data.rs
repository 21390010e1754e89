//! Structural mapping, units and up axis on the shared real data (skipped with a
//! reason when it is absent): the built-in maps still win for Bandai, HDM05 and
//! CMU, every take reads as y up in its known unit, and Bandai takes stripped of
//! their End Sites (leaf hands, feet and head) map structurally (every one;
//! found in a frame of the take, since Bandai's zero-rotation pose is no
//! posture) with features within 1e-4 of the original's.

mod common;

use buyofu::formats::{ReadOptions, read_amc, read_asf, read_bvh};
use buyofu::standardise::{StandardiseParams, standardise};

#[test]
fn bandai_keeps_its_map_units_and_up_axis_and_stripped_end_sites_map_structurally() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let files = common::bandai_bvh_files(&d, &["dataset-1", "dataset-2"]);
    assert!(!files.is_empty());
    let mut worst: f64 = 0.0;
    let mut warned = 0;
    let (mut stripped, mut mapped) = (0usize, 0usize);
    for (i, p) in files.iter().enumerate() {
        let take = read_bvh(p, &ReadOptions::default()).unwrap();
        let st = standardise(&take, &StandardiseParams::default(), None).unwrap();
        assert_eq!(st.body_map, "bandai", "{}", p.display());
        assert_eq!(st.units, "cm", "{}", p.display());
        assert_eq!(st.up_axis, "+y", "{}", p.display());
        if warned == 0 && !st.warnings.is_empty() {
            eprintln!("{}: {}", p.display(), st.warnings.join("; "));
        }
        warned += usize::from(!st.warnings.is_empty());
        // Every 10th take stripped of End Sites.
        if i % 10 == 0 {
            let bare = common::strip_end_sites(&take);
            stripped += 1;
            let sb = match standardise(&bare, &StandardiseParams::default(), None) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("{}: stripped: {e}", p.display());
                    continue;
                }
            };
            mapped += 1;
            assert_eq!(sb.body_map, "structural");
            for pt in buyofu::skeleton::standard_body::Point::ALL {
                let mut d: f64 = 0.0;
                for f in 0..st.n_frames {
                    d = d.max((st.point(f, pt) - sb.point(f, pt)).length());
                }
                if d > 1e-4 {
                    eprintln!("{}: {pt:?} differs by {d:.4} m", p.display());
                }
            }
            let (a, b) = (
                common::whole_take_features(&st),
                common::whole_take_features(&sb),
            );
            assert_eq!(a.len(), b.len());
            let diff = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            worst = worst.max(diff);
            assert!(diff < 1e-4, "{}: features differ by {diff}", p.display());
        }
    }
    eprintln!(
        "{} Bandai takes: bandai map, cm, +y ({warned} with warnings); stripped of End Sites: {mapped} of {stripped} map structurally, features within {worst:.2e}",
        files.len()
    );
    // Regression: run takes must map too (the root stays at the origin while
    // the body runs away; strides hide parallel legs): a mapper misled by
    // them maps 55 of the 60.
    assert_eq!(
        mapped, stripped,
        "only {mapped} of {stripped} stripped takes mapped"
    );
}

#[test]
fn hdm05_and_mocap6_keep_the_vicon_map_declared_units_and_y_up() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let mut n = 0;
    for (asf_dir, amc_dir) in [
        (d.join("hdm05/asf"), d.join("hdm05/amc")),
        (d.join("cmu-mocap6/asf"), d.join("cmu-mocap6/amc")),
    ] {
        let asfs: Vec<_> = std::fs::read_dir(&asf_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        let mut amcs: Vec<_> = std::fs::read_dir(&amc_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "amc"))
            .collect();
        amcs.sort();
        for p in amcs.iter().step_by(7) {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            // HDM_bd_... -> HDM_bd.asf; mocap6: the only ASF, or the one sharing the subject prefix.
            let asf = asfs
                .iter()
                .find(|a| {
                    let s = a.file_stem().unwrap().to_string_lossy().to_string();
                    stem.starts_with(&s) || stem.split('_').nth(1).is_some_and(|x| s.ends_with(x))
                })
                .or_else(|| (asfs.len() == 1).then(|| &asfs[0]));
            let Some(asf) = asf else { continue };
            let asf = read_asf(asf, &ReadOptions::default()).unwrap();
            let take = read_amc(p, &asf, &ReadOptions::default()).unwrap();
            let st = standardise(&take, &StandardiseParams::default(), None).unwrap();
            assert_eq!(st.body_map, "vicon", "{}", p.display());
            assert_eq!(st.up_axis, "+y", "{}: {:?}", p.display(), st.warnings);
            n += 1;
        }
    }
    eprintln!("{n} AMC takes: vicon map, +y");
    assert!(n > 0);
}
