//! A session of the four dataset-1 takes that `sensors_real_data.rs` imports one
//! by one (dance-short, slash, kick and walk: one Bandai skeleton), calibrated
//! once with the reference pose, clean and with 5 mm / 1 degree
//! noise: one sensor placement (`seed` 16, 3-8 cm offsets), independent noise
//! per take, the pose the walk's first frame held 2 s.
//!
//! Check: every take's whole-body features within 0.15 of its BVH import clean
//! and 0.25 noisy (the target). Measured: dance-short 0.139 / 0.148, slash
//! 0.104 / 0.127, kick 0.102 / 0.132, walk 0.060 / 0.067. One fixed Gaussian
//! smoothing instead of the noise-adaptive one fails it: noisy dance-short
//! 0.325, slash 0.126, kick 0.153, walk 0.077 (clean the same). Alone,
//! dance-short is 0.174 / 0.178 (`sensors_real_data.rs`): its head and feet are
//! rarely neutral, and the session's other takes give their axes.
//!
//! `../shared/data` absent: skipped with a printed reason (fails with `CI=true`).

mod common;

use buyofu::formats::{ReadOptions, read_bvh};
use buyofu::standardise::StandardiseParams;
use buyofu::standardise::calibration::{CalibrationParams, calibrate};
use buyofu::standardise::from_sensors::{
    ExtremityAxes, extremity_axes_session, standardise_with_centres,
};
use buyofu::standardise::joint_centres::{JointCentres, centres_from_fits};
use buyofu::standardise::reference_pose::hand_axes_from_pose;
use buyofu::synth::pose::reference_pose;
use buyofu::synth::sensors::simulate;
use common::session_sim as sim;

const TAKES: [&str; 4] = [
    "dataset-1_dance-short_normal_001",
    "dataset-1_slash_normal_002",
    "dataset-1_kick_normal_001",
    "dataset-1_walk_normal_001",
];

/// The targets: clean, noisy.
const TOL: [f64; 2] = [0.15, 0.25];

#[test]
fn a_dataset1_session_with_the_pose_holds_every_take() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let takes: Vec<_> = TAKES
        .iter()
        .map(|n| {
            let p = d
                .join("bandai-namco/dataset-1/data")
                .join(format!("{n}.bvh"));
            read_bvh(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        })
        .collect();
    let mut failures = Vec::new();
    for (k, noisy) in [false, true].into_iter().enumerate() {
        let read: Vec<_> = takes
            .iter()
            .enumerate()
            .map(|(i, t)| {
                common::sensors_through_text(&simulate(t, None, &sim(noisy, i as u64)).unwrap())
            })
            .collect();
        let refs: Vec<_> = read.iter().collect();
        let cal = calibrate(&refs, &CalibrationParams::default()).expect("calibrate");
        let pose_take =
            reference_pose(&takes[3], None, 2 * takes[3].fps.round() as usize).expect("pose");
        let pose =
            common::sensors_through_text(&simulate(&pose_take, None, &sim(noisy, 99)).unwrap());
        let pose_centres = centres_from_fits(&pose, &cal.fits).expect("pose centres");
        let hands = hand_axes_from_pose(&[(&pose, &pose_centres)]).expect("pose hands");
        let centres: Vec<JointCentres> = read
            .iter()
            .map(|t| centres_from_fits(t, &cal.fits).expect("centres"))
            .collect();
        let pairs: Vec<_> = read.iter().zip(centres.iter()).collect();
        let axes = hands.apply(&extremity_axes_session(&pairs, ExtremityAxes::Calibrated));
        for (i, take) in takes.iter().enumerate() {
            let st = standardise_with_centres(
                &read[i],
                centres[i].clone(),
                &axes,
                &StandardiseParams::default(),
            )
            .expect("sensor standardise");
            let diff = common::sensor_feature_difference(take, &st.take);
            let kind = if noisy { "noisy" } else { "clean" };
            eprintln!("{:36} {kind} {diff:.3}", TAKES[i]);
            if diff > TOL[k] {
                failures.push(format!("{} {kind}: {diff:.3} > {}", TAKES[i], TOL[k]));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
