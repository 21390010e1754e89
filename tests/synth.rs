//! Synthetic set: determinism, boundaries, skeleton consistency, BVH structure,
//! rest-pose independence.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use buyofu::formats::bvh_write::{write_bvh, zxy_degrees_to_quat};
use buyofu::skeleton::{Skeleton, Take};
use buyofu::synth::postures::{POSTURE_NAMES, TRANSITIONS};
use buyofu::synth::skeleton::{N_JOINTS, j};
use buyofu::synth::{RestChoice, SynthParams, generate, write_set};
use glam::{DQuat, DVec3};

fn small() -> SynthParams {
    SynthParams {
        seed: 11,
        performers: 3,
        takes_per_performer: 2,
        motions_per_take: 4,
        unlabelled_takes_per_performer: 1,
        motions_per_unlabelled_take: 8,
        ..Default::default()
    }
}

/// Test-only forward kinematics: global positions of frame `f`, file units.
fn fk(take: &Take, f: usize) -> Vec<DVec3> {
    let n = take.skeleton.joints.len();
    let mut g = vec![DQuat::IDENTITY; n];
    let mut p = vec![DVec3::ZERO; n];
    for (i, jt) in take.skeleton.joints.iter().enumerate() {
        let r = take.motion.rotations[f * n + i];
        let t = take.motion.translations[f * n + i];
        match jt.parent {
            None => {
                g[i] = r;
                p[i] = t;
            }
            Some(pa) => {
                g[i] = g[pa] * r;
                p[i] = p[pa] + g[pa] * t;
            }
        }
    }
    p
}

fn read_dir_bytes(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn same_seed_same_bytes() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let wa = write_set(&generate(&small()), a.path()).unwrap();
    write_set(&generate(&small()), b.path()).unwrap();
    let fa = read_dir_bytes(a.path());
    let fb = read_dir_bytes(b.path());
    assert_eq!(fa.len(), 3 * 3 + 3);
    assert_eq!(fa, fb);
    assert!(wa.bvh_files.iter().all(|p| p.exists()));
    assert!(fa.contains_key("p1/p1_take01.bvh") && fa.contains_key("p3/p3_long01.bvh"));
    let other = SynthParams {
        seed: 12,
        ..small()
    };
    assert_ne!(generate(&other), generate(&small()));
}

#[test]
fn tsv_files() {
    let set = generate(&small());
    let dir = tempfile::tempdir().unwrap();
    let w = write_set(&set, dir.path()).unwrap();
    let labels = std::fs::read_to_string(&w.labels).unwrap();
    let truth = std::fs::read_to_string(&w.truth).unwrap();
    let perf = std::fs::read_to_string(&w.performers).unwrap();
    let n_lab: usize = set
        .takes
        .iter()
        .filter(|t| t.labelled)
        .map(|t| t.segments.len())
        .sum();
    let n_tru: usize = set
        .takes
        .iter()
        .filter(|t| !t.labelled)
        .map(|t| t.segments.len())
        .sum();
    assert_eq!(labels.lines().count(), n_lab + 1);
    assert_eq!(truth.lines().count(), n_tru + 1);
    assert_eq!(perf.lines().count(), set.takes.len() + 1);
    assert!(labels.starts_with('#'));
    for line in labels.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        assert_eq!(cols.len(), 5, "{line}");
        assert!(cols[0].contains("_take"));
        let (s, e): (usize, usize) = (cols[1].parse().unwrap(), cols[2].parse().unwrap());
        assert!(s <= e);
        assert_eq!(cols[3], "whole");
        assert!(
            TRANSITIONS.iter().any(|t| t.name() == cols[4]),
            "{}",
            cols[4]
        );
    }
    assert!(
        truth
            .lines()
            .skip(1)
            .all(|l| l.split('\t').next().unwrap().contains("_long"))
    );
    assert!(perf.lines().skip(1).all(|l| {
        let c: Vec<&str> = l.split('\t').collect();
        c.len() == 2 && c[0].starts_with(c[1])
    }));
}

