//! Sensor input on a synthetic performer (no licensed data needed): attach
//! virtual sensors to a `synth` take, write and read the file, estimate the
//! joint centres and compare with the skeleton; then compare features.

mod common;

use buyofu::features::{FeatureParams, Part, feature_vector};
use buyofu::formats::ReadOptions;
use buyofu::formats::sensors::{SensorMap, parse_sensors, write_sensors};
use buyofu::standardise::from_sensors::{ExtremityAxes, standardise_sensors};
use buyofu::standardise::joint_centres::{N_JOINTS, SensorJoint};
use buyofu::standardise::{StandardiseParams, standardise};
use buyofu::synth::sensors::{SimParams, simulate};

#[test]
fn synthetic_take_round_trip() {
    let set = common::synth_rows::one_performer(1);
    let take = &set.takes[0].take;
    for (noise_mm, noise_deg, dropout) in [(0.0, 0.0, 0.0), (5.0, 1.0, 0.05)] {
        let sim = simulate(
            take,
            None,
            &SimParams {
                seed: 3,
                noise_mm,
                noise_deg,
                dropout,
                ..Default::default()
            },
        )
        .unwrap();
        let text = write_sensors(&sim.sensors);
        let read = parse_sensors(
            text.as_bytes(),
            "synth.tsv",
            &SensorMap::default(),
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(read.n_frames, take.motion.n_frames);
        let st = standardise_sensors(
            &read,
            &StandardiseParams::default(),
            ExtremityAxes::Calibrated,
        )
        .unwrap();
        let nf = read.n_frames;
        let mut line = String::new();
        for j in SensorJoint::ALL {
            let err: f64 = (0..nf)
                .map(|f| (st.centres.position(f, j) - sim.truth[f * N_JOINTS + j.index()]).length())
                .sum::<f64>()
                * 1000.0
                / nf as f64;
            let fit = st.centres.fits[j.index()];
            line.push_str(&format!(
                " {}={err:.1}mm(res {:.1}, obs {:.2})",
                j.name(),
                fit.residual_mm,
                fit.observability
            ));
            let limb = !matches!(
                j,
                SensorJoint::Neck
                    | SensorJoint::Spine
                    | SensorJoint::RShoulder
                    | SensorJoint::LShoulder
            );
            if limb && fit.observability >= 0.1 {
                let tol = if noise_mm == 0.0 { 5.0 } else { 20.0 };
                assert!(
                    err < tol,
                    "noise {noise_mm} mm: {} error {err:.2} mm",
                    j.name()
                );
            }
        }
        eprintln!("noise {noise_mm} mm / {noise_deg} deg, dropout {dropout}:{line}");
        let sk = standardise(take, &StandardiseParams::default(), None).unwrap();
        let p = FeatureParams::default();
        let a = feature_vector(&sk, 0, nf - 1, Part::Whole, &p).unwrap();
        let b = feature_vector(&st.take, 0, nf - 1, Part::Whole, &p).unwrap();
        let rel = common::relative_l2_f32(&a, &b);
        eprintln!("  whole-body feature relative difference {rel:.3}");
        assert!(rel < 0.3, "{rel}");
    }
}

/// Issue 16 regression: with 5 mm / 1 degree noise the per-take solution
/// drifted along a hinge axis (the tiny spread there is jitter, which the
/// fit used as if it were motion). A session of three takes of one synthetic
/// performer, one sensor placement (3-8 cm offsets), independent noise.
/// Measured: elbows, hips, knees 0.2-7 mm clean and 6-25 mm noisy. The
/// synthetic wrists and ankles turn about one axis with no ball-joint
/// neighbour beyond them, so they must be flagged as undetermined.
#[test]
fn regression_noisy_knee_free_along_hinge_axis() {
    use buyofu::standardise::calibration::{CalibrationParams, calibrate};
    use buyofu::standardise::joint_centres::centres_from_fits;
    let set = common::synth_rows::one_performer(3);
    for noisy in [false, true] {
        let (mm, deg) = if noisy { (5.0, 1.0) } else { (0.0, 0.0) };
        let sims = common::synth_rows::sensor_session(&set, 3, 5, mm, deg);
        let refs: Vec<_> = sims.iter().map(|s| &s.sensors).collect();
        let cal = calibrate(&refs, &CalibrationParams::default()).unwrap();
        assert_eq!(cal.takes, 3);
        assert_eq!(
            cal.frames,
            sims.iter().map(|s| s.sensors.n_frames).sum::<usize>()
        );
        let undetermined = cal.undetermined();
        for j in [
            SensorJoint::RWrist,
            SensorJoint::LWrist,
            SensorJoint::RAnkle,
            SensorJoint::LAnkle,
        ] {
            assert!(undetermined.contains(&j), "{} not flagged", j.name());
        }
        let tol = if noisy { 30.0 } else { 10.0 };
        for sim in &sims {
            let c = centres_from_fits(&sim.sensors, &cal.fits).unwrap();
            let nf = sim.sensors.n_frames;
            let mut line = String::new();
            for j in SensorJoint::ALL {
                let err = (0..nf)
                    .map(|f| (c.position(f, j) - sim.truth[f * N_JOINTS + j.index()]).length())
                    .sum::<f64>()
                    * 1000.0
                    / nf as f64;
                line.push_str(&format!(" {}={err:.1}", j.name()));
                let checked = matches!(
                    j,
                    SensorJoint::RElbow
                        | SensorJoint::LElbow
                        | SensorJoint::RHip
                        | SensorJoint::LHip
                        | SensorJoint::RKnee
                        | SensorJoint::LKnee
                );
                assert!(!checked || err < tol, "{}: {err:.1} mm;{line}", j.name());
            }
            eprintln!("session, noise {noisy}:{line}");
        }
    }
}
