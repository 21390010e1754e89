//! glTF/GLB import: the synthetic performers' takes written by
//! `synth::gltf_write` with every sampler and container come back with the
//! joint positions of the BVH take (1e-4 m), through the mapper and
//! standardisation unchanged, and into the database with `show --json`'s
//! format, take name, units and up axis; broken files are refused naming the
//! file and nothing is stored.

mod common;

use buyofu::formats::gltf::Interp;
use buyofu::formats::{ReadOptions, parse_gltf, read_gltf};
use buyofu::skeleton::Take;
use buyofu::skeleton::fk::forward_kinematics;
use buyofu::standardise::{StandardiseParams, standardise};
use buyofu::synth::gltf_write::{Container, GltfWriteOptions, WrittenGltf, write_gltf};
use buyofu::synth::{SynthParams, generate};
use common::*;
use std::path::Path;

/// Two performers (arms-down and T-pose rest), one take each, 30 fps, cm.
fn bvh_takes() -> Vec<(String, Take)> {
    let set = generate(&SynthParams {
        performers: 2,
        takes_per_performer: 1,
        motions_per_take: 2,
        unlabelled_takes_per_performer: 0,
        ..Default::default()
    });
    set.takes.into_iter().map(|t| (t.name, t.take)).collect()
}

const CM: f64 = 0.01;

/// Largest distance between the same-named joints of two takes over every
/// frame, metres; every joint of `a` must be in `b`.
fn max_joint_gap(a: &Take, a_mpu: f64, b: &Take) -> f64 {
    assert_eq!(a.motion.n_frames, b.motion.n_frames, "frame counts");
    let (pa, pb) = (
        forward_kinematics(&a.skeleton, &a.motion, a_mpu),
        forward_kinematics(&b.skeleton, &b.motion, 1.0),
    );
    let mut worst: f64 = 0.0;
    for (j, joint) in a.skeleton.joints.iter().enumerate() {
        let k = b
            .skeleton
            .find(&joint.name)
            .unwrap_or_else(|| panic!("joint {} missing from the glTF take", joint.name));
        for f in 0..a.motion.n_frames {
            worst = worst.max((pa.position(f, j) - pb.position(f, k)).length());
        }
    }
    worst
}

fn write_to(dir: &Path, stem: &str, w: &WrittenGltf, container: Container) -> std::path::PathBuf {
    let ext = if container == Container::Glb {
        "glb"
    } else {
        "gltf"
    };
    let path = dir.join(format!("{stem}.{ext}"));
    std::fs::write(&path, &w.file).unwrap();
    if let Some(bin) = &w.bin {
        std::fs::write(dir.join(WrittenGltf::BIN_NAME), bin).unwrap();
    }
    path
}

#[test]
fn every_sampler_and_container_gives_the_bvh_joint_positions() {
    let takes = bvh_takes();
    let dir = tempfile::tempdir().unwrap();
    let mut measured = Vec::new();
    for (name, bvh) in &takes {
        for interp in [Interp::Linear, Interp::Step, Interp::CubicSpline] {
            for container in [Container::DataUri, Container::External, Container::Glb] {
                for exporter_rig in [false, true] {
                    let opts = GltfWriteOptions {
                        interp,
                        container,
                        exporter_rig,
                        seed: 7,
                    };
                    let w = write_gltf(&[(name.as_str(), bvh)], CM, &opts);
                    let path = write_to(dir.path(), name, &w, container);
                    let got = read_gltf(&path, &ReadOptions::default()).unwrap();
                    assert_eq!(got.len(), 1);
                    assert_eq!(got[0].name, *name);
                    let g = &got[0].take;
                    assert_eq!(g.fps, bvh.fps, "{opts:?}");
                    let gap = max_joint_gap(bvh, CM, g);
                    assert!(gap < 1e-4, "{name} {opts:?}: joints {gap} m apart");
                    // The same standard body, unit and up axis.
                    let sb = standardise(bvh, &StandardiseParams::default(), None).unwrap();
                    let sg = standardise(g, &StandardiseParams::default(), None).unwrap();
                    assert_eq!(sg.units, "m");
                    assert_eq!(sg.up_axis, "+y");
                    assert_eq!(sb.up_axis, sg.up_axis);
                    let pts = sb
                        .points
                        .iter()
                        .zip(&sg.points)
                        .map(|(a, b)| {
                            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                                .sqrt()
                        })
                        .fold(0.0f32, f32::max);
                    assert!(pts < 1e-4, "{name} {opts:?}: standard points {pts} m apart");
                    measured.push(gap.max(pts as f64));
                }
            }
        }
    }
    let worst = measured.iter().cloned().fold(0.0, f64::max);
    println!(
        "{} glTF files, worst joint or body-point gap {worst:.2e} m",
        measured.len()
    );
}

