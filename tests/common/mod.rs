//! Shared helpers of the integration tests: a tiny humanoid BVH writer (so that
//! core tests need no licensed data) and a database fingerprint.
#![allow(dead_code)]

pub mod cli;
pub mod random_model;
pub mod synth_rows;
#[allow(unused_imports)]
pub use cli::{Cli, Run, kill_after};

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// (name, parent index or -1, offset in cm) of a Bandai-named humanoid, arms down,
/// +x = the body's left, facing +z.
pub const HUMANOID: &[(&str, i32, [f64; 3])] = &[
    ("Hips", -1, [0.0, 92.0, 0.0]),
    ("Spine", 0, [0.0, 12.0, 0.0]),
    ("Chest", 1, [0.0, 20.0, 0.0]),
    ("Neck", 2, [0.0, 25.0, 0.0]),
    ("Head", 3, [0.0, 10.0, 0.0]),
    ("Shoulder_L", 2, [5.0, 20.0, 0.0]),
    ("UpperArm_L", 5, [14.0, 0.0, 0.0]),
    ("LowerArm_L", 6, [0.0, -30.0, 0.0]),
    ("Hand_L", 7, [0.0, -27.0, 0.0]),
    ("Shoulder_R", 2, [-5.0, 20.0, 0.0]),
    ("UpperArm_R", 9, [-14.0, 0.0, 0.0]),
    ("LowerArm_R", 10, [0.0, -30.0, 0.0]),
    ("Hand_R", 11, [0.0, -27.0, 0.0]),
    ("UpperLeg_L", 0, [9.5, 0.0, 0.0]),
    ("LowerLeg_L", 13, [0.0, -42.0, 0.0]),
    ("Foot_L", 14, [0.0, -42.0, 0.0]),
    ("Toes_L", 15, [0.0, -5.0, 12.0]),
    ("UpperLeg_R", 0, [-9.5, 0.0, 0.0]),
    ("LowerLeg_R", 17, [0.0, -42.0, 0.0]),
    ("Foot_R", 18, [0.0, -42.0, 0.0]),
    ("Toes_R", 19, [0.0, -5.0, 12.0]),
];

fn children(i: i32) -> Vec<usize> {
    HUMANOID
        .iter()
        .enumerate()
        .filter(|(_, j)| j.1 == i)
        .map(|(k, _)| k)
        .collect()
}