#[test]
fn boundaries_are_a_valid_chain() {
    for fps in [30.0, 120.0] {
        let set = generate(&SynthParams { fps, ..small() });
        assert_eq!(set.takes.iter().filter(|t| t.labelled).count(), 6);
        assert_eq!(set.takes.iter().filter(|t| !t.labelled).count(), 3);
        for t in &set.takes {
            let want = if t.labelled { 4 } else { 8 };
            assert_eq!(t.segments.len(), want);
            assert_eq!(t.segments[0].start_frame, 0);
            assert_eq!(
                t.segments.last().unwrap().end_frame,
                t.take.motion.n_frames - 1
            );
            for w in t.segments.windows(2) {
                assert_eq!(w[0].end_frame + 1, w[1].start_frame);
                let (a, b) = (&w[0].name, &w[1].name);
                let to = a.split(" -> ").nth(1).unwrap();
                let from = b.split(" -> ").next().unwrap();
                assert_eq!(to, from, "{a} then {b}");
            }
            for s in &t.segments {
                let secs = (s.end_frame + 1 - s.start_frame) as f64 / fps;
                // Motion 0.6..2.0 s plus holds (≤ 0.375 s) and the take's lead-in/out (≤ 0.5 s each).
                assert!((0.6..=3.0).contains(&secs), "{} {secs}", s.name);
                assert!(POSTURE_NAMES.iter().any(|p| s.name.starts_with(p)));
            }
            assert_eq!(t.take.fps, fps);
        }
    }
}

#[test]
fn bone_lengths_constant_and_feet_on_floor() {
    let set = generate(&small());
    for t in &set.takes {
        let sk = &t.take.skeleton;
        assert_eq!(sk.joints.len(), N_JOINTS);
        let p0 = fk(&t.take, 0);
        let mut min_floor = f64::INFINITY;
        for f in 0..t.take.motion.n_frames {
            let p = fk(&t.take, f);
            for (i, jt) in sk.joints.iter().enumerate() {
                if let Some(pa) = jt.parent {
                    let l = (p[i] - p[pa]).length();
                    assert!(
                        (l - jt.offset.length()).abs() < 1e-9,
                        "{} frame {f}",
                        jt.name
                    );
                    assert!(((p0[i] - p0[pa]).length() - l).abs() < 1e-9);
                }
            }
            let lowest = [j::TOES_L, j::TOES_L_END, j::TOES_R, j::TOES_R_END]
                .iter()
                .map(|&i| p[i].y)
                .fold(f64::INFINITY, f64::min);
            assert!(
                lowest > -1e-6,
                "{} frame {f}: toes below the floor {lowest}",
                t.name
            );
            min_floor = min_floor.min(lowest);
            // Head above hips, hips at a plausible height (cm).
            assert!(p[j::HEAD].y > p[j::HIPS].y + 30.0);
            assert!((50.0..120.0).contains(&p[j::HIPS].y), "{}", p[j::HIPS].y);
        }
        assert!(min_floor < 1.0);
    }
}

#[test]
fn t_pose_and_arms_down_move_identically() {
    let [(ta, sa), (tt, st)] = common::synth_rows::rest_pose_twins(77, 5, 10, 9);
    assert_eq!(sa, st);
    assert_ne!(ta.skeleton, tt.skeleton);
    assert!(tt.skeleton.joints[j::LOWER_ARM_L].offset.x > 20.0);
    assert_eq!(ta.motion.n_frames, tt.motion.n_frames);
    let mut worst = 0.0f64;
    for f in 0..ta.motion.n_frames {
        let (pa, pt) = (fk(&ta, f), fk(&tt, f));
        for i in 0..N_JOINTS {
            worst = worst.max((pa[i] - pt[i]).length() * 0.01); // cm -> m
        }
    }
    assert!(worst < 1e-6, "max difference {worst} m");
    // Also through generate(): the choice of rest pose only changes the skeleton.
    let p = SynthParams {
        rest: RestChoice::AllTPose,
        ..small()
    };
    let q = SynthParams {
        rest: RestChoice::AllArmsDown,
        ..small()
    };
    let (gt, ga) = (generate(&p), generate(&q));
    for (x, y) in gt.takes.iter().zip(&ga.takes) {
        assert_eq!(x.segments, y.segments);
        for f in (0..x.take.motion.n_frames).step_by(7) {
            let (px, py) = (fk(&x.take, f), fk(&y.take, f));
            for i in 0..N_JOINTS {
                assert!((px[i] - py[i]).length() * 0.01 < 1e-6);
            }
        }
    }
}

/// Minimal test-only BVH structure reader: joint names with channel counts (End
/// Sites as `None`), frame count, frame time and the value rows.
struct MiniBvh {
    joints: Vec<(String, Option<usize>, DVec3)>,
    frames: usize,
    frame_time: f64,
    rows: Vec<Vec<f64>>,
}

