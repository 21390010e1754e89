//! CLI: `sensors-sim`, `import --format sensors --json` and `joints`.

use std::process::Command;

fn buyofu(db: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_buyofu"))
        .arg("--db")
        .arg(db)
        .args(args)
        .output()
        .expect("run buyofu")
}

#[test]
fn simulate_import_and_print_joints() {
    let dir = tempfile::tempdir().unwrap();
    let set = buyofu::synth::generate(&buyofu::synth::SynthParams {
        performers: 1,
        takes_per_performer: 1,
        unlabelled_takes_per_performer: 0,
        ..Default::default()
    });
    let written = buyofu::synth::write_set(&set, &dir.path().join("synth")).unwrap();
    let bvh = written.bvh_files[0].to_str().unwrap().to_string();
    let tsv = dir.path().join("take.tsv");
    let db = dir.path().join("x.db");
    let out = buyofu(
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
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = buyofu(
        &db,
        &[
            "import",
            "--format",
            "sensors",
            "--json",
            tsv.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["takes_added"], 1);
    let res = v["joint_residuals_mm"].as_object().unwrap();
    assert_eq!(res.len(), 14);
    assert!(res["r_elbow"].as_f64().unwrap() < 10.0, "{res:?}");
    let id = v["take_ids"][0].as_i64().unwrap().to_string();
    let out = buyofu(&db, &["joints", &id, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
    let out = buyofu(&db, &["import", "--json", &bvh]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let id = v["take_ids"][0].as_i64().unwrap().to_string();
    let out = buyofu(&db, &["joints", &id]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a sensor take"));
    // A wrong extension with --format sensors.
    let out = buyofu(&db, &["import", "--format", "sensors", &bvh]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".tsv or .sensors"));
}
