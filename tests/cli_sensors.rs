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
        simulate_to(
            &db,
            bvh.to_str().unwrap(),
            &out_path,
            &["--noise-seed", &noise_seed],
        );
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

/// `sensors-sim` with the session's seed, `extra` flags added.
fn simulate_to(db: &std::path::Path, bvh: &str, out: &std::path::Path, extra: &[&str]) {
    buyofu(
        db,
        &[
            "sensors-sim",
            "--from",
            bvh,
            "--out",
            out.to_str().unwrap(),
            "--seed",
            "9",
            "--offset-m",
            "0.08",
            "--offset-min-m",
            "0.03",
        ],
    )
    .args(extra)
    .ok();
}

/// Issue 16: a reference-pose take (`sensors-sim --pose`, `import --pose`)
/// gives the hand axes, is not stored, and is reported; a pose that moves is
/// named in a warning; a missing pose file or a bad length is an error that
/// names it and stores nothing.
#[test]
fn reference_pose_gives_the_hand_axes() {
    let dir = tempfile::tempdir().unwrap();
    let (_set, written) = synth_set(dir.path(), 2);
    let db = dir.path().join("p.db");
    let bvh: Vec<String> = written
        .bvh_files
        .iter()
        .take(2)
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    let takes: Vec<std::path::PathBuf> = (0..2)
        .map(|i| dir.path().join(format!("take{i}.tsv")))
        .collect();
    for (b, t) in bvh.iter().zip(&takes) {
        simulate_to(&db, b, t, &[]);
    }
    let pose = dir.path().join("pose.tsv");
    simulate_to(&db, &bvh[0], &pose, &["--pose", "--pose-seconds", "1.5"]);
    let t0 = takes[0].to_str().unwrap();
    let t1 = takes[1].to_str().unwrap();
    let v = import_sensors(
        &db,
        &[
            "--performer",
            "p1",
            "--pose",
            pose.to_str().unwrap(),
            t0,
            t1,
        ],
    );
    assert_eq!(v["takes_added"], 2, "the pose is not stored: {v}");
    let c = &v["calibration"];
    assert_eq!(c["hand_axes"], "pose", "{c}");
    assert_eq!(c["pose_frames"], 45, "1.5 s at 30 fps: {c}");
    assert!(c["pose_spread_deg"].as_f64().unwrap() < 1.0, "{c}");
    assert_eq!(c["takes"], 2, "the pose does not join the offsets' fit");
    // Without a pose the hand axes come from the takes.
    let v = import_sensors(&db, &["--collection", "c2", "--performer", "p1", t0]);
    assert_eq!(v["calibration"]["hand_axes"], "hanging forearms");
    assert!(v["calibration"]["pose_spread_deg"].is_null());
    // Per take, every take uses the pose too.
    let v = import_sensors(
        &db,
        &[
            "--collection",
            "c3",
            "--per-take",
            "--pose",
            pose.to_str().unwrap(),
            t0,
            t1,
        ],
    );
    for s in v["sessions"].as_array().unwrap() {
        assert_eq!(s["hand_axes"], "pose", "{s}");
    }
    // A pose whose wrists move (the hand sensors tilted back and forth by
    // up to 40 degrees): used, and warned about.
    let moving = dir.path().join("moving.tsv");
    let text = std::fs::read_to_string(&pose).unwrap();
    let mut bent = String::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('\t').collect();
        if cells.len() == 8 && matches!(cells[1], "r_hand" | "l_hand") {
            let f: f64 = cells[0].parse().unwrap();
            let elevation: f64 = cells[6].parse().unwrap();
            let mut c: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
            c[6] = format!("{:.4}", elevation + 40.0 * (f / 4.0).sin());
            bent.push_str(&c.join("\t"));
        } else {
            bent.push_str(line);
        }
        bent.push('\n');
    }
    std::fs::write(&moving, bent).unwrap();
    let out = buyofu(&db, &["import", "--format", "sensors", "--json"])
        .args(["--collection", "c4", "--performer", "p1", "--pose"])
        .args([moving.to_str().unwrap(), t1])
        .run();
    let v = out.json();
    let spread = v["calibration"]["pose_spread_deg"].as_f64().unwrap();
    assert!(spread > 10.0, "{spread}");
    let warned = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("not held still"));
    assert!(warned, "{v}");
    // Bad input: a missing pose file, a bad --pose-seconds.
    let before = buyofu(&db, &["list", "--json"]).json();
    let err = buyofu(&db, &["import", "--format", "sensors"])
        .args(["--collection", "c5", "--pose", "nowhere.tsv", t0])
        .fails(1);
    assert!(err.contains("nowhere.tsv"), "{err}");
    assert_eq!(buyofu(&db, &["list", "--json"]).json(), before);
    let err = buyofu(&db, &["sensors-sim", "--from", &bvh[0], "--pose"])
        .args(["--out", pose.to_str().unwrap(), "--pose-seconds", "0"])
        .fails(1);
    assert!(err.contains("--pose-seconds"), "{err}");
}