#[test]
fn several_animations_are_several_takes_named_by_them() {
    let takes = bvh_takes();
    let (_, a) = &takes[0];
    // A second animation on the same skeleton: the first take played backwards.
    let mut back = a.clone();
    let n = a.skeleton.joints.len();
    for f in 0..a.motion.n_frames {
        let g = a.motion.n_frames - 1 - f;
        back.motion.rotations[f * n..(f + 1) * n]
            .copy_from_slice(&a.motion.rotations[g * n..(g + 1) * n]);
        back.motion.translations[f * n..(f + 1) * n]
            .copy_from_slice(&a.motion.translations[g * n..(g + 1) * n]);
    }
    let opts = GltfWriteOptions {
        interp: Interp::Linear,
        container: Container::Glb,
        exporter_rig: true,
        seed: 3,
    };
    let w = write_gltf(
        &[("Forward", a), ("Backward", &back), ("Forward", a)],
        CM,
        &opts,
    );
    let got = parse_gltf(&w.file, "two.glb", None, &ReadOptions::default()).unwrap();
    let names: Vec<&str> = got.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["Forward", "Backward", "Forward (2)"]);
    assert!(max_joint_gap(&back, CM, &got[1].take) < 1e-4);

    // Into a database: one take each, named `file#animation`, format gltf.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.glb");
    std::fs::write(&path, &w.file).unwrap();
    let db = dir.path().join("t.db");
    let v = Cli::new()
        .db(&db)
        .args(["import", "--json", path.to_str().unwrap()])
        .json();
    assert_eq!(v["takes_added"], 3, "{v}");
    let show = Cli::new().db(&db).args(["show", "2", "--json"]).json();
    let take = &show["take"];
    assert_eq!(take["format"], "gltf", "{show}");
    assert_eq!(take["stem"], "two#Backward", "{show}");
    assert_eq!(take["source_path"], format!("{}#Backward", path.display()));
    assert_eq!(take["units"], "m");
    assert_eq!(take["up_axis"], "+y");
    // Export re-reads the animation from the source file.
    let out = dir.path().join("back.bvh");
    Cli::new()
        .db(&db)
        .args(["export", "2", out.to_str().unwrap()])
        .ok();
    assert!(std::fs::metadata(&out).unwrap().len() > 0);
}

/// A small valid file to break: one take, data URI.
fn good_gltf() -> Vec<u8> {
    let takes = bvh_takes();
    let opts = GltfWriteOptions {
        interp: Interp::Linear,
        container: Container::DataUri,
        exporter_rig: false,
        seed: 1,
    };
    write_gltf(&[("t", &takes[0].1)], CM, &opts).file
}

fn edited(f: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut v: serde_json::Value = serde_json::from_slice(&good_gltf()).unwrap();
    f(&mut v);
    serde_json::to_vec(&v).unwrap()
}

#[test]
fn broken_files_are_refused_naming_the_file_and_nothing_is_stored() {
    let takes = bvh_takes();
    let glb = write_gltf(
        &[("t", &takes[0].1)],
        CM,
        &GltfWriteOptions {
            interp: Interp::Step,
            container: Container::Glb,
            exporter_rig: false,
            seed: 1,
        },
    )
    .file;
    let mut truncated_chunk = glb.clone();
    truncated_chunk.truncate(glb.len() - 100);
    let total = truncated_chunk.len() as u32;
    truncated_chunk[8..12].copy_from_slice(&total.to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.glb", glb[..glb.len() / 2].to_vec(), "cut short"),
        ("chunk.glb", truncated_chunk, "truncated chunk"),
        (
            "missing.gltf",
            edited(|v| v["buffers"][0]["uri"] = "nowhere.bin".into()),
            "missing buffer",
        ),
        (
            "short.gltf",
            edited(|v| v["buffers"][0]["byteLength"] = 10_000_000.into()),
            "byteLength",
        ),
        (
            "cycle.gltf",
            edited(|v| v["nodes"][3]["children"] = serde_json::json!([0])),
            "cycle",
        ),
        (
            "twoparents.gltf",
            edited(|v| v["nodes"][5]["children"] = serde_json::json!([1])),
            "child of both",
        ),
        (
            "noanim.gltf",
            edited(|v| v["animations"] = serde_json::json!([])),
            "animation",
        ),
        ("notjson.gltf", b"{\"asset\": ".to_vec(), "JSON"),
        (
            "huge.gltf",
            edited(|v| v["accessors"][0]["count"] = 1_000_000_000u64.into()),
            "elements",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    // A database holding one good take, which a refused import must keep as it is.
    let good = dir.path().join("good.gltf");
    std::fs::write(&good, good_gltf()).unwrap();
    let db = dir.path().join("t.db");
    Cli::new()
        .db(&db)
        .args(["import", good.to_str().unwrap()])
        .ok();
    let before = std::fs::read(&db).unwrap();
    for (name, bytes, what) in cases {
        let bad = dir.path().join("bad").join(name);
        std::fs::create_dir_all(bad.parent().unwrap()).unwrap();
        std::fs::write(&bad, &bytes).unwrap();
        let e = read_gltf(&bad, &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&bad.display().to_string()), "{name}: {e}");
        assert!(e.contains(what), "{name}: expected `{what}` in: {e}");
        let out = Cli::new()
            .db(&db)
            .args(["import", bad.to_str().unwrap()])
            .fails(1);
        assert!(out.contains(name), "{name}: {out}");
        std::fs::remove_file(&bad).unwrap();
        assert_eq!(
            std::fs::read(&db).unwrap(),
            before,
            "{name} changed the database"
        );
    }
}

#[test]
fn a_deep_node_chain_is_refused_not_a_stack_overflow() {
    let n = 100_000;
    let nodes: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            if i + 1 < n {
                serde_json::json!({"children": [i + 1]})
            } else {
                serde_json::json!({})
            }
        })
        .collect();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "nodes": nodes,
        "skins": [{"joints": [n - 1]}],
    });
    let bytes = serde_json::to_vec(&doc).unwrap();
    let e = parse_gltf(&bytes, "deep.gltf", None, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("deep.gltf: "), "{e}");
    assert!(e.contains("max_node_depth"), "{e}");
}

