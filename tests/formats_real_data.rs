//! Real-data checks of the readers: every Bandai dataset-2 BVH, every HDM05
//! AMC with its actor's ASF, and the CMU mocap6 AMC with the stand-in ASF.
//!
//! The data lives outside the repository in `../shared/data` (relative to the
//! crate). When it is absent each test prints why and passes.
//!
//! Besides parsing, the tests run a small forward kinematics
//! (p_j = p_parent + G_parent·t_j, G_j = G_parent·R_j) and check that planted
//! feet stay put: with a wrong rotation convention the feet slide at 0.6-3 m/s.

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use buyofu::formats::{ReadOptions, read_amc, read_asf, read_bvh};
use buyofu::skeleton::Take;
use glam::{DQuat, DVec3};

fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == ext))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Global joint positions, frame-major, file units.
fn fk(take: &Take) -> Vec<DVec3> {
    let n = take.motion.n_joints;
    let mut pos = vec![DVec3::ZERO; n * take.motion.n_frames];
    let mut rot = vec![DQuat::IDENTITY; n];
    for f in 0..take.motion.n_frames {
        for (j, joint) in take.skeleton.joints.iter().enumerate() {
            let r = take.motion.rotations[f * n + j];
            let t = take.motion.translations[f * n + j];
            match joint.parent {
                Some(p) => {
                    pos[f * n + j] = pos[f * n + p] + rot[p] * t;
                    rot[j] = rot[p] * r;
                }
                None => {
                    pos[f * n + j] = t;
                    rot[j] = r;
                }
            }
        }
    }
    pos
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median speed (m/s, measured over 0.1 s so marker jitter does not count) of
/// joint `j` over its stance: the windows where it stays within `band` metres
/// of its lowest height (y-up) while the pelvis `hips` moves faster than
/// 0.3 m/s (so standing still at the start or end of a clip does not count).
fn stance_speed(
    take: &Take,
    pos: &[DVec3],
    j: usize,
    hips: usize,
    metres: f64,
    band: f64,
) -> Option<f64> {
    let n = take.motion.n_joints;
    let nf = take.motion.n_frames;
    let w = ((take.fps / 10.0).round() as usize).max(1);
    let min_y = (0..nf)
        .map(|f| pos[f * n + j].y * metres)
        .fold(f64::INFINITY, f64::min);
    let speed = |k: usize, f: usize| {
        (pos[f * n + k] - pos[(f - w) * n + k]).length() * metres * take.fps / w as f64
    };
    let speeds: Vec<f64> = (w..nf)
        .filter(|&f| pos[f * n + j].y.max(pos[(f - w) * n + j].y) * metres < min_y + band)
        .filter(|&f| speed(hips, f) > 0.3)
        .map(|f| speed(j, f))
        .collect();
    // A stance needs at least 0.2 s of such windows.
    (speeds.len() as f64 >= 0.2 * take.fps).then(|| median(speeds))
}

fn check_lengths_constant(take: &Take, pos: &[DVec3], name: &str) {
    let n = take.motion.n_joints;
    for (j, joint) in take.skeleton.joints.iter().enumerate() {
        let Some(p) = joint.parent else { continue };
        if take.skeleton.joints[p].parent.is_none() {
            continue; // the root's children may be animated (Bandai Hips)
        }
        let l0 = (pos[j] - pos[p]).length();
        for f in 1..take.motion.n_frames {
            let l = (pos[f * n + j] - pos[f * n + p]).length();
            assert!(
                (l - l0).abs() < 1e-3 * (1.0 + l0),
                "{name}: bone to {} changes length {l0} -> {l} at frame {f}",
                joint.name
            );
        }
    }
}

#[test]
fn bandai_dataset2_all() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let dir = d.join("bandai-namco/dataset-2/data");
    let paths = files(&dir, "bvh");
    if paths.is_empty() {
        eprintln!("skipping: no BVH in {}", dir.display());
        return;
    }
    let opts = ReadOptions::default();
    let t0 = Instant::now();
    let mut frames = 0;
    let mut walk_speeds = Vec::new();
    for p in &paths {
        let take = read_bvh(p, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(take.skeleton.joints.len(), 27, "{}", p.display());
        assert_eq!(
            take.skeleton
                .joints
                .iter()
                .filter(|j| j.is_end_site)
                .count(),
            5
        );
        assert_eq!(take.fps, 30.0);
        assert!(take.metres_per_unit.is_none());
        frames += take.motion.n_frames;
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let pos = fk(&take);
        check_lengths_constant(&take, &pos, &name);
        if name.starts_with("dataset-2_walk_") {
            for foot in ["Toes_L", "Toes_R"] {
                let j = take.skeleton.find(foot).unwrap();
                let s = stance_speed(&take, &pos, j, 1, 0.01, 0.03);
                walk_speeds.push(s.unwrap_or_else(|| panic!("{name}: no stance for {foot}")));
            }
        }
    }
    eprintln!(
        "bandai dataset-2: {} files, {frames} frames in {:?}; median stance toe speed {:.3} m/s over {} feet",
        paths.len(),
        t0.elapsed(),
        median(walk_speeds.clone()),
        walk_speeds.len()
    );
    assert_eq!(paths.len(), 420);
    assert_eq!(frames, 66_675);
    assert!(median(walk_speeds) < 0.15);
}

#[test]
fn hdm05_all() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let d = d.join("hdm05");
    let paths = files(&d.join("amc"), "amc");
    if paths.is_empty() {
        eprintln!("skipping: no AMC in {}", d.display());
        return;
    }
    let opts = ReadOptions::default();
    let mut asfs = std::collections::HashMap::new();
    for actor in ["bd", "bk", "dg", "mm", "tr"] {
        let asf = read_asf(&d.join(format!("asf/HDM_{actor}.asf")), &opts)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(asf.bones.len(), 30);
        assert!((asf.metres_per_unit - 0.0254 / 0.45).abs() < 1e-12);
        assert!(asf.angle_in_degrees);
        asfs.insert(actor.to_string(), asf);
    }
    let t0 = Instant::now();
    let mut frames = 0;
    let mut takes = Vec::new();
    for p in &paths {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let actor = name.split('_').nth(1).unwrap().to_string();
        let take = read_amc(p, &asfs[&actor], &opts).unwrap_or_else(|e| panic!("{e}"));
        frames += take.motion.n_frames;
        takes.push((name, take));
    }
    let elapsed = t0.elapsed();
    eprintln!(
        "hdm05: {} AMC files, {frames} frames parsed in {elapsed:?} ({:.0} frames/s)",
        paths.len(),
        frames as f64 / elapsed.as_secs_f64()
    );
    assert_eq!(paths.len(), 287);

    let mut squat = Vec::new();
    for (name, take) in &takes {
        assert_eq!(take.fps, 120.0);
        // 31 bones + root + 5 end sites (toes x2, head, fingers x2, thumbs x2 = 7)
        assert_eq!(take.skeleton.joints.len(), 1 + 30 + 7, "{name}");
        let pos = fk(take);
        check_lengths_constant(take, &pos, name);
        if name.contains("squat1Reps") {
            let m = take.metres_per_unit.unwrap();
            // The ball of the foot (`ltoes` sits at the end of `lfoot`); heels
            // may lift in a deep squat, so the ankle is not used.
            for foot in ["ltoes", "rtoes"] {
                let j = take.skeleton.find(foot).unwrap();
                let s = stance_speed(take, &pos, j, 0, m, 0.03);
                squat.push(s.unwrap_or_else(|| panic!("{name}: no stance for {foot}")));
            }
        }
    }
    let med = median(squat.clone());
    let worst = squat.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "hdm05 squats: median planted-foot speed {med:.3} m/s, worst clip {worst:.3} m/s over {} feet",
        squat.len()
    );
    assert!(med < 0.15, "planted feet slide at {med} m/s");
}

#[test]
fn cmu_mocap6_all() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let d = d.join("cmu-mocap6");
    let opts = ReadOptions::default();
    let asf_path = d.join("asf/stand-in-vicon.asf");
    if !asf_path.is_file() {
        eprintln!("skipping: {} is absent", asf_path.display());
        return;
    }
    let asf = read_asf(&asf_path, &opts).unwrap_or_else(|e| panic!("{e}"));
    let expected = [
        ("13_29", 4592),
        ("13_30", 2465),
        ("13_31", 3017),
        ("14_14", 4653),
        ("14_20", 4644),
    ];
    for (take_name, n) in expected {
        let take = read_amc(&d.join(format!("amc/{take_name}.amc")), &asf, &opts)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(take.motion.n_frames, n, "{take_name}");
        let pos = fk(&take);
        check_lengths_constant(&take, &pos, take_name);
    }
}
