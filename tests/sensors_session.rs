//! Session calibration on real takes: virtual sensors at random
//! 3-8 cm offsets with random mounting rotations, one placement (seed) for all
//! takes of a Bandai performer, written to the text format and read back.
//!
//! The session is four takes of one Bandai skeleton (dataset-2, inferred
//! session group d2-g1): walk, run, raise up both hands, wave left hand (the
//! wave's legs hardly move). Checks, on the 12 limb joints (the neck and spine
//! are chains of several skeleton joints and have no single true centre;
//! shoulders include the clavicle, so they are held to [`SHOULDER_MM`]):
//! - session: every joint of every take within 5 mm (mean over frames) clean
//!   and 15 mm with 5 mm / 1 degree noise;
//! - per take, the wave: joints that move within 5 mm clean; the joints that do
//!   not are flagged (`determined == false`) and within 25 mm clean;
//! - features against the take's own BVH import: relative L2 difference of the
//!   whole-body vector at most 0.15 clean and 0.25 noisy on every take, with
//!   session offsets and extremity axes and a reference-pose take (the first
//!   frame of the walk with straight wrists, `synth::pose`, held 2 s, same
//!   placement) for the hand axes. Without the pose the hand axes come from the
//!   hanging forearms and raise-up-both-hands, whose wrists stay bent in every
//!   take, is held only to 0.23 / 0.33 (docs/performance.md).
//!
//! `../shared/data` absent: skipped with a printed reason; with `CI=true` the
//! test fails instead. Run with `--nocapture` for the measured table.

mod common;

use buyofu::formats::sensors::SensorTake;
use buyofu::formats::{ReadOptions, read_bvh};
use buyofu::skeleton::Take;
use buyofu::standardise::StandardiseParams;
use buyofu::standardise::calibration::{CalibrationParams, calibrate};
use buyofu::standardise::from_sensors::{
    ExtremityAxes, extremity_axes_session, standardise_with_centres,
};
use buyofu::standardise::joint_centres::{
    JointCentres, JointFit, N_JOINTS, SensorJoint, centres_from_fits,
};
use buyofu::standardise::reference_pose::{PoseHands, STILL_SPREAD_DEG, hand_axes_from_pose};
use buyofu::synth::pose::reference_pose;
use buyofu::synth::sensors::{Simulated, simulate};
use std::path::{Path, PathBuf};

/// Allowed mean error of the shoulders (chest - upper arm is not a ball joint:
/// the clavicle moves between them), mm, clean / noisy.
const SHOULDER_MM: (f64, f64) = (20.0, 25.0);

const SESSION: [&str; 4] = [
    "dataset-2_walk_active_001",
    "dataset-2_run_active_001",
    "dataset-2_raise-up-both-hands_active_002",
    "dataset-2_wave-left-hand_elderly_003",
];

fn shared_data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/bandai-namco");
    if d.is_dir() {
        return Some(d);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true but {} is absent",
        d.display()
    );
    eprintln!("skipped: {} is absent", d.display());
    None
}

