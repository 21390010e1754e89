//! The synthetic humanoid: Bandai-style joint names, centimetres, y up, facing +z
//! in its rest pose, +x is the body's LEFT (so `_L` joints sit at +x).
//!
//! Two rest poses share bone lengths: arms-down (the *reference*: every bone of
//! the arm points along -y) and T-pose (arm bones along ±x). Postures are local
//! rotations relative to the arms-down reference (see `postures`); for a T-pose
//! skeleton they are converted with a fixed per-joint rest correction
//! ([`rest_corrections`], [`to_rest`]) so that the same posture gives the same
//! global joint positions and bone directions on both skeletons.

use glam::{DQuat, DVec3};

use crate::skeleton::{Joint, Skeleton};

/// Which rest pose a skeleton is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RestPose {
    /// Arms hanging down along -y (the reference for postures).
    ArmsDown,
    /// Arms stretched sideways: left arm along +x, right arm along -x.
    TPose,
}

/// Joint names in skeleton order (parents first; depth-first, so this is also
/// the order of blocks in a BVH file). End Sites are `<parent>_end`.
pub const JOINT_NAMES: [&str; N_JOINTS] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "Head_end",
    "Shoulder_L",
    "UpperArm_L",
    "LowerArm_L",
    "Hand_L",
    "Hand_L_end",
    "Shoulder_R",
    "UpperArm_R",
    "LowerArm_R",
    "Hand_R",
    "Hand_R_end",
    "UpperLeg_L",
    "LowerLeg_L",
    "Foot_L",
    "Toes_L",
    "Toes_L_end",
    "UpperLeg_R",
    "LowerLeg_R",
    "Foot_R",
    "Toes_R",
    "Toes_R_end",
];

/// Number of joints, End Sites included.
pub const N_JOINTS: usize = 26;

/// Joint indices.
pub mod j {
    #![allow(missing_docs)]
    pub const HIPS: usize = 0;
    pub const SPINE: usize = 1;
    pub const CHEST: usize = 2;
    pub const NECK: usize = 3;
    pub const HEAD: usize = 4;
    pub const HEAD_END: usize = 5;
    pub const SHOULDER_L: usize = 6;
    pub const UPPER_ARM_L: usize = 7;
    pub const LOWER_ARM_L: usize = 8;
    pub const HAND_L: usize = 9;
    pub const HAND_L_END: usize = 10;
    pub const SHOULDER_R: usize = 11;
    pub const UPPER_ARM_R: usize = 12;
    pub const LOWER_ARM_R: usize = 13;
    pub const HAND_R: usize = 14;
    pub const HAND_R_END: usize = 15;
    pub const UPPER_LEG_L: usize = 16;
    pub const LOWER_LEG_L: usize = 17;
    pub const FOOT_L: usize = 18;
    pub const TOES_L: usize = 19;
    pub const TOES_L_END: usize = 20;
    pub const UPPER_LEG_R: usize = 21;
    pub const LOWER_LEG_R: usize = 22;
    pub const FOOT_R: usize = 23;
    pub const TOES_R: usize = 24;
    pub const TOES_R_END: usize = 25;
}

/// Parent of each joint (`None` for the root).
pub const PARENTS: [Option<usize>; N_JOINTS] = [
    None,
    Some(j::HIPS),
    Some(j::SPINE),
    Some(j::CHEST),
    Some(j::NECK),
    Some(j::HEAD),
    Some(j::CHEST),
    Some(j::SHOULDER_L),
    Some(j::UPPER_ARM_L),
    Some(j::LOWER_ARM_L),
    Some(j::HAND_L),
    Some(j::CHEST),
    Some(j::SHOULDER_R),
    Some(j::UPPER_ARM_R),
    Some(j::LOWER_ARM_R),
    Some(j::HAND_R),
    Some(j::HIPS),
    Some(j::UPPER_LEG_L),
    Some(j::LOWER_LEG_L),
    Some(j::FOOT_L),
    Some(j::TOES_L),
    Some(j::HIPS),
    Some(j::UPPER_LEG_R),
    Some(j::LOWER_LEG_R),
    Some(j::FOOT_R),
    Some(j::TOES_R),
];

