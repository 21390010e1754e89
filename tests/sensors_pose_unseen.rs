//! The reference pose on Bandai takes that no other sensor test uses and that
//! nothing was chosen on: twelve takes of both datasets, each imported
//! alone (the paper's per-take offsets, virtual sensors as in
//! `sensors_real_data.rs`: seed 7, attachment offsets in a 3 cm ball), with the
//! hand axes from the take's hanging forearms and from a reference pose (the
//! take's first frame with straight wrists, `synth::pose`, 2 s, own noise).
//!
//! Check: with the pose, every take's whole-body features are within 0.15 of
//! its BVH import without noise (measured 0.041-0.136; without the pose
//! 0.064-0.307). The noisy figures (5 mm / 1 degree) are printed only: alone,
//! a take's offsets take the noise (up to 0.38 with the pose on
//! wave-both-hands); a session calibration is what holds them
//! (`sensors_session.rs`).
//!
//! `../shared/data` absent: skipped with a printed reason (fails with `CI=true`).

mod common;

use buyofu::formats::{ReadOptions, read_bvh};
use buyofu::skeleton::Take;
use buyofu::standardise::StandardiseParams;
use buyofu::standardise::calibration::{CalibrationParams, calibrate};
use buyofu::standardise::from_sensors::{ExtremityAxes, extremity_axes, standardise_with_centres};
use buyofu::standardise::joint_centres::centres_from_fits;
use buyofu::standardise::reference_pose::hand_axes_from_pose;
use buyofu::synth::pose::reference_pose;
use buyofu::synth::sensors::{SimParams, simulate};

const TAKES: [&str; 12] = [
    "dataset-1_bow_normal_001",
    "dataset-1_bye_happy_001",
    "dataset-1_byebye_happy_001",
    "dataset-1_slash_normal_001",
    "dataset-1_walk-back_old_001",
    "dataset-1_walk-left_sad_001",
    "dataset-2_walk_normal_002",
    "dataset-2_wave-both-hands_normal_001",
    "dataset-2_raise-up-left-hand_elderly_001",
    "dataset-2_walk-turn-left_active_002",
    "dataset-2_wave-right-hand_normal_003",
    "dataset-2_run_elderly_002",
];

/// Largest clean whole-body feature difference with the pose (the target).
const CLEAN_TOL: f64 = 0.15;

use common::sensors_through_text as through_text;

/// Whole-body feature difference of `take`'s sensor import (per-take offsets;
/// hand axes from the pose when `pose`) against its BVH import.
fn difference(take: &Take, sim: &SimParams, pose: bool) -> f64 {
    let read = through_text(&simulate(take, None, sim).expect("simulate"));
    let cal = calibrate(&[&read], &CalibrationParams::default()).expect("calibrate");
    let c = centres_from_fits(&read, &cal.fits).expect("centres");
    let mut axes = extremity_axes(&read, &c, ExtremityAxes::Calibrated);
    if pose {
        let p = reference_pose(take, None, 2 * take.fps.round() as usize).expect("pose");
        let p = through_text(
            &simulate(
                &p,
                None,
                &SimParams {
                    noise_seed: Some(99),
                    ..sim.clone()
                },
            )
            .expect("simulate pose"),
        );
        let pc = centres_from_fits(&p, &cal.fits).expect("pose centres");
        axes = hand_axes_from_pose(&[(&p, &pc)])
            .expect("pose hands")
            .apply(&axes);
    }
    let st = standardise_with_centres(&read, c, &axes, &StandardiseParams::default())
        .expect("standardise");
    common::sensor_feature_difference(take, &st.take)
}

#[test]
fn a_reference_pose_holds_the_features_of_unseen_takes() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let clean = SimParams {
        seed: 7,
        ..Default::default()
    };
    let noisy = SimParams {
        noise_mm: 5.0,
        noise_deg: 1.0,
        ..clean.clone()
    };
    let mut failures = Vec::new();
    eprintln!(
        "{:42} {:>7} {:>7} {:>7} {:>7}",
        "take (frames)", "clean", "+pose", "noisy", "+pose"
    );
    for name in TAKES {
        let p = d
            .join("bandai-namco")
            .join(&name[..9])
            .join("data")
            .join(format!("{name}.bvh"));
        let take = read_bvh(&p, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let row = [
            difference(&take, &clean, false),
            difference(&take, &clean, true),
            difference(&take, &noisy, false),
            difference(&take, &noisy, true),
        ];
        eprintln!(
            "{:42} {:>7.3} {:>7.3} {:>7.3} {:>7.3}",
            format!("{name} ({})", take.motion.n_frames),
            row[0],
            row[1],
            row[2],
            row[3]
        );
        if row[1] > CLEAN_TOL {
            failures.push(format!("{name}: clean with the pose {:.3}", row[1]));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