fn mini_parse(text: &str) -> MiniBvh {
    let (hier, motion) = text.split_once("MOTION\n").expect("MOTION");
    let mut joints = Vec::new();
    let mut depth = 0i32;
    let mut lines = hier.lines();
    assert_eq!(lines.next(), Some("HIERARCHY"));
    for line in lines {
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.as_slice() {
            ["ROOT", name] | ["JOINT", name] => {
                joints.push((name.to_string(), Some(0), DVec3::ZERO))
            }
            ["End", "Site"] => joints.push(("end".to_string(), None, DVec3::ZERO)),
            ["{"] => depth += 1,
            ["}"] => depth -= 1,
            ["OFFSET", x, y, z] => {
                joints.last_mut().unwrap().2 =
                    DVec3::new(x.parse().unwrap(), y.parse().unwrap(), z.parse().unwrap())
            }
            ["CHANNELS", n, rest @ ..] => {
                let n: usize = n.parse().unwrap();
                assert_eq!(rest.len(), n);
                let want: &[&str] = if n == 6 {
                    &[
                        "Xposition",
                        "Yposition",
                        "Zposition",
                        "Zrotation",
                        "Xrotation",
                        "Yrotation",
                    ]
                } else {
                    &["Zrotation", "Xrotation", "Yrotation"]
                };
                assert_eq!(rest, want);
                joints.last_mut().unwrap().1 = Some(n);
            }
            other => panic!("unexpected hierarchy line {other:?}"),
        }
        assert!(depth >= 0);
    }
    assert_eq!(depth, 0);
    let mut ml = motion.lines();
    let frames: usize = ml
        .next()
        .unwrap()
        .strip_prefix("Frames: ")
        .unwrap()
        .parse()
        .unwrap();
    let frame_time: f64 = ml
        .next()
        .unwrap()
        .strip_prefix("Frame Time: ")
        .unwrap()
        .parse()
        .unwrap();
    let rows = ml
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    MiniBvh {
        joints,
        frames,
        frame_time,
        rows,
    }
}

#[test]
fn written_bvh_has_consistent_structure_and_values() {
    let set = generate(&small());
    for st in set.takes.iter().take(4) {
        let mut buf = Vec::new();
        write_bvh(&st.take, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let b = mini_parse(&text);
        let sk: &Skeleton = &st.take.skeleton;
        assert_eq!(b.joints.len(), sk.joints.len());
        let channels: usize = b.joints.iter().filter_map(|j| j.1).sum();
        assert_eq!(channels, 6 + 3 * 20); // 21 animated joints, root has 6
        assert_eq!(b.frames, st.take.motion.n_frames);
        assert_eq!(b.rows.len(), b.frames);
        assert!(b.rows.iter().all(|r| r.len() == channels));
        assert!((1.0 / b.frame_time - 30.0).abs() < 1e-3);
        for (i, (name, ch, off)) in b.joints.iter().enumerate() {
            let jt = &sk.joints[i];
            assert_eq!(ch.is_none(), jt.is_end_site);
            if ch.is_some() {
                assert_eq!(name, &jt.name);
            }
            assert!((*off - jt.offset).length() < 1e-5);
        }
        // Values decode to the take's transforms (up to 6-decimal rounding).
        let n = sk.joints.len();
        for f in [0, b.frames / 2, b.frames - 1] {
            let row = &b.rows[f];
            let mut k = 0;
            for (i, (_, ch, _)) in b.joints.iter().enumerate() {
                let Some(ch) = ch else { continue };
                if *ch == 6 {
                    let t = DVec3::new(row[k], row[k + 1], row[k + 2]);
                    assert!((t - st.take.motion.translations[f * n + i]).length() < 1e-5);
                    k += 3;
                }
                let q = zxy_degrees_to_quat([row[k], row[k + 1], row[k + 2]]);
                let want = st.take.motion.rotations[f * n + i];
                assert!(
                    1.0 - q.dot(want).abs() < 1e-10,
                    "{} frame {f}",
                    sk.joints[i].name
                );
                k += 3;
            }
            assert_eq!(k, row.len());
        }
        // A clip of the take.
        let seg = &st.segments[1];
        let mut buf = Vec::new();
        buyofu::formats::bvh_write::write_bvh_frames(
            &st.take,
            seg.start_frame..seg.end_frame + 1,
            &mut buf,
        )
        .unwrap();
        let clip = mini_parse(&String::from_utf8(buf).unwrap());
        assert_eq!(clip.frames, seg.end_frame + 1 - seg.start_frame);
        assert_eq!(clip.rows[0], b.rows[seg.start_frame]);
    }
}

#[test]
fn labels_are_reasonably_balanced() {
    let set = generate(&SynthParams::default());
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    for t in set.takes.iter().filter(|t| t.labelled) {
        for s in &t.segments {
            *count.entry(s.name.clone()).or_default() += 1;
        }
    }
    // Default: 4 performers x 6 takes x 5 motions = 120 labelled segments.
    assert_eq!(count.values().sum::<usize>(), 120);
    assert!(count.len() >= 18, "{count:?}");
}
