//! Sensor input on real takes: virtual sensors attached (`synth::sensors`) to
//! Bandai BVH and HDM05 AMC takes in `../shared/data` (skipped with a printed
//! reason when absent), written to the text format, read back, joint centres
//! estimated (eqs 1-4) and standardised; compared with the skeleton.
//!
//! Checks:
//! - joint centres of the 12 limb joints within 5 mm of the skeleton's joints
//!   without noise, within 2 cm with 5 mm / 1 degree noise (mean over frames);
//!   `neck` and `spine` are chains of two or more joints in both skeletons and
//!   are only reported;
//! - features (default params) of the sensor import and of the skeletal import
//!   agree: relative L2 difference `|f_sensor - f_skeleton| / |f_skeleton|` of the
//!   whole-body vector (whole take) below [`FEATURE_REL_TOL`] = 0.30 and below a
//!   third of the difference between two different takes' skeletal features.
//!   Measured (seed 7, 3 cm attachment offsets, no noise): 0.06-0.26 (Bandai
//!   walk 0.06, kick 0.13, dance 0.17, slash 0.26; HDM05 0.09-0.20), against
//!   0.98-1.34 between different takes. Most of it is in the arms (the
//!   clavicle makes the shoulder centre 5-19 mm off; hand axes) and the HDM05
//!   neck (a chain of three joints there: the chest-head centre is 4-11 cm from
//!   the skeleton's lower neck).
//! - hinge-like joints (HDM05 elbows, knees and wrist twist; observability
//!   below 0.05 rad) have an unobservable centre along the hinge axis and are
//!   only reported; shoulders are held to 30 mm clean / 40 mm noisy.
//!
//! Run with `--nocapture` to see the measured table.

mod common;

use buyofu::features::{FeatureParams, Part, feature_vector};
use buyofu::formats::sensors::{SensorMap, parse_sensors, write_sensors};
use buyofu::formats::{ReadOptions, read_amc, read_asf, read_bvh};
use buyofu::skeleton::Take;
use buyofu::standardise::from_sensors::{ExtremityAxes, standardise_sensors};
use buyofu::standardise::joint_centres::{N_JOINTS, SensorJoint};
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::sensors::{SimParams, simulate};
use std::path::Path;
use std::time::Instant;

/// Relative L2 difference allowed between the whole-body feature vectors of the
/// skeletal and the sensor import (noise-free sensors).
const FEATURE_REL_TOL: f64 = 0.30;

fn takes(d: &Path) -> Vec<(String, Take)> {
    let opts = ReadOptions::default();
    let mut out = Vec::new();
    for name in [
        "dataset-1_dance-short_normal_001",
        "dataset-1_slash_normal_002",
        "dataset-1_kick_normal_001",
        "dataset-2_walk_elderly_004",
    ] {
        let set = &name[..9];
        let p = d
            .join("bandai-namco")
            .join(set)
            .join("data")
            .join(format!("{name}.bvh"));
        match read_bvh(&p, &opts) {
            Ok(t) => out.push((name.to_string(), t)),
            Err(e) => eprintln!("skipping {}: {e}", p.display()),
        }
    }
    let asf = read_asf(&d.join("hdm05/asf/HDM_bd.asf"), &opts);
    match asf {
        Ok(asf) => {
            for name in [
                "HDM_bd_rotateArmsBothBackward1Reps_001_120",
                "HDM_bd_kickLFront1Reps_001_120",
                "HDM_bd_jogLeftCircle4StepsRstart_001_120",
            ] {
                let p = d.join("hdm05/amc").join(format!("{name}.amc"));
                match read_amc(&p, &asf, &opts) {
                    Ok(t) => out.push((name.to_string(), t)),
                    Err(e) => eprintln!("skipping {}: {e}", p.display()),
                }
            }
        }
        Err(e) => eprintln!("skipping HDM05: {e}"),
    }
    out
}

struct Measured {
    /// Mean over frames of |estimate - skeleton|, mm, per joint.
    err_mm: [f64; N_JOINTS],
    residual_mm: [f64; N_JOINTS],
    observability: [f64; N_JOINTS],
    std: StandardisedTake,
    secs: f64,
}

fn run(take: &Take, sim: &SimParams, mode: ExtremityAxes) -> Measured {
    let s = simulate(take, None, sim).expect("simulate");
    let text = write_sensors(&s.sensors);
    let t0 = Instant::now();
    let read = parse_sensors(
        text.as_bytes(),
        "sim.tsv",
        &SensorMap::default(),
        &ReadOptions::default(),
    )
    .expect("read back");
    let st = standardise_sensors(&read, &StandardiseParams::default(), mode).expect("standardise");
    let secs = t0.elapsed().as_secs_f64();
    let mut err = [0.0; N_JOINTS];
    let nf = read.n_frames;
    for f in 0..nf {
        for j in SensorJoint::ALL {
            err[j.index()] +=
                (st.centres.position(f, j) - s.truth[f * N_JOINTS + j.index()]).length() * 1000.0
                    / nf as f64;
        }
    }
    Measured {
        err_mm: err,
        residual_mm: st.centres.fits.map(|f| f.residual_mm),
        observability: st.centres.fits.map(|f| f.observability),
        std: st.take,
        secs,
    }
}