/// Regression: `joints` on a session take must print the centres its import
/// used, so it reads the offsets the import stored (`"offsets":"import"`)
/// instead of re-estimating them from the take's own frames.
#[test]
fn joints_prints_the_centres_of_the_session_calibration() {
    use buyofu::formats::ReadOptions;
    use buyofu::formats::sensors::{SensorMap, read_sensors};
    use buyofu::standardise::calibration::{CalibrationParams, calibrate};
    use buyofu::standardise::joint_centres::{
        SensorJoint, centres_from_fits, estimate_joint_centres,
    };
    let dir = tempfile::tempdir().unwrap();
    let (_set, written) = synth_set(dir.path(), 2);
    let db = dir.path().join("j.db");
    let takes: Vec<std::path::PathBuf> = (0..2)
        .map(|i| dir.path().join(format!("take{i}.tsv")))
        .collect();
    for (b, t) in written.bvh_files.iter().zip(&takes) {
        simulate_to(&db, b.to_str().unwrap(), t, &["--noise-mm", "3"]);
    }
    let t0 = takes[0].to_str().unwrap();
    let t1 = takes[1].to_str().unwrap();
    let v = import_sensors(&db, &["--performer", "p1", t0, t1]);
    let id = v["take_ids"][0].as_i64().unwrap().to_string();
    let j = buyofu(&db, &["joints", &id, "--json"]).json();
    assert_eq!(j["offsets"], "import");
    let read = |p: &str| {
        read_sensors(
            std::path::Path::new(p),
            &SensorMap::default(),
            &ReadOptions::default(),
        )
        .unwrap()
    };
    let (a, b) = (read(t0), read(t1));
    let session = calibrate(&[&a, &b], &CalibrationParams::default()).unwrap();
    let want = centres_from_fits(&a, &session.fits).unwrap();
    let alone = estimate_joint_centres(&a).unwrap();
    let (mut to_session, mut to_alone) = (0.0f64, 0.0f64);
    for jt in SensorJoint::ALL {
        let got = j["joints"][jt.name()].as_array().unwrap();
        for (f, p) in got.iter().enumerate() {
            let p: Vec<f64> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let p = glam::DVec3::new(p[0], p[1], p[2]);
            to_session = to_session.max((p - want.position(f, jt)).length());
            to_alone = to_alone.max((p - alone.position(f, jt)).length());
        }
    }
    assert!(
        to_session < 1e-5,
        "{to_session} m from the session's centres"
    );
    assert!(
        to_alone > 1e-4,
        "the take alone gives other centres: {to_alone} m"
    );
}

/// Import JSON reports each take's measured position noise (what the points
/// were smoothed for): about the simulated 5 mm on a noisy take; a clean take
/// of the synthetic karate performer measures 1.8 mm, its waist, chest and
/// head's own acceleration (the estimate's floor on a busy take).
#[test]
fn import_reports_each_takes_measured_noise() {
    let dir = tempfile::tempdir().unwrap();
    let (_, written) = synth_set(dir.path(), 1);
    let bvh = written.bvh_files[0].to_str().unwrap().to_string();
    let db = dir.path().join("x.db");
    let clean = dir.path().join("clean.tsv");
    let noisy = dir.path().join("noisy.tsv");
    simulate_to(&db, &bvh, &clean, &[]);
    simulate_to(&db, &bvh, &noisy, &["--noise-mm", "5", "--noise-seed", "3"]);
    let v = import_sensors(
        &db,
        &[
            "--per-take",
            clean.to_str().unwrap(),
            noisy.to_str().unwrap(),
        ],
    );
    let noise: Vec<f64> = v["take_noise_mm"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(noise.len(), 2, "{v}");
    eprintln!("measured noise, mm: {noise:?}");
    assert!(noise[0] < 2.5, "{noise:?}");
    assert!((4.0..7.0).contains(&noise[1]), "{noise:?}");
    assert!(noise[1] - noise[0] > 3.0, "{noise:?}");
}