fn write_joint(out: &mut String, j: usize, depth: usize) {
    let ind = "\t".repeat(depth);
    let (name, parent, o) = HUMANOID[j];
    let _ = writeln!(
        out,
        "{ind}{} {name}",
        if parent < 0 { "ROOT" } else { "JOINT" }
    );
    let _ = writeln!(out, "{ind}{{");
    let _ = writeln!(out, "{ind}\tOFFSET {} {} {}", o[0], o[1], o[2]);
    if parent < 0 {
        let _ = writeln!(
            out,
            "{ind}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        );
    } else {
        let _ = writeln!(out, "{ind}\tCHANNELS 3 Zrotation Xrotation Yrotation");
    }
    let ch = children(j as i32);
    if ch.is_empty() {
        let _ = writeln!(
            out,
            "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET 0 -8 0\n{ind}\t}}"
        );
    }
    for c in ch {
        write_joint(out, c, depth + 1);
    }
    let _ = writeln!(out, "{ind}}}");
}

/// A BVH text of `frames` frames at 30 fps; `phase` varies the motion.
pub fn humanoid_bvh(frames: usize, phase: f64) -> String {
    let mut s = String::from("HIERARCHY\n");
    write_joint(&mut s, 0, 0);
    let _ = writeln!(s, "MOTION\nFrames: {frames}\nFrame Time: 0.0333333");
    for f in 0..frames {
        let t = f as f64 / 30.0 + phase;
        let mut vals = vec![0.0f64; 6 + 3 * (HUMANOID.len() - 1)];
        vals[0] = 10.0 * t;
        vals[1] = 92.0;
        vals[2] = 5.0 * t;
        // Swing the left upper arm (Z rotation) and the right knee (X rotation).
        vals[6 + 3 * 5] = 40.0 * (2.0 * t).sin();
        vals[6 + 3 * 17 + 1] = 30.0 * (1.5 * t).sin().abs();
        let line: Vec<String> = vals.iter().map(|v| format!("{v:.4}")).collect();
        let _ = writeln!(s, "{}", line.join(" "));
    }
    s
}

/// Writes `n` small takes into `dir`, returns their paths.
pub fn write_takes(dir: &Path, n: usize, frames: usize) -> Vec<PathBuf> {
    std::fs::create_dir_all(dir).unwrap();
    (0..n)
        .map(|i| {
            let p = dir.join(format!("take_{i:03}.bvh"));
            std::fs::write(&p, humanoid_bvh(frames, i as f64 * 0.37)).unwrap();
            p
        })
        .collect()
}

/// Everything a user could see in a database: table row counts and a digest of
/// every row of the main tables.
pub fn fingerprint(db: &Path) -> String {
    let conn = rusqlite::Connection::open(db).unwrap();
    let mut out = String::new();
    for t in [
        "collections",
        "takes",
        "take_frames",
        "motions",
        "features",
        "meta",
        "models",
        "dict_rows",
        "dict_columns",
    ] {
        let n: i64 = conn
            .query_row(&format!("SELECT COUNT(*) FROM {t}"), [], |r| r.get(0))
            .unwrap_or(-1);
        let _ = write!(out, "{t}={n};");
    }
    let mut stmt = conn
        .prepare("SELECT id, source_path, frames FROM takes ORDER BY id")
        .unwrap();
    let rows: Vec<String> = stmt
        .query_map([], |r| {
            Ok(format!(
                "{}:{}:{}",
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, i64>(2)?
            ))
        })
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    out.push_str(&rows.join(","));
    let dict: Vec<String> = conn
        .prepare("SELECT part, rows FROM dict_rows ORDER BY part")
        .and_then(|mut s| {
            s.query_map([], |r| {
                Ok(format!(
                    "{}:{}",
                    r.get::<_, String>(0)?,
                    r.get::<_, i64>(1)?
                ))
            })?
            .collect()
        })
        .unwrap_or_default();
    out.push(';');
    out.push_str(&dict.join(","));
    out
}

/// [`fingerprint`] and every row of `motions` (names included): what a
/// refused label write must leave as it was.
pub fn fingerprint_with_motions(db: &Path) -> String {
    let conn = rusqlite::Connection::open(db).unwrap();
    let mut stmt = conn
        .prepare("SELECT id, take_id, start_frame, end_frame, part, name, words, source FROM motions ORDER BY id")
        .unwrap();
    let rows: Vec<String> = stmt
        .query_map([], |r| {
            Ok(format!(
                "{}|{}|{}|{}|{}|{:?}|{}|{}",
                r.get::<_, i64>(0)?,
                r.get::<_, i64>(1)?,
                r.get::<_, i64>(2)?,
                r.get::<_, i64>(3)?,
                r.get::<_, String>(4)?,
                r.get::<_, Option<String>>(5)?,
                r.get::<_, String>(6)?,
                r.get::<_, String>(7)?
            ))
        })
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    format!("{}\n{}", fingerprint(db), rows.join("\n"))
}

/// Runs a command with a deadline; `None` (after killing it) when it overran.
pub fn run_with_deadline(
    cmd: &mut std::process::Command,
    secs: u64,
) -> Option<std::process::Output> {
    use std::process::Stdio;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The streams are drained while it runs: output past a pipe's buffer
    // would otherwise block the child until the deadline.
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let t0 = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(std::process::Output {
                status,
                stdout: out.join().unwrap(),
                stderr: err.join().unwrap(),
            });
        }
        if t0.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// `PRAGMA integrity_check` result.
pub fn integrity(db: &Path) -> String {
    let conn = rusqlite::Connection::open(db).unwrap();
    conn.query_row("PRAGMA integrity_check", [], |r| r.get(0))
        .unwrap()
}

/// The buyofu binary as a bare [`std::process::Command`] (see [`Cli`] for
/// the builder with assertions).
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_buyofu"))
}

