//! Feature invariances on synthetic performers (no licensed data needed).

mod common;

use buyofu::features::{FeatureParams, Part, PartFrames, feature_vector};
use buyofu::formats::{ReadOptions, bvh_write::write_bvh, parse_bvh};
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::postures::TRANSITIONS;
use buyofu::synth::skeleton::RestPose;
use buyofu::synth::{Performer, rng::Rng, takes};

/// Writes a take as BVH, reads it back and standardises it (the import path).
fn through_bvh(t: &buyofu::skeleton::Take) -> StandardisedTake {
    let mut buf = Vec::new();
    write_bvh(t, &mut buf).unwrap();
    let back = parse_bvh(&buf, "mem.bvh", &ReadOptions::default()).unwrap();
    assert_eq!(back.metres_per_unit, None);
    standardise(&back, &StandardiseParams::default(), None).unwrap()
}

#[test]
fn t_pose_and_arms_down_skeletons_give_the_same_features() {
    let [(ta, segs), (tt, _)] = common::synth_rows::rest_pose_twins(11, 3, 6, 4);
    let (sa, st) = (through_bvh(&ta), through_bvh(&tt));
    // Written in cm; units come from the leg: snapped to cm within
    // 10 % of the standard leg, else the measured scale (a short or tall
    // performer), which standardises to the same body.
    assert!(
        (sa.metres_per_unit / 0.01 - 1.0).abs() < 0.35,
        "synthetic BVH is in cm (or its measured scale): {}",
        sa.metres_per_unit
    );
    let params = FeatureParams::default();
    let mut worst = 0.0f32;
    for s in &segs {
        for part in Part::ALL {
            let va = feature_vector(&sa, s.start_frame, s.end_frame, part, &params).unwrap();
            let vt = feature_vector(&st, s.start_frame, s.end_frame, part, &params).unwrap();
            for (x, y) in va.iter().zip(&vt) {
                worst = worst.max((x - y).abs());
            }
        }
    }
    // Tolerance: BVH text keeps 6 decimals of degrees and centimetres; velocities
    // (m/s) amplify that rounding by the frame rate.
    assert!(worst < 2e-3, "largest feature difference {worst}");
}

/// One arms-down performer's take of five motions, through the import path.
fn five_motion_take() -> StandardisedTake {
    let mut r = Rng::new(5);
    let a = Performer::random("pa", &mut r, RestPose::ArmsDown);
    let plan = takes::plan_sequence(&mut Rng::new(8), 5, &mut vec![0; TRANSITIONS.len()]);
    let (take, _) = takes::perform(&a, &plan, 30.0, &mut Rng::new(2));
    through_bvh(&take)
}

#[test]
fn after_normalisation_the_waist_faces_plus_z() {
    let st = five_motion_take();
    let params = FeatureParams::paper();
    let chest = PartFrames::new(&st, Part::Chest, &params);
    let n = params.points;
    let mut v = vec![0.0; chest.dim()];
    for s in (0..st.n_frames - 20).step_by(17) {
        chest.vector_into(s, s + 19, &mut v).unwrap();
        for k in 0..n {
            let c = &v[k * 12..(k + 1) * 12];
            // Waist position: above the origin horizontally.
            assert!(c[0].abs() < 1e-5 && c[2].abs() < 1e-5, "waist at {c:?}");
            // The forward column (r02, r12, r22) of the waist frame points to +z
            // horizontally; hip roll times spine lean may leave a fraction of a degree.
            let yaw = (c[3 + 2] as f64).atan2(c[3 + 8] as f64);
            assert!(
                yaw.abs() < 2f64.to_radians(),
                "waist forward {:?}",
                [c[5], c[8], c[11]]
            );
        }
    }
    // Without normalisation the facing (the performer's random yaw) shows.
    let raw = FeatureParams {
        normalise: false,
        ..FeatureParams::paper()
    };
    let v = feature_vector(&st, 0, 20, Part::Chest, &raw).unwrap();
    assert!(
        v[5].abs() > 1e-3 || v[0].abs() > 1e-3,
        "expected a non-zero yaw or offset in synthetic takes"
    );
}

/// The take turned about the vertical by `angle` radians (every point, every frame).
fn turned(st: &StandardisedTake, angle: f64) -> StandardisedTake {
    let (s, c) = angle.sin_cos();
    let mut out = st.clone();
    for p in out.points.iter_mut() {
        let (x, z) = (p[0] as f64, p[2] as f64);
        p[0] = (c * x + s * z) as f32;
        p[2] = (-s * x + c * z) as f32;
    }
    out
}

/// Regression (parity with the numpy reference): the swing of head and arm
/// joints taken in the world frame and then turned by the facing gives a
/// performer facing another way other rotation channels for the same pose.
/// With `SwingFrame::Facing` (the default) the per-frame parts do not change
/// when the whole take is turned; with `SwingFrame::World` they do.
#[test]
fn head_and_arm_rotations_do_not_depend_on_the_facing() {
    use buyofu::features::SwingFrame;
    let st = five_motion_take();
    let other = turned(&st, 1.2);
    let worst = |params: &FeatureParams| {
        let mut worst = 0.0f32;
        for part in [Part::Head, Part::RightArm, Part::LeftArm, Part::Chest] {
            for s in (0..st.n_frames - 30).step_by(23) {
                let va = feature_vector(&st, s, s + 29, part, params).unwrap();
                let vb = feature_vector(&other, s, s + 29, part, params).unwrap();
                for (x, y) in va.iter().zip(&vb) {
                    worst = worst.max((x - y).abs());
                }
            }
        }
        worst
    };
    let facing = worst(&FeatureParams::default());
    assert!(facing < 1e-3, "turned take: largest difference {facing}");
    let world = worst(&FeatureParams {
        swing: SwingFrame::World,
        ..FeatureParams::default()
    });
    assert!(
        world > 0.05,
        "the world-frame swing shows the facing: {world}"
    );
}