fn rel(a: &[f32], b: &[f32]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    num / den.max(1e-12)
}

fn whole(t: &StandardisedTake, part: Part) -> Vec<f32> {
    feature_vector(t, 0, t.n_frames - 1, part, &FeatureParams::default()).expect("features")
}

/// The limb joints: every joint but the neck and spine, which span several
/// skeleton joints and have no single true centre.
const LIMBS: &[SensorJoint] = SensorJoint::ALL.split_at(2).1;

#[test]
fn joint_centres_and_features_match_the_skeleton() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let all = takes(&d);
    if all.is_empty() {
        eprintln!("skipping: none of the chosen takes could be read");
        return;
    }
    let clean = SimParams {
        seed: 7,
        ..Default::default()
    };
    let noisy = SimParams {
        seed: 7,
        noise_mm: 5.0,
        noise_deg: 1.0,
        ..Default::default()
    };
    let mut first_skeletal: Option<Vec<f32>> = None;
    let mut failures = Vec::new();
    eprintln!(
        "joint-centre error, mean over frames, mm (clean / 5 mm + 1 deg noise); residual mm (clean / noisy)"
    );
    eprintln!(
        "{:44} {}",
        "take",
        SensorJoint::ALL
            .map(|j| format!("{:>11}", j.name()))
            .join("")
    );
    for (name, take) in &all {
        let a = run(take, &clean, ExtremityAxes::Calibrated);
        let b = run(take, &noisy, ExtremityAxes::Calibrated);
        let c = run(take, &clean, ExtremityAxes::TowardSensor);
        let cells: Vec<String> = (0..N_JOINTS)
            .map(|i| format!("{:>5.1}/{:<5.1}", a.err_mm[i], b.err_mm[i]))
            .collect();
        eprintln!("{name:44} {}", cells.join(""));
        let cells: Vec<String> = (0..N_JOINTS)
            .map(|i| format!("{:>5.1}/{:<5.1}", a.residual_mm[i], b.residual_mm[i]))
            .collect();
        eprintln!("{:44} {}", "  residual", cells.join(""));
        let cells: Vec<String> = (0..N_JOINTS)
            .map(|i| format!("{:>11.3}", a.observability[i]))
            .collect();
        eprintln!("{:44} {}", "  observability (rad)", cells.join(""));
        // Features.
        let sk = standardise(take, &StandardiseParams::default(), None).expect("skeletal");
        let mut line = String::new();
        for part in Part::ALL {
            let fs = whole(&sk, part);
            line.push_str(&format!(
                " {}: {:.3}/{:.3}/{:.3}",
                part.name(),
                rel(&fs, &whole(&a.std, part)),
                rel(&fs, &whole(&b.std, part)),
                rel(&fs, &whole(&c.std, part))
            ));
        }
        let fs = whole(&sk, Part::Whole);
        let other = first_skeletal.get_or_insert_with(|| fs.clone());
        let between = rel(&fs, other);
        eprintln!(
            "  feature rel. L2 diff (calibrated clean/noisy/toward-sensor clean):{line}; vs first take's skeleton {between:.3}"
        );
        eprintln!(
            "  speed: read + estimate + standardise {} frames in {:.3} s",
            take.motion.n_frames, a.secs
        );
        for &j in LIMBS {
            let i = j.index();
            let shoulder = matches!(j, SensorJoint::RShoulder | SensorJoint::LShoulder);
            // Shoulders: the clavicle moves between the chest and the humerus, so
            // chest - upper arm is not a ball joint (residual 0.4-9 mm shows it).
            let (clean_tol, noisy_tol) = if shoulder { (30.0, 40.0) } else { (5.0, 20.0) };
            if a.observability[i] < 0.05 {
                continue; // hinge or barely moving: the centre is not observable along the axis
            }
            if a.err_mm[i] >= clean_tol {
                failures.push(format!(
                    "{name}: {} clean error {:.2} mm",
                    j.name(),
                    a.err_mm[j.index()]
                ));
            }
            if a.observability[i] >= 0.1 && b.err_mm[i] >= noisy_tol {
                failures.push(format!(
                    "{name}: {} noisy error {:.2} mm",
                    j.name(),
                    b.err_mm[j.index()]
                ));
            }
        }
        let d = rel(&fs, &whole(&a.std, Part::Whole));
        if d >= FEATURE_REL_TOL || (between > 0.0 && d >= between / 3.0) {
            failures.push(format!("{name}: whole-body feature difference {d:.3}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
