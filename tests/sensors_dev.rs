//! Development takes of the sensor path's noise handling: takes that no
//! other sensor test uses, chosen by a rule fixed before any measurement (Bandai
//! contents and styles the other tests do not use, two HDM05 performers they do not
//! use, one long CMU take). The sensor path's parameters are chosen here, never on
//! the test takes (`sensors_real_data.rs`, `sensors_pose_unseen.rs`,
//! `sensors_session.rs`).
//!
//! Each take imported alone (per-take offsets, hanging-forearm hand axes), virtual
//! sensors seed 11 (3 cm ball), whole-body feature difference against its BVH/AMC
//! import: clean, with 5 mm / 1 degree noise, and noisy with the clean twin's offsets
//! (what is left when the offsets are right: the smoothing and the clock).
//!
//! Check: the noisy mean stays at most [`NOISY_MEAN_TOL`]. Measured: the
//! noise-adaptive smoothing 0.197 (clean 0.159; with the clean offsets 0.171);
//! one fixed Gaussian 0.207 (0.184), no smoothing 0.264 (0.243).
//! `--nocapture` prints the table.

mod common;

use buyofu::formats::{ReadOptions, read_amc, read_asf, read_bvh};
use buyofu::skeleton::Take;
use buyofu::standardise::StandardiseParams;
use buyofu::standardise::calibration::{CalibrationParams, calibrate};
use buyofu::standardise::from_sensors::{ExtremityAxes, extremity_axes, standardise_with_centres};
use buyofu::standardise::joint_centres::centres_from_fits;
use buyofu::synth::sensors::{SimParams, simulate};
use std::path::Path;

const BANDAI: [&str; 15] = [
    "dataset-1_call_normal_001",
    "dataset-1_punch_normal_001",
    "dataset-1_respond_normal_001",
    "dataset-1_guide_normal_001",
    "dataset-1_bye_sad_001",
    "dataset-1_byebye_tired_001",
    "dataset-1_dash_normal_001",
    "dataset-1_walk-right_old_001",
    "dataset-1_bow_proud_001",
    "dataset-2_wave-both-hands_feminine_002",
    "dataset-2_wave-left-hand_youthful_001",
    "dataset-2_wave-right-hand_exhausted_002",
    "dataset-2_raise-up-right-hand_masculine_001",
    "dataset-2_walk-turn-right_normal_001",
    "dataset-2_raise-up-both-hands_elderly_004",
];

const HDM: [(&str, &str); 4] = [
    ("HDM_mm", "HDM_mm_squat1Reps_037_120"),
    ("HDM_mm", "HDM_mm_grabHighR_017_120"),
    ("HDM_tr", "HDM_tr_throwBasketball_012_120"),
    ("HDM_tr", "HDM_tr_sneak2StepsLStart_014_120"),
];

fn takes(d: &Path) -> Vec<(String, Take)> {
    let opts = ReadOptions::default();
    let mut out = Vec::new();
    for name in BANDAI {
        let p = d
            .join("bandai-namco")
            .join(&name[..9])
            .join("data")
            .join(format!("{name}.bvh"));
        match read_bvh(&p, &opts) {
            Ok(t) => out.push((name.to_string(), t)),
            Err(e) => panic!("{}: {e}", p.display()),
        }
    }
    for (who, name) in HDM {
        let asf = read_asf(&d.join(format!("hdm05/asf/{who}.asf")), &opts).expect("asf");
        let p = d.join("hdm05/amc").join(format!("{name}.amc"));
        match read_amc(&p, &asf, &opts) {
            Ok(t) => out.push((name.to_string(), t)),
            Err(e) => panic!("{}: {e}", p.display()),
        }
    }
    let asf = read_asf(&d.join("cmu-mocap6/asf/stand-in-vicon.asf"), &opts).expect("asf");
    let p = d.join("cmu-mocap6/amc/13_29.amc");
    match read_amc(&p, &asf, &opts) {
        Ok(t) => out.push(("cmu 13_29".into(), t)),
        Err(e) => panic!("{}: {e}", p.display()),
    }
    out
}

/// Whole-body feature difference of the sensor import against the BVH import;
/// offsets fitted on `fit` (the take itself, or its clean twin).
fn difference(take: &Take, sim: &SimParams, fit: &SimParams) -> f64 {
    let read = common::sensors_through_text(&simulate(take, None, sim).expect("simulate"));
    let twin;
    let fit_read = if fit == sim {
        &read
    } else {
        twin = common::sensors_through_text(&simulate(take, None, fit).expect("simulate"));
        &twin
    };
    let cal = calibrate(&[fit_read], &CalibrationParams::default()).expect("calibrate");
    let c = centres_from_fits(&read, &cal.fits).expect("centres");
    let axes = extremity_axes(&read, &c, ExtremityAxes::Calibrated);
    let st = standardise_with_centres(&read, c, &axes, &StandardiseParams::default())
        .expect("standardise");
    common::sensor_feature_difference(take, &st.take)
}

/// Largest mean noisy difference over the development takes.
const NOISY_MEAN_TOL: f64 = 0.203;

#[test]
fn noise_adaptive_smoothing_holds_the_development_takes() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let clean = SimParams {
        seed: 11,
        ..Default::default()
    };
    let noisy = SimParams {
        noise_mm: 5.0,
        noise_deg: 1.0,
        ..clean.clone()
    };
    eprintln!(
        "{:46} {:>7} {:>7} {:>7}",
        "take (frames)", "clean", "noisy", "n|c-off"
    );
    let mut sums = [0.0; 3];
    let mut worst = [0.0f64; 3];
    let all = takes(&d);
    assert_eq!(
        all.len(),
        BANDAI.len() + HDM.len() + 1,
        "every development take reads"
    );
    for (name, take) in &all {
        let row = [
            difference(take, &clean, &clean),
            difference(take, &noisy, &noisy),
            difference(take, &noisy, &clean),
        ];
        for i in 0..3 {
            sums[i] += row[i];
            worst[i] = worst[i].max(row[i]);
        }
        eprintln!(
            "{:46} {:>7.3} {:>7.3} {:>7.3}",
            format!("{name} ({})", take.motion.n_frames),
            row[0],
            row[1],
            row[2]
        );
    }
    let n = all.len() as f64;
    eprintln!(
        "{:46} {:>7.3} {:>7.3} {:>7.3}",
        "mean",
        sums[0] / n,
        sums[1] / n,
        sums[2] / n
    );
    eprintln!(
        "{:46} {:>7.3} {:>7.3} {:>7.3}",
        "worst", worst[0], worst[1], worst[2]
    );
    assert!(
        sums[1] / n <= NOISY_MEAN_TOL,
        "noisy mean {:.3} above {NOISY_MEAN_TOL}",
        sums[1] / n
    );
}