/// `../shared/data` beside the checkout, or `None` after printing why the
/// calling real-data test skips.
pub fn shared_data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if d.is_dir() {
        Some(d)
    } else if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "{} is absent and CI=true: real-data tests must run",
            d.display()
        );
    } else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but {} is missing: the real-data tests must run in CI",
            d.display()
        );
        eprintln!(
            "skipped: {} is absent (real-data tests need the shared data sets)",
            d.display()
        );
        None
    }
}

/// A trained database at `dir/NAME.db` over `names.len()` small takes of
/// `frames` frames written to `dir/base`, take i labelled `names[i]` as a whole
/// (collection `base`).
pub fn trained_db_named(dir: &Path, file: &str, names: &[&str], frames: usize) -> PathBuf {
    let takes = write_takes(&dir.join("base"), names.len(), frames);
    let labels = dir.join(format!("{file}.tsv"));
    let mut l = String::new();
    for (t, name) in takes.iter().zip(names) {
        let stem = t.file_stem().unwrap().to_str().unwrap();
        let _ = writeln!(l, "{stem}\t0\t{}\twhole\t{name}", frames - 1);
    }
    std::fs::write(&labels, l).unwrap();
    let db = dir.join(format!("{file}.db"));
    Cli::new()
        .db(&db)
        .args(["import", "--collection", "base", "--labels"])
        .arg(&labels)
        .arg(dir.join("base"))
        .ok();
    Cli::new().db(&db).arg("train").ok();
    db
}

/// The take without its End Sites (and their motion columns): leaf hands, feet
/// and head as many exporters write them.
pub fn strip_end_sites(t: &buyofu::skeleton::Take) -> buyofu::skeleton::Take {
    strip_end_sites_except(t, &|_| false)
}

/// [`strip_end_sites`], keeping the End Sites whose parent joint's name passes `keep`.
pub fn strip_end_sites_except(
    t: &buyofu::skeleton::Take,
    keep: &dyn Fn(&str) -> bool,
) -> buyofu::skeleton::Take {
    let joints_in = &t.skeleton.joints;
    let keep: Vec<usize> = (0..joints_in.len())
        .filter(|&j| {
            !joints_in[j].is_end_site
                || joints_in[j]
                    .parent
                    .is_some_and(|p| p < joints_in.len() && keep(&joints_in[p].name))
        })
        .collect();
    let mut new_index = vec![usize::MAX; t.skeleton.joints.len()];
    for (k, &j) in keep.iter().enumerate() {
        new_index[j] = k;
    }
    let joints = keep
        .iter()
        .map(|&j| {
            let mut jt = t.skeleton.joints[j].clone();
            jt.parent = jt.parent.map(|p| new_index[p]);
            jt
        })
        .collect();
    let nj = t.skeleton.joints.len();
    let m = &t.motion;
    let mut rotations = Vec::new();
    let mut translations = Vec::new();
    for f in 0..m.n_frames {
        for &j in &keep {
            rotations.push(m.rotations[f * nj + j]);
            translations.push(m.translations[f * nj + j]);
        }
    }
    buyofu::skeleton::Take {
        skeleton: buyofu::skeleton::Skeleton { joints },
        motion: buyofu::skeleton::Motion {
            n_frames: m.n_frames,
            n_joints: keep.len(),
            rotations,
            translations,
        },
        ..t.clone()
    }
}