/// Seeded byte mutations of a GLB and of a `.gltf`: every one is read or
/// refused, none panics (the test harness would report the panic).
#[test]
fn mutated_files_never_panic() {
    let takes = bvh_takes();
    let mut refused = 0;
    let mut read = 0;
    for container in [Container::Glb, Container::DataUri] {
        let w = write_gltf(
            &[("t", &takes[0].1)],
            CM,
            &GltfWriteOptions {
                interp: Interp::CubicSpline,
                container,
                exporter_rig: true,
                seed: 2,
            },
        );
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..300 {
            let mut bytes = w.file.clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() % bytes.len() as u64) as usize;
                match next() % 3 {
                    0 => bytes[at] = next() as u8,
                    1 => bytes.truncate(at),
                    _ => bytes[at] = b"0123456789-e.[]{}\","[(next() % 19) as usize],
                }
                if bytes.is_empty() {
                    break;
                }
            }
            match parse_gltf(&bytes, "m.glb", None, &ReadOptions::default()) {
                Ok(_) => read += 1,
                Err(e) => {
                    assert!(e.to_string().starts_with("m.glb: "), "{e}");
                    refused += 1;
                }
            }
        }
    }
    println!("mutations: {read} read, {refused} refused");
    assert!(refused > 0);
}

/// Every generated exporter family (names, hierarchy quirks, units, up axes)
/// written as GLB maps to the same standard body as its BVH, with the same up
/// axis; under a scaled `Armature` with random bone axes it keeps the BVH's
/// joint positions.
#[test]
fn every_exporter_family_maps_as_its_bvh_does() {
    use buyofu::synth::families::{families, family_take};
    let mut worst: f32 = 0.0;
    let all = families();
    for f in &all {
        let bvh = family_take(f, 40, 0.3);
        for exporter_rig in [false, true] {
            let w = write_gltf(
                &[(f.name, &bvh)],
                f.metres_per_unit,
                &GltfWriteOptions {
                    interp: Interp::Linear,
                    container: Container::Glb,
                    exporter_rig,
                    seed: 11,
                },
            );
            let got = parse_gltf(&w.file, "family.glb", None, &ReadOptions::default()).unwrap();
            let g = &got[0].take;
            let gap = max_joint_gap(&bvh, f.metres_per_unit, g);
            assert!(gap < 1e-4, "{} (rig {exporter_rig}): {gap}", f.name);
            if exporter_rig {
                continue;
            }
            let sb = standardise(&bvh, &StandardiseParams::default(), None).unwrap();
            let sg = standardise(g, &StandardiseParams::default(), None)
                .unwrap_or_else(|e| panic!("{}: {e}", f.name));
            assert_eq!(sg.up_axis, f.up.name(), "{}", f.name);
            assert_eq!(sb.body_map, sg.body_map, "{}", f.name);
            for (a, b) in sb.points.iter().zip(&sg.points) {
                for k in 0..3 {
                    worst = worst.max((a[k] - b[k]).abs());
                }
            }
        }
    }
    println!(
        "{} families, worst body-point coordinate gap {worst:.2e} m",
        all.len()
    );
    assert!(worst < 1e-4, "{worst}");
}