fn load(d: &Path, name: &str) -> Take {
    let p = d.join(&name[..9]).join("data").join(format!("{name}.bvh"));
    read_bvh(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

// One placement for the session (`seed`), independent noise per take.
use common::session_sim as sim_params;

use common::sensors_through_text as through_text;

/// Mean over frames of |estimate - truth|, mm, per joint.
fn errors(take: &SensorTake, sim: &Simulated, fits: &[JointFit; N_JOINTS]) -> [f64; N_JOINTS] {
    let c = centres_from_fits(take, fits).expect("centres");
    let nf = take.n_frames;
    std::array::from_fn(|i| {
        let j = SensorJoint::ALL[i];
        (0..nf)
            .map(|f| (c.position(f, j) - sim.truth[f * N_JOINTS + i]).length())
            .sum::<f64>()
            * 1000.0
            / nf as f64
    })
}

/// The pose's hand axes under offsets `fits`.
fn pose_hands(pose: &SensorTake, fits: &[JointFit; N_JOINTS]) -> PoseHands {
    let c = centres_from_fits(pose, fits).expect("pose centres");
    hand_axes_from_pose(&[(pose, &c)]).expect("pose hands")
}

/// Relative whole-body feature difference of `take` (offsets `fits`, axes
/// over `axes_from`, hand axes from `pose` when given) against its
/// skeleton's import.
fn feature_diff(
    skel: &Take,
    take: &SensorTake,
    fits: &[JointFit; N_JOINTS],
    axes_from: &[&SensorTake],
    pose: Option<&PoseHands>,
) -> f64 {
    let c = centres_from_fits(take, fits).expect("centres");
    let all: Vec<JointCentres> = axes_from
        .iter()
        .map(|t| centres_from_fits(t, fits).expect("centres"))
        .collect();
    let pairs: Vec<(&SensorTake, &JointCentres)> =
        axes_from.iter().copied().zip(all.iter()).collect();
    let axes = extremity_axes_session(&pairs, ExtremityAxes::Calibrated);
    let axes = pose.map_or(axes, |p| p.apply(&axes));
    let st = standardise_with_centres(take, c, &axes, &StandardiseParams::default())
        .expect("sensor standardise");
    common::sensor_feature_difference(skel, &st.take)
}

fn limb(j: SensorJoint) -> bool {
    !matches!(j, SensorJoint::Neck | SensorJoint::Spine)
}

fn shoulder(j: SensorJoint) -> bool {
    matches!(j, SensorJoint::RShoulder | SensorJoint::LShoulder)
}

fn row(label: &str, e: &[f64; N_JOINTS]) -> String {
    let cells: Vec<String> = e.iter().map(|v| format!("{v:>7.1}")).collect();
    format!("{label:52}{}", cells.join(""))
}

#[test]
fn session_calibration_holds_every_joint_of_every_take() {
    let Some(d) = shared_data() else {
        return;
    };
    let skel: Vec<Take> = SESSION.iter().map(|n| load(&d, n)).collect();
    let params = CalibrationParams::default();
    let mut failures = Vec::new();
    eprintln!(
        "{:52}{}",
        "joint error, mean over frames, mm",
        SensorJoint::ALL
            .map(|j| format!("{:>7}", &j.name()[..j.name().len().min(7)]))
            .join("")
    );
    for noisy in [false, true] {
        let sims: Vec<Simulated> = skel
            .iter()
            .enumerate()
            .map(|(i, t)| simulate(t, None, &sim_params(noisy, i as u64)).expect("simulate"))
            .collect();
        let read: Vec<SensorTake> = sims.iter().map(through_text).collect();
        let refs: Vec<&SensorTake> = read.iter().collect();
        let session = calibrate(&refs, &params).expect("session calibration");
        let pose_take = reference_pose(&skel[0], None, 2 * skel[0].fps.round() as usize)
            .expect("reference pose");
        let pose = through_text(
            &simulate(&pose_take, None, &sim_params(noisy, 8)).expect("simulate pose"),
        );
        let hands = pose_hands(&pose, &session.fits);
        eprintln!(
            "pose: {} frames, hand spread {:.2} degrees",
            hands.frames, hands.spread_deg
        );
        if hands.moved() {
            failures.push(format!(
                "{} pose: spread {:.2} degrees over {STILL_SPREAD_DEG}",
                if noisy { "noisy" } else { "clean" },
                hands.spread_deg
            ));
        }
        let tag = if noisy { "noisy" } else { "clean" };
        let (tol, feat_tol) = if noisy { (15.0, 0.25) } else { (5.0, 0.15) };
        for (k, name) in SESSION.iter().enumerate() {
            let per = calibrate(&[&read[k]], &params).expect("per take");
            let e_per = errors(&read[k], &sims[k], &per.fits);
            let e_ses = errors(&read[k], &sims[k], &session.fits);
            let f_per = feature_diff(&skel[k], &read[k], &per.fits, &[&read[k]], None);
            let f_ses = feature_diff(&skel[k], &read[k], &session.fits, &refs, None);
            let per_hands = pose_hands(&pose, &per.fits);
            let f_per_pose =
                feature_diff(&skel[k], &read[k], &per.fits, &[&read[k]], Some(&per_hands));
            let f_ses_pose = feature_diff(&skel[k], &read[k], &session.fits, &refs, Some(&hands));
            eprintln!("{}", row(&format!("{name} {tag} per-take"), &e_per));
            eprintln!("{}", row(&format!("{name} {tag} session"), &e_ses));
            let flagged: Vec<&str> = per.undetermined().iter().map(|j| j.name()).collect();
            eprintln!(
                "    features per-take {f_per:.3} session {f_ses:.3}; with the pose: per-take {f_per_pose:.3} session {f_ses_pose:.3}; per-take undetermined {flagged:?}"
            );
            for j in SensorJoint::ALL.into_iter().filter(|j| limb(*j)) {
                let i = j.index();
                let t = if shoulder(j) {
                    if noisy { SHOULDER_MM.1 } else { SHOULDER_MM.0 }
                } else {
                    tol
                };
                if e_ses[i] > t {
                    failures.push(format!(
                        "{name} {tag} session {}: {:.1} mm",
                        j.name(),
                        e_ses[i]
                    ));
                }
            }
            if f_ses_pose > feat_tol {
                failures.push(format!(
                    "{name} {tag} session features with the pose {f_ses_pose:.3}"
                ));
            }
            // Without the pose, the raise-both-hands take keeps its hands bent
            // the whole take: the hand axes (extrapolated hand points) are off
            // and so are its features (measured 0.213 clean, 0.251 noisy with
            // the axes weighted to hanging forearms; docs/formats.md).
            let loose = if k == 2 { feat_tol + 0.08 } else { feat_tol };
            if f_ses > loose {
                failures.push(format!("{name} {tag} session features {f_ses:.3}"));
            }
            // The wave, per take: still joints are flagged and stay within 25 mm clean.
            if k == 3 && !noisy {
                for j in SensorJoint::ALL.into_iter().filter(|j| limb(*j)) {
                    let i = j.index();
                    let fit = per.fits[i];
                    let lim = if !fit.determined {
                        25.0
                    } else if shoulder(j) {
                        SHOULDER_MM.0
                    } else {
                        5.0
                    };
                    if e_per[i] > lim {
                        failures.push(format!(
                            "{name} per-take {} ({}determined): {:.1} mm",
                            j.name(),
                            if fit.determined { "" } else { "un" },
                            e_per[i]
                        ));
                    }
                }
                if flagged.is_empty() {
                    failures.push(format!("{name} per-take: no still joint flagged"));
                }
            }
        }
        // The walk (dataset-1, another skeleton): per take only.
        let walk = load(&d, "dataset-1_walk_normal_001");
        let sim = simulate(&walk, None, &sim_params(noisy, 9)).expect("simulate");
        let r = through_text(&sim);
        let per = calibrate(&[&r], &params).expect("per take");
        let e = errors(&r, &sim, &per.fits);
        eprintln!(
            "{}",
            row(&format!("dataset-1_walk_normal_001 {tag} per-take"), &e)
        );
        eprintln!(
            "    features per-take {:.3}",
            feature_diff(&walk, &r, &per.fits, &[&r], None)
        );
        let undetermined: Vec<&str> = session.undetermined().iter().map(|j| j.name()).collect();
        eprintln!(
            "session {tag}: {} takes, {} frames, undetermined {undetermined:?}",
            session.takes, session.frames
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