/// Every part's feature vector of the whole take (default parameters), joined.
pub fn whole_take_features(st: &buyofu::standardise::StandardisedTake) -> Vec<f64> {
    use buyofu::features::{FeatureParams, Part, PartFrames};
    let params = FeatureParams::default();
    let mut out = Vec::new();
    for p in Part::ALL {
        let pf = PartFrames::new(st, p, &params);
        let mut v = vec![0.0; pf.dim()];
        pf.vector_into(0, st.n_frames - 1, &mut v).unwrap();
        out.extend(v.iter().map(|&x| x as f64));
    }
    out
}

/// The sensor tests' measure: relative L2 difference of the whole-body feature
/// vector of the whole take (default parameters) between `skel` imported as a
/// skeleton and `sensor`, its sensor import.
pub fn sensor_feature_difference(
    skel: &buyofu::skeleton::Take,
    sensor: &buyofu::standardise::StandardisedTake,
) -> f64 {
    use buyofu::features::{FeatureParams, Part, feature_vector};
    use buyofu::standardise::{StandardiseParams, standardise};
    let sk = standardise(skel, &StandardiseParams::default(), None).expect("skeletal");
    let p = FeatureParams::default();
    let a = feature_vector(&sk, 0, sk.n_frames - 1, Part::Whole, &p).expect("features");
    let b = feature_vector(sensor, 0, sensor.n_frames - 1, Part::Whole, &p).expect("features");
    relative_l2_f32(&a, &b)
}

/// `|a - b| / |a|` (L2).
pub fn relative_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = a.iter().map(|x| x * x).sum();
    (num / den.max(1e-300)).sqrt()
}

/// [`relative_l2`] of two f32 vectors (feature vectors), in f64.
pub fn relative_l2_f32(a: &[f32], b: &[f32]) -> f64 {
    let wide = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<_>>();
    relative_l2(&wide(a), &wide(b))
}

/// The Bandai BVH files of `datasets` (`dataset-1`, `dataset-2`) under the
/// shared data folder `d`, sorted.
pub fn bandai_bvh_files(d: &Path, datasets: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for ds in datasets {
        let dir = d.join("bandai-namco").join(ds).join("data");
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "bvh") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A synthetic library (`synth::generate` with `seed`, default sizes) written
/// under `dir/data` and imported into `dir/s.db` as collection `synth`.
pub fn synth_db(dir: &Path, seed: u64) -> (PathBuf, buyofu::synth::SynthSet) {
    use buyofu::ingest::{ImportOptions, datasets::Dataset};
    let set = buyofu::synth::generate(&buyofu::synth::SynthParams {
        seed,
        ..Default::default()
    });
    buyofu::synth::write_set(&set, &dir.join("data")).unwrap();
    let db = dir.join("s.db");
    let mut store = buyofu::store::Store::open(&db).unwrap();
    let opts = ImportOptions {
        collection: "synth".into(),
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    buyofu::ingest::import(&mut store, &[dir.join("data")], &opts, &|| {}).unwrap();
    (db, set)
}

/// The sensor placement of the session tests (`seed` 16, offsets 3-8 cm, as
/// on the skin beside the bone), with take `noise_seed`'s own noise, 5 mm / 1
/// degree when `noisy`.
pub fn session_sim(noisy: bool, noise_seed: u64) -> buyofu::synth::sensors::SimParams {
    buyofu::synth::sensors::SimParams {
        seed: 16,
        offset_m: 0.08,
        offset_min_m: 0.03,
        noise_seed: Some(noise_seed),
        noise_mm: if noisy { 5.0 } else { 0.0 },
        noise_deg: if noisy { 1.0 } else { 0.0 },
        ..Default::default()
    }
}

/// A simulated sensor take written to the text format and read back, as an
/// import would see it.
pub fn sensors_through_text(
    s: &buyofu::synth::sensors::Simulated,
) -> buyofu::formats::sensors::SensorTake {
    buyofu::formats::sensors::parse_sensors(
        buyofu::formats::sensors::write_sensors(&s.sensors).as_bytes(),
        "sim.tsv",
        &buyofu::formats::sensors::SensorMap::default(),
        &buyofu::formats::ReadOptions::default(),
    )
    .expect("read back")
}
