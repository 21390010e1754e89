//! Leaf hands and feet without End Sites on a generated
//! skeleton named as many exporters name it (`Hips, LeftThigh, LeftLeg, LeftFoot,
//! SpineLow, SpineMid, Chest, LeftShoulder, LeftArm, LeftForearm, LeftHand,
//! Neck, Head`, only `Head` with an End Site), written as BVH and read back:
//! the structural mapper extrapolates the hands along the forearm and the toes
//! forward from the ankle, a body map may say the same explicitly, and a body
//! map naming the wrist joint as the hand does not make a zero-length bone.

mod common;

use buyofu::formats::bvh_write::write_bvh;
use buyofu::formats::{ReadOptions, parse_bvh};
use buyofu::skeleton::Take;
use buyofu::skeleton::body_map::{BodyMap, PointSource};
use buyofu::skeleton::standard_body::Point;
use buyofu::standardise::{StandardiseParams, StandardisedTake, standardise};
use buyofu::synth::families::{Family, Up, families, family_take};

/// Toe points of the bare take vs the End Site take's, standardised, metres.
/// The generated foot End Site is 0.05 m down and 0.15 m forward of the
/// ankle; the extrapolated toe is 0.045 down and 0.12 forward (the standard
/// body's), 2.1 degrees apart: about 5 mm at the standard foot length.
const TOE_TOL_M: f64 = 0.010;
/// Whole-take features, relative L2 (only the toes differ).
const FEATURE_TOL: f64 = 0.05;

/// The issue's skeleton, both sides, End Sites on every leaf (the rest as the
/// `no_neck` family: cm, y up, arms down, no fingers, twist or face joints).
fn issue_family() -> Family {
    let base = families()
        .into_iter()
        .find(|f| f.name == "no_neck")
        .unwrap();
    let f = Family {
        name: "issue15_leaf_joints",
        leg: ["$Thigh", "$Leg", "$Foot"],
        toe: None,
        spine: &["SpineLow", "SpineMid", "Chest"],
        neck: &["Neck"],
        collar: Some("$Shoulder"),
        arm: ["$Arm", "$Forearm", "$Hand"],
        ..base
    };
    assert!(f.end_sites && !f.t_pose && f.fingers.is_none() && !f.twist && !f.face);
    assert_eq!(
        (f.hips, f.head, f.sides),
        ("Hips", "Head", ["Left", "Right"])
    );
    assert_eq!((f.unit, f.up), ("cm", Up::PosY));
    f
}

fn round_trip(t: &Take) -> Take {
    let mut buf = Vec::new();
    write_bvh(t, &mut buf).unwrap();
    parse_bvh(&buf, "leaf.bvh", &ReadOptions::default()).unwrap()
}

/// (take with End Sites, the same take with only the head's End Site).
fn takes() -> (Take, Take) {
    let full = family_take(&issue_family(), 60, 0.4);
    let bare = common::strip_end_sites_except(&full, &|parent| parent == "Head");
    let names: Vec<&str> = bare
        .skeleton
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(names.iter().filter(|n| n.ends_with("_end")).count(), 1);
    assert!(names.contains(&"LeftHand") && names.contains(&"RightFoot"));
    (round_trip(&full), round_trip(&bare))
}

fn max_dev(a: &StandardisedTake, b: &StandardisedTake, p: Point) -> f64 {
    (0..a.n_frames)
        .map(|f| (a.point(f, p) - b.point(f, p)).length())
        .fold(0.0, f64::max)
}

fn joint(t: &Take, name: &str) -> usize {
    t.skeleton
        .joints
        .iter()
        .position(|j| j.name == name)
        .unwrap()
}

#[test]
fn leaf_hands_and_feet_are_extrapolated_along_the_incoming_bone() {
    let (full, bare) = takes();
    let params = StandardiseParams::default();
    let map = BodyMap::detect_in_take(&bare).unwrap();
    assert_eq!(map.name, "structural");
    for (p, hand) in [(Point::LHand, "LeftHand"), (Point::RHand, "RightHand")] {
        let j = joint(&bare, hand);
        let axis = bare.skeleton.joints[j].offset.normalize();
        match map.sources[p.index()] {
            PointSource::Extrapolate {
                joint,
                axis: a,
                length_m,
            } => {
                assert_eq!(joint, j, "{p:?}");
                assert!((a - axis).length() < 1e-9, "{p:?}: {a} vs {axis}");
                assert_eq!(length_m, 0.07);
            }
            other => panic!("{p:?}: {other:?}"),
        }
    }
    assert!(matches!(
        map.sources[Point::LToe.index()],
        PointSource::Extrapolate { .. }
    ));
    let (sf, sb) = (
        standardise(&full, &params, None).unwrap(),
        standardise(&bare, &params, None).unwrap(),
    );
    // The generated hand End Site is 0.07 m along the forearm: the same point.
    let mut others: f64 = 0.0;
    for p in Point::ALL {
        if !matches!(p, Point::LToe | Point::RToe) {
            others = others.max(max_dev(&sf, &sb, p));
        }
    }
    let toes = max_dev(&sf, &sb, Point::LToe).max(max_dev(&sf, &sb, Point::RToe));
    let df = common::relative_l2(
        &common::whole_take_features(&sf),
        &common::whole_take_features(&sb),
    );
    eprintln!(
        "issue skeleton without hand/foot End Sites: hands and other points within {others:.2e} m, toes {toes:.4} m, features {df:.4} (relative L2)"
    );
    assert!(others < 1e-6, "{others}");
    assert!(toes < TOE_TOL_M, "{toes}");
    assert!(df < FEATURE_TOL, "{df}");
}

#[test]
fn regression_body_map_hand_named_as_its_wrist_joint_made_a_zero_length_bone() {
    let (_, bare) = takes();
    let params = StandardiseParams::default();
    let auto = standardise(&bare, &params, None).unwrap();
    for text in [
        // The wrist joint named for the hand too: extended by itself.
        "[points]\nl_wrist = \"LeftHand\"\nl_hand = \"LeftHand\"\nr_wrist = \"RightHand\"\nr_hand = \"RightHand\"\n",
        // The same, said explicitly.
        "[points]\nl_hand = { extend = \"LeftHand\", metres = 0.07 }\nr_hand = { extend = \"RightHand\", metres = 0.07 }\n",
    ] {
        let map = BodyMap::from_toml_in_take(&bare, text, "map.toml").unwrap();
        assert_eq!(map.name, "user");
        let st = standardise(&bare, &params, Some(&map)).unwrap();
        for (hand, wrist) in [(Point::LHand, Point::LWrist), (Point::RHand, Point::RWrist)] {
            let bone = (0..st.n_frames)
                .map(|f| (st.point(f, hand) - st.point(f, wrist)).length())
                .fold(f64::INFINITY, f64::min);
            assert!(bone > 0.05, "{text}: {hand:?} bone {bone} m");
            let d = max_dev(&st, &auto, hand);
            assert!(d < 1e-9, "{text}: {hand:?} {d} m from the structural map");
        }
    }
    // A toe on its ankle joint cannot follow the shin: refused, saying how.
    let err = BodyMap::from_toml_in_take(
        &bare,
        "[points]\nl_ankle = \"LeftFoot\"\nl_toe = \"LeftFoot\"\n",
        "map.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("map.toml") && err.contains("l_toe") && err.contains("axis = [x, y, z]"),
        "{err}"
    );
}