/// Arms-down rest offsets of a left-side / central joint as fractions of body
/// height (index = joint). Right-side joints mirror the left ones (x negated).
/// The root's offset is zero; its rest height comes from its translation.
fn unit_offset(joint: usize) -> DVec3 {
    use j::*;
    let v = DVec3::new;
    match joint {
        HIPS => DVec3::ZERO,
        SPINE => v(0.0, 0.05, 0.0),
        CHEST => v(0.0, 0.12, 0.0),
        NECK => v(0.0, 0.14, 0.0),
        HEAD => v(0.0, 0.05, 0.01),
        HEAD_END => v(0.0, 0.11, 0.0),
        SHOULDER_L => v(0.02, 0.10, 0.0),
        UPPER_ARM_L => v(0.10, 0.0, 0.0),
        LOWER_ARM_L => v(0.0, -0.17, 0.0),
        HAND_L => v(0.0, -0.15, 0.0),
        HAND_L_END => v(0.0, -0.10, 0.0),
        UPPER_LEG_L => v(0.09, -0.03, 0.0),
        LOWER_LEG_L => v(0.0, -0.245, 0.0),
        FOOT_L => v(0.0, -0.22, 0.0),
        TOES_L => v(0.0, -0.03, 0.11),
        TOES_L_END => v(0.0, -0.005, 0.04),
        r => {
            let l = unit_offset(mirror_joint(r));
            v(-l.x, l.y, l.z)
        }
    }
}

/// The joint on the other side (`_L` <-> `_R`); central joints map to themselves.
pub fn mirror_joint(joint: usize) -> usize {
    use j::*;
    match joint {
        SHOULDER_L..=HAND_L_END => joint + 5,
        SHOULDER_R..=HAND_R_END => joint - 5,
        UPPER_LEG_L..=TOES_L_END => joint + 5,
        UPPER_LEG_R..=TOES_R_END => joint - 5,
        _ => joint,
    }
}

/// Ankle height above the sole as a fraction of body height (for ground contact).
pub const ANKLE_HEIGHT: f64 = 0.035;

/// Rest correction Q_j per joint: the fixed rotation taking joint j's child
/// offsets in the arms-down reference to those of `rest`
/// (`t_rest(child) = Q_j · t_ref(child)`). Identity except the arm chain in T-pose
/// (UpperArm, LowerArm, Hand: +90° about z on the left, -90° on the right).
pub fn rest_corrections(rest: RestPose) -> [DQuat; N_JOINTS] {
    let mut q = [DQuat::IDENTITY; N_JOINTS];
    if rest == RestPose::TPose {
        let l = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let r = DQuat::from_rotation_z(-std::f64::consts::FRAC_PI_2);
        for i in [j::UPPER_ARM_L, j::LOWER_ARM_L, j::HAND_L] {
            q[i] = l;
        }
        for i in [j::UPPER_ARM_R, j::LOWER_ARM_R, j::HAND_R] {
            q[i] = r;
        }
    }
    q
}

/// Converts local rotations relative to the arms-down reference into local
/// rotations for a skeleton in `rest`: R_rest(j) = Q_parent · R_ref(j) · Q_j⁻¹.
/// End Sites get the identity (they have no channels).
pub fn to_rest(reference: &[DQuat; N_JOINTS], rest: RestPose) -> [DQuat; N_JOINTS] {
    let q = rest_corrections(rest);
    let mut out = [DQuat::IDENTITY; N_JOINTS];
    for i in 0..N_JOINTS {
        if is_end_site(i) {
            continue;
        }
        let qp = PARENTS[i].map_or(DQuat::IDENTITY, |p| q[p]);
        out[i] = (qp * reference[i] * q[i].inverse()).normalize();
    }
    out
}

