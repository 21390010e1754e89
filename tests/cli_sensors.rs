//! CLI: `sensors-sim`, `import --format sensors --json` and `joints`.

mod common;

use common::Cli;

fn buyofu(db: &std::path::Path, args: &[&str]) -> Cli {
    Cli::new().db(db).args(args)
}

/// `import --format sensors --json ARGS`, asserted to succeed.
fn import_sensors(db: &std::path::Path, args: &[&str]) -> serde_json::Value {
    buyofu(db, &["import", "--format", "sensors", "--json"])
        .args(args)
        .json()
}

/// A synthetic set of one performer's `takes` labelled takes, written under `dir/synth`.
fn synth_set(
    dir: &std::path::Path,
    takes: usize,
) -> (buyofu::synth::SynthSet, buyofu::synth::WrittenSet) {
    let set = common::synth_rows::one_performer(takes);
    let written = buyofu::synth::write_set(&set, &dir.join("synth")).unwrap();
    (set, written)
}

#[test]
fn simulate_import_and_print_joints() {
    let dir = tempfile::tempdir().unwrap();
    let (set, written) = synth_set(dir.path(), 1);
    let bvh = written.bvh_files[0].to_str().unwrap().to_string();
    let tsv = dir.path().join("take.tsv");
    let db = dir.path().join("x.db");
    buyofu(
        &db,
        &[
            "sensors-sim",
            "--from",
            &bvh,
            "--out",
            tsv.to_str().unwrap(),
            "--noise-mm",
            "1",
            "--seed",
            "4",
        ],
    )
    .ok();
    let v = import_sensors(&db, &[tsv.to_str().unwrap()]);
    assert_eq!(v["takes_added"], 1);
    let res = v["joint_residuals_mm"].as_object().unwrap();
    assert_eq!(res.len(), 14);
    assert!(res["r_elbow"].as_f64().unwrap() < 10.0, "{res:?}");
    let id = v["take_ids"][0].as_i64().unwrap().to_string();
    let j = buyofu(&db, &["joints", &id, "--json"]).json();
    assert_eq!(j["fps"], 30.0);
    let joints = j["joints"].as_object().unwrap();
    let mut names: Vec<&str> = joints.keys().map(|k| k.as_str()).collect();
    names.sort();
    let mut want = vec![
        "neck",
        "spine",
        "r_shoulder",
        "r_elbow",
        "r_wrist",
        "l_shoulder",
        "l_elbow",
        "l_wrist",
        "r_hip",
        "r_knee",
        "r_ankle",
        "l_hip",
        "l_knee",
        "l_ankle",
    ];
    want.sort();
    assert_eq!(names, want);
    let frames = set.takes[0].take.motion.n_frames;
    assert_eq!(joints["r_knee"].as_array().unwrap().len(), frames);
    // A skeletal take is not a sensor take.
    let v = buyofu(&db, &["import", "--json", &bvh]).json();
    let id = v["take_ids"][0].as_i64().unwrap().to_string();
    let err = buyofu(&db, &["joints", &id]).fails(1);
    assert!(err.contains("not a sensor take"), "{err}");
    // A wrong extension with --format sensors.
    let err = buyofu(&db, &["import", "--format", "sensors", &bvh]).fails(1);
    assert!(err.contains(".tsv or .sensors"), "{err}");
}

/// Issue 16: takes sharing `--performer` are one session calibrated once;
/// `--calibration` takes count for the calibration only; `--per-take` keeps
/// one calibration per take; a joint that never moves is named in a warning.
#[test]
fn session_calibration_per_take_and_still_joint_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (set, written) = synth_set(dir.path(), 3);
    let db = dir.path().join("s.db");
    let mut tsv = Vec::new();
    for (i, bvh) in written.bvh_files.iter().take(3).enumerate() {
        let out_path = dir.path().join(format!("take{i}.tsv"));
        let noise_seed = i.to_string();
        buyofu(
            &db,
            &[
                "sensors-sim",
                "--from",
                bvh.to_str().unwrap(),
                "--out",
                out_path.to_str().unwrap(),
                "--seed",
                "9",
                "--offset-m",
                "0.08",
                "--offset-min-m",
                "0.03",
                "--noise-seed",
                &noise_seed,
            ],
        )
        .ok();
        tsv.push(out_path.to_str().unwrap().to_string());
    }
    let frames = |i: usize| set.takes[i].take.motion.n_frames as u64;
    // A session of two takes.
    let v = import_sensors(&db, &["--performer", "p1", &tsv[0], &tsv[1]]);
    assert_eq!(v["takes_added"], 2);
    assert_eq!(v["calibration"]["takes"], 2);
    assert_eq!(v["calibration"]["frames"], frames(0) + frames(1));
    assert_eq!(v["calibration"]["performer"], "p1");
    assert_eq!(v["sessions"].as_array().unwrap().len(), 1);
    let obs = v["calibration"]["observability"].as_object().unwrap();
    assert_eq!(obs.len(), 14);
    assert!(obs["r_knee"].as_f64().unwrap() >= 0.0);
    assert_eq!(
        v["calibration"]["joint_residuals_mm"]
            .as_object()
            .unwrap()
            .len(),
        14
    );
    // A calibration take is used but not stored.
    let v = import_sensors(
        &db,
        &[
            "--collection",
            "c2",
            "--performer",
            "p1",
            "--calibration",
            &tsv[2],
            &tsv[0],
        ],
    );
    assert_eq!(v["takes_added"], 1);
    assert_eq!(v["calibration"]["takes"], 2);
    assert_eq!(v["calibration"]["frames"], frames(0) + frames(2));
    // Per take: one calibration each.
    let v = import_sensors(
        &db,
        &[
            "--collection",
            "c3",
            "--performer",
            "p1",
            "--per-take",
            &tsv[0],
            &tsv[1],
        ],
    );
    assert_eq!(v["sessions"].as_array().unwrap().len(), 2);
    assert_eq!(v["calibration"]["takes"], 2);
    // A still take: the first frame repeated. Every joint is undetermined.
    let text = std::fs::read_to_string(&tsv[0]).unwrap();
    let mut still = String::new();
    let mut first = Vec::new();
    for line in text.lines() {
        if line.starts_with('#') || line.starts_with("frame") {
            still.push_str(line);
            still.push('\n');
        } else if line.starts_with("0\t") {
            first.push(line.to_string());
        }
    }
    for f in 0..40 {
        for l in &first {
            still.push_str(&format!("{f}{}\n", &l[1..]));
        }
    }
    let still_path = dir.path().join("still.tsv");
    std::fs::write(&still_path, still).unwrap();
    let out = buyofu(&db, &["import", "--format", "sensors", "--json"])
        .args(["--collection", "c4", still_path.to_str().unwrap()])
        .run();
    let stderr = out.stderr_text();
    let v = out.json();
    assert!(
        stderr.contains("warning: r_knee") && stderr.contains("knee bends"),
        "{stderr}"
    );
    let warnings = v["warnings"].as_array().unwrap();
    assert!(warnings.len() >= 10, "{warnings:?}");
    assert!(
        v["calibration"]["undetermined"]
            .as_array()
            .unwrap()
            .iter()
            .any(|j| j == "l_elbow")
    );
}