/// True for the End Site joints.
pub fn is_end_site(joint: usize) -> bool {
    JOINT_NAMES[joint].ends_with("_end")
}

/// Builds the skeleton for a body of `height_m` metres (offsets in centimetres),
/// each joint's offset scaled by `bone_scale[joint]`, in rest pose `rest`.
pub fn build_skeleton(height_m: f64, bone_scale: &[f64; N_JOINTS], rest: RestPose) -> Skeleton {
    let h_cm = height_m * 100.0;
    let q = rest_corrections(rest);
    let joints = (0..N_JOINTS)
        .map(|i| {
            let reference = unit_offset(i) * h_cm * bone_scale[i];
            let offset = PARENTS[i].map_or(reference, |p| q[p] * reference);
            Joint {
                name: JOINT_NAMES[i].to_string(),
                parent: PARENTS[i],
                offset,
                is_end_site: is_end_site(i),
            }
        })
        .collect();
    Skeleton { joints }
}

/// Global joint positions (file units) of one frame by forward kinematics:
/// p_j = p_parent + G_parent · t_j, G_j = G_parent · R_j.
pub fn global_positions(
    skeleton: &Skeleton,
    rotations: &[DQuat],
    translations: &[DVec3],
) -> Vec<DVec3> {
    let n = skeleton.joints.len();
    let mut g = vec![DQuat::IDENTITY; n];
    let mut p = vec![DVec3::ZERO; n];
    for (i, joint) in skeleton.joints.iter().enumerate() {
        match joint.parent {
            None => {
                g[i] = rotations[i];
                p[i] = translations[i];
            }
            Some(pa) => {
                g[i] = g[pa] * rotations[i];
                p[i] = p[pa] + g[pa] * translations[i];
            }
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parents_consistent() {
        for i in 0..N_JOINTS {
            if let Some(p) = PARENTS[i] {
                assert!(p < i);
            }
            let m = mirror_joint(i);
            assert_eq!(mirror_joint(m), i);
            if m != i && JOINT_NAMES[i].contains("_L") {
                assert_eq!(JOINT_NAMES[i].replace("_L", "_R"), JOINT_NAMES[m]);
            }
            if is_end_site(i) {
                assert_eq!(
                    JOINT_NAMES[i],
                    format!("{}_end", JOINT_NAMES[PARENTS[i].unwrap()])
                );
            }
        }
        assert_eq!(JOINT_NAMES[j::TOES_R_END], "Toes_R_end");
    }

    #[test]
    fn rest_poses() {
        let s = [1.0; N_JOINTS];
        let a = build_skeleton(1.7, &s, RestPose::ArmsDown);
        let t = build_skeleton(1.7, &s, RestPose::TPose);
        for i in 0..N_JOINTS {
            assert!((a.joints[i].offset.length() - t.joints[i].offset.length()).abs() < 1e-12);
        }
        assert!(t.joints[j::LOWER_ARM_L].offset.x > 28.0);
        assert!(t.joints[j::LOWER_ARM_R].offset.x < -28.0);
        assert!(a.joints[j::LOWER_ARM_L].offset.y < -28.0);
        assert!(a.joints[j::UPPER_ARM_L].offset.x > 0.0);
        // Top of the head at the body height when the hips are at leg length.
        let leg: f64 = [
            j::UPPER_LEG_L,
            j::LOWER_LEG_L,
            j::FOOT_L,
            j::TOES_L,
            j::TOES_L_END,
        ]
        .iter()
        .map(|&i| -unit_offset(i).y)
        .sum();
        let up: f64 = [j::SPINE, j::CHEST, j::NECK, j::HEAD, j::HEAD_END]
            .iter()
            .map(|&i| unit_offset(i).y)
            .sum();
        assert!((leg + up - 1.0).abs() < 1e-9, "{}", leg + up);
    }
}
