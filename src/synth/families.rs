//! Synthetic skeletons in the conventions of many BVH exporters ("families"):
//! their joint names, hierarchy quirks, length units and up axes, with or without
//! End Sites, fingers, twist and face joints. Fixtures for the structural mapper,
//! unit and up-axis detection; no third-party file is copied, only conventions.
//!
//! Every family is built from one standard body (metres, y up, facing +z, +x its
//! left; proportions near H-Anim's), then converted: offsets and translations to
//! the family's unit, the world turned so that the body's up is the family's up
//! axis (rest offsets, root translation and local rotations are conjugated by
//! the same rotation, so the take is the same motion seen in other axes).
//! Non-human skeletons (a hand, a head with arms, a quadruped) are here too, for
//! the refusal tests.

use crate::skeleton::{Joint, Motion, Skeleton, SourceFormat, Take};
use glam::{DQuat, DVec3};

/// A signed coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Up {
    /// +y (most exporters).
    PosY,
    /// +z (MakeHuman, Blender).
    PosZ,
    /// -y (camera frames: Azure Kinect, MediaPipe).
    NegY,
}

impl Up {
    /// The world rotation taking the standard y-up body to this up axis.
    fn rotation(self) -> DQuat {
        match self {
            Up::PosY => DQuat::IDENTITY,
            Up::PosZ => DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
            Up::NegY => DQuat::from_rotation_x(std::f64::consts::PI),
        }
    }

    /// As `show --json` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Up::PosY => "+y",
            Up::PosZ => "+z",
            Up::NegY => "-y",
        }
    }
}

/// One exporter's conventions.
#[derive(Debug, Clone)]
pub struct Family {
    /// Short name (file stem of the fixture).
    pub name: &'static str,
    /// Root (pelvis) name.
    pub hips: &'static str,
    /// Zero-offset hip helpers between pelvis and thigh (CMU `LHipJoint`), pattern.
    pub hip_helper: Option<&'static str>,
    /// Thigh, shin, foot, toe name patterns (`$` = side token); toe optional.
    pub leg: [&'static str; 3],
    /// Toe pattern, if the family has toes.
    pub toe: Option<&'static str>,
    /// Spine joints from the pelvis up (the last carries arms and neck).
    pub spine: &'static [&'static str],
    /// Neck joints (may be empty: the head hangs from the spine).
    pub neck: &'static [&'static str],
    /// Head joint.
    pub head: &'static str,
    /// Clavicle pattern, if any.
    pub collar: Option<&'static str>,
    /// Upper arm, forearm, hand patterns.
    pub arm: [&'static str; 3],
    /// Side tokens (left, right) substituted for `$`.
    pub sides: [&'static str; 2],
    /// Five fingers of three joints under each hand, named `$Finger{k}_{i}`-like.
    pub fingers: Option<&'static str>,
    /// A twist joint mid-way along each upper arm and thigh (`$` pattern + bone).
    pub twist: bool,
    /// Eyes and jaw under the head.
    pub face: bool,
    /// End Sites on leaves (false: hands, feet and head are bare leaf joints).
    pub end_sites: bool,
    /// T-pose rest (arms along ±x) instead of arms down.
    pub t_pose: bool,
    /// Metres per file unit.
    pub metres_per_unit: f64,
    /// Unit name expected from detection.
    pub unit: &'static str,
    /// Up axis.
    pub up: Up,
}

/// CMU's 1/0.45 inch, metres.
pub const CMU_UNIT: f64 = 0.0254 / 0.45;

const fn fam(name: &'static str) -> Family {
    Family {
        name,
        hips: "Hips",
        hip_helper: None,
        leg: ["$UpLeg", "$Leg", "$Foot"],
        toe: Some("$ToeBase"),
        spine: &["Spine", "Spine1"],
        neck: &["Neck"],
        head: "Head",
        collar: Some("$Shoulder"),
        arm: ["$Arm", "$ForeArm", "$Hand"],
        sides: ["Left", "Right"],
        fingers: None,
        twist: false,
        face: false,
        end_sites: true,
        t_pose: false,
        metres_per_unit: 0.01,
        unit: "cm",
        up: Up::PosY,
    }
}

/// The families of the fixtures: human bodies from many exporters.
pub fn families() -> Vec<Family> {
    vec![
        Family {
            hip_helper: Some("$HipJoint"),
            sides: ["Left", "Right"],
            spine: &["LowerBack", "Spine", "Spine1"],
            neck: &["Neck", "Neck1"],
            fingers: Some("$HandIndex"),
            t_pose: true,
            metres_per_unit: CMU_UNIT,
            unit: "cmu",
            ..fam("cmu_motionbuilder")
        },
        Family {
            hips: "hip",
            leg: ["$Thigh", "$Shin", "$Foot"],
            toe: Some("$Toe"),
            spine: &["abdomen", "chest"],
            neck: &["neck"],
            head: "head",
            collar: Some("$Collar"),
            arm: ["$Shldr", "$ForeArm", "$Hand"],
            sides: ["l", "r"],
            fingers: Some("$Index"),
            end_sites: false,
            unit: "cm",
            ..fam("daz_poser")
        },
        Family {
            hips: "root",
            hip_helper: Some("$hipjoint"),
            leg: ["$femur", "$tibia", "$foot"],
            toe: Some("$toes"),
            spine: &["lowerback", "upperback", "thorax"],
            neck: &["lowerneck", "upperneck"],
            head: "head",
            collar: Some("$clavicle"),
            arm: ["$humerus", "$radius", "$wrist"],
            sides: ["l", "r"],
            end_sites: false,
            t_pose: true,
            metres_per_unit: CMU_UNIT,
            unit: "cmu",
            ..fam("asf_amc2bvh")
        },
        Family {
            hips: "Pelvis",
            leg: ["$UpperLeg", "$LowerLeg", "$Foot"],
            toe: Some("$Toe"),
            spine: &["L5", "L3", "T12", "T8"],
            neck: &["Neck"],
            collar: Some("$Shoulder"),
            arm: ["$UpperArm", "$ForeArm", "$Hand"],
            t_pose: true,
            ..fam("xsens_mvn")
        },
        Family {
            leg: ["$UpLeg", "$LowLeg", "$Foot"],
            toe: None,
            spine: &["Chest"],
            collar: Some("$Collar"),
            arm: ["$UpArm", "$LowArm", "$Hand"],
            metres_per_unit: 0.0254,
            unit: "inch",
            ..fam("biovision")
        },
        Family {
            leg: ["$Hip", "$Knee", "$Ankle"],
            toe: Some("$Toe"),
            spine: &["Chest", "Chest2", "Chest3", "Chest4"],
            collar: Some("$Collar"),
            arm: ["$Shoulder", "$Elbow", "$Wrist"],
            metres_per_unit: 0.001,
            unit: "mm",
            t_pose: true,
            ..fam("motion_analysis")
        },
        Family {
            spine: &["Ab", "Chest"],
            toe: Some("$Toes"),
            arm: ["$UpArm", "$ForeArm", "$Hand"],
            metres_per_unit: 1.0,
            unit: "m",
            t_pose: true,
            ..fam("optitrack_arena")
        },
        Family {
            spine: &["Spine", "Spine1", "Spine2"],
            end_sites: false,
            ..fam("sfu")
        },
        Family {
            hips: "root",
            leg: ["upperleg01.$", "lowerleg01.$", "foot.$"],
            toe: Some("toe1-1.$"),
            spine: &["spine05", "spine04", "spine03", "spine02", "spine01"],
            neck: &["neck01", "neck02"],
            head: "head",
            collar: Some("clavicle.$"),
            arm: ["upperarm01.$", "lowerarm01.$", "wrist.$"],
            sides: ["L", "R"],
            fingers: Some("finger.$"),
            twist: true,
            face: true,
            metres_per_unit: 0.1,
            unit: "dm",
            up: Up::PosZ,
            ..fam("makehuman")
        },
        Family {
            leg: ["$UpperLeg", "$LowerLeg", "$Foot"],
            toe: Some("$Toes"),
            spine: &["Spine", "Chest", "UpperChest"],
            arm: ["$UpperArm", "$LowerArm", "$Hand"],
            fingers: Some("$IndexProximal"),
            metres_per_unit: 1.0,
            unit: "m",
            t_pose: true,
            ..fam("unity_humanoid")
        },
        Family {
            hips: "SpineBase",
            leg: ["Hip$", "Knee$", "Ankle$"],
            toe: Some("Foot$"),
            spine: &["SpineMid", "SpineShoulder"],
            collar: None,
            arm: ["Shoulder$", "Elbow$", "Wrist$"],
            fingers: Some("HandTip$"),
            end_sites: false,
            ..fam("kinect_v2")
        },
        Family {
            hips: "PELVIS",
            leg: ["HIP_$", "KNEE_$", "ANKLE_$"],
            toe: Some("FOOT_$"),
            spine: &["SPINE_NAVAL", "SPINE_CHEST"],
            neck: &["NECK"],
            head: "HEAD",
            collar: Some("CLAVICLE_$"),
            arm: ["SHOULDER_$", "ELBOW_$", "WRIST_$"],
            sides: ["LEFT", "RIGHT"],
            fingers: Some("HANDTIP_$"),
            face: true,
            end_sites: false,
            metres_per_unit: 0.001,
            unit: "mm",
            up: Up::NegY,
            ..fam("azure_kinect")
        },
        Family {
            hips: "hips",
            leg: ["$_hip", "$_knee", "$_ankle"],
            toe: Some("$_foot_index"),
            spine: &["spine", "chest"],
            neck: &["neck"],
            head: "head",
            collar: None,
            arm: ["$_shoulder", "$_elbow", "$_wrist"],
            sides: ["left", "right"],
            end_sites: false,
            metres_per_unit: 1.0,
            unit: "m",
            up: Up::NegY,
            ..fam("mediapipe")
        },
        Family {
            leg: ["$Thigh", "$Calf", "$Foot"],
            toe: Some("$Toe0"),
            collar: Some("$Clavicle"),
            arm: ["$UpperArm", "$Forearm", "$Hand"],
            sides: ["L_", "R_"],
            fingers: Some("$Finger"),
            twist: true,
            metres_per_unit: 0.835 / 164.5,
            unit: "measured",
            ..fam("mixamo_lr_prefix")
        },
        Family {
            spine: &["Spine"],
            neck: &[],
            end_sites: true,
            ..fam("no_neck")
        },
        Family {
            leg: ["Thigh_$", "Shin_$", "Foot_$"],
            toe: Some("Toe_$"),
            spine: &["Spine", "Chest"],
            collar: Some("Clavicle_$"),
            arm: ["UpperArm_$", "Forearm_$", "Hand_$"],
            sides: ["L", "R"],
            end_sites: false,
            twist: true,
            up: Up::PosZ,
            ..fam("blender_z_up")
        },
    ]
}

fn side_name(pattern: &str, side: &str) -> String {
    pattern.replace('$', side)
}

/// A joint being built: name, parent and global position (metres, standard frame).
struct B {
    names: Vec<String>,
    parents: Vec<Option<usize>>,
    pos: Vec<DVec3>,
    end: Vec<bool>,
}

impl B {
    fn add(&mut self, name: String, parent: Option<usize>, pos: DVec3, end: bool) -> usize {
        self.names.push(name);
        self.parents.push(parent);
        self.pos.push(pos);
        self.end.push(end);
        self.pos.len() - 1
    }

    /// Adds an End Site `<parent>_end` at `pos`.
    fn tip(&mut self, parent: usize, pos: DVec3) {
        let n = format!("{}_end", self.names[parent]);
        self.add(n, Some(parent), pos, true);
    }
}

/// The standard body's rest joints for a family, metres, y up, +x left.
fn build(f: &Family) -> B {
    let mut b = B {
        names: Vec::new(),
        parents: Vec::new(),
        pos: Vec::new(),
        end: Vec::new(),
    };
    let v = DVec3::new;
    let hips = b.add(f.hips.to_string(), None, v(0.0, 0.92, 0.0), false);
    // Legs, left first (+x).
    for (k, s) in f.sides.iter().enumerate() {
        let x = if k == 0 { 1.0 } else { -1.0 };
        let mut parent = hips;
        if let Some(h) = f.hip_helper {
            parent = b.add(side_name(h, s), Some(parent), b.pos[hips], false);
        }
        let hip = v(0.095 * x, 0.90, 0.0);
        let knee = v(0.10 * x, 0.49, 0.02);
        let ankle = v(0.105 * x, 0.07, -0.03);
        let thigh = b.add(side_name(f.leg[0], s), Some(parent), hip, false);
        let mut up = thigh;
        if f.twist {
            up = b.add(
                side_name(f.leg[0], s) + "Twist",
                Some(thigh),
                0.5 * (hip + knee),
                false,
            );
        }
        let shin = b.add(side_name(f.leg[1], s), Some(up), knee, false);
        let foot = b.add(side_name(f.leg[2], s), Some(shin), ankle, false);
        match f.toe {
            Some(t) => {
                let toe = b.add(side_name(t, s), Some(foot), v(0.105 * x, 0.02, 0.10), false);
                if f.end_sites {
                    b.tip(toe, v(0.105 * x, 0.02, 0.16));
                }
            }
            None => {
                if f.end_sites {
                    b.tip(foot, v(0.105 * x, 0.02, 0.12));
                }
            }
        }
    }
    // Spine.
    let n = f.spine.len().max(1) as f64;
    let mut top = hips;
    for (k, s) in f.spine.iter().enumerate() {
        let y = 0.92 + (1.45 - 0.92) * (k as f64 + 1.0) / n;
        top = b.add(s.to_string(), Some(top), v(0.0, y, -0.02), false);
    }
    let chest = top;
    // Arms.
    for (k, s) in f.sides.iter().enumerate() {
        let x = if k == 0 { 1.0 } else { -1.0 };
        let mut parent = chest;
        if let Some(c) = f.collar {
            parent = b.add(
                side_name(c, s),
                Some(parent),
                v(0.03 * x, 1.46, -0.03),
                false,
            );
        }
        let sh = v(0.20 * x, 1.44, -0.03);
        let (el, wr, hd) = if f.t_pose {
            (
                v(0.50 * x, 1.44, -0.03),
                v(0.77 * x, 1.44, -0.03),
                v(0.84 * x, 1.44, -0.03),
            )
        } else {
            (
                v(0.20 * x, 1.14, -0.05),
                v(0.20 * x, 0.87, -0.05),
                v(0.20 * x, 0.80, -0.05),
            )
        };
        let upper = b.add(side_name(f.arm[0], s), Some(parent), sh, false);
        let mut up = upper;
        if f.twist {
            up = b.add(
                side_name(f.arm[0], s) + "Twist",
                Some(upper),
                0.5 * (sh + el),
                false,
            );
        }
        let fore = b.add(side_name(f.arm[1], s), Some(up), el, false);
        let hand = b.add(side_name(f.arm[2], s), Some(fore), wr, false);
        let dir = (hd - wr).normalize();
        match f.fingers {
            Some(pat) => {
                let side_dir = DVec3::Z;
                for fi in 0..5 {
                    let base = wr + dir * 0.035 + side_dir * (0.02 * (fi as f64 - 2.0));
                    let mut par = hand;
                    for seg in 0..3 {
                        let p = base + dir * (0.03 * seg as f64);
                        let name = format!("{}{}_{}", side_name(pat, s), fi + 1, seg + 1);
                        par = b.add(name, Some(par), p, false);
                    }
                    if f.end_sites {
                        let tipp = b.pos[par] + dir * 0.02;
                        b.tip(par, tipp);
                    }
                }
            }
            None => {
                if f.end_sites {
                    b.tip(hand, hd);
                }
            }
        }
    }
    // Neck and head.
    let mut par = chest;
    let nn = f.neck.len();
    for (k, s) in f.neck.iter().enumerate() {
        let y = 1.50 + 0.06 * k as f64 / nn.max(1) as f64;
        par = b.add(s.to_string(), Some(par), v(0.0, y, -0.03), false);
    }
    let head = b.add(f.head.to_string(), Some(par), v(0.0, 1.62, 0.0), false);
    if f.face {
        for (k, s) in f.sides.iter().enumerate() {
            let x = if k == 0 { 1.0 } else { -1.0 };
            b.add(
                side_name("eye_$", s),
                Some(head),
                v(0.03 * x, 1.68, 0.08),
                false,
            );
        }
        b.add("jaw".into(), Some(head), v(0.0, 1.60, 0.06), false);
    }
    if f.end_sites {
        b.tip(head, v(0.0, 1.75, 0.0));
    }
    b
}

/// The standard-frame rest joints turned into a skeleton in the family's unit
/// and axes.
fn to_skeleton(b: &B, q: DQuat, mpu: f64) -> Skeleton {
    let joints = (0..b.pos.len())
        .map(|i| {
            let off = match b.parents[i] {
                Some(p) => b.pos[i] - b.pos[p],
                None => b.pos[i],
            };
            Joint {
                name: b.names[i].clone(),
                parent: b.parents[i],
                offset: q * off / mpu,
                is_end_site: b.end[i],
            }
        })
        .collect();
    Skeleton { joints }
}

/// A standing take of `frames` frames at 30 fps: the body sways, steps in
/// place and swings its arms; `phase` varies it.
fn take_of(b: &B, q: DQuat, mpu: f64, frames: usize, phase: f64) -> Take {
    let sk = to_skeleton(b, q, mpu);
    let n = sk.joints.len();
    let mut rotations = Vec::with_capacity(frames * n);
    let mut translations = Vec::with_capacity(frames * n);
    for f in 0..frames {
        let t = f as f64 / 30.0 + phase;
        for (i, j) in sk.joints.iter().enumerate() {
            let name = &b.names[i];
            let lower = name.to_lowercase();
            let s = (2.0 * t + i as f64 * 0.3).sin();
            // Standard-frame local rotation: a small swing about x for limbs.
            let r_std = if j.is_end_site {
                DQuat::IDENTITY
            } else if i == 0 {
                DQuat::from_rotation_y(0.3 * t.sin())
            } else {
                DQuat::from_rotation_x(0.25 * s) * DQuat::from_rotation_z(0.05 * s)
            };
            let _ = lower;
            rotations.push(q * r_std * q.inverse());
            if i == 0 {
                let root = DVec3::new(0.2 * t.sin(), 0.92 + 0.01 * (3.0 * t).sin(), 0.1 * t);
                translations.push(q * root / mpu);
            } else {
                translations.push(j.offset);
            }
        }
    }
    Take {
        skeleton: sk,
        motion: Motion {
            n_frames: frames,
            n_joints: n,
            rotations,
            translations,
        },
        fps: 30.0,
        metres_per_unit: None,
        format: SourceFormat::Bvh,
        warnings: Vec::new(),
    }
}

/// A take of family `f` (see [`families`]).
pub fn family_take(f: &Family, frames: usize, phase: f64) -> Take {
    take_of(&build(f), f.up.rotation(), f.metres_per_unit, frames, phase)
}

/// Non-human skeletons that must not pass for a human body: name and take (cm, y up).
pub fn non_human_takes(frames: usize) -> Vec<(&'static str, Take)> {
    let v = DVec3::new;
    let mut out = Vec::new();
    // A hand: wrist and five fingers.
    let mut hand = B {
        names: vec![],
        parents: vec![],
        pos: vec![],
        end: vec![],
    };
    let w = hand.add("RightHand".into(), None, v(0.0, 1.0, 0.0), false);
    for fi in 0..5 {
        let mut par = w;
        for seg in 0..3 {
            par = hand.add(
                format!("RightHandFinger{}_{}", fi + 1, seg + 1),
                Some(par),
                v(
                    0.02 * (fi as f64 - 2.0),
                    1.0 - 0.03 * (seg as f64 + 1.0),
                    0.0,
                ),
                false,
            );
        }
        let p = hand.pos[par] - v(0.0, 0.02, 0.0);
        hand.tip(par, p);
    }
    out.push(("hand", take_of(&hand, DQuat::IDENTITY, 0.01, frames, 0.0)));
    // A head with two arms (upper-body capture without legs).
    let mut hh = B {
        names: vec![],
        parents: vec![],
        pos: vec![],
        end: vec![],
    };
    let neck = hh.add("Neck".into(), None, v(0.0, 1.5, 0.0), false);
    let head = hh.add("Head".into(), Some(neck), v(0.0, 1.62, 0.0), false);
    hh.tip(head, v(0.0, 1.75, 0.0));
    for (k, s) in ["Left", "Right"].iter().enumerate() {
        let x = if k == 0 { 1.0 } else { -1.0 };
        let a = hh.add(format!("{s}Arm"), Some(neck), v(0.2 * x, 1.44, 0.0), false);
        let e = hh.add(format!("{s}ForeArm"), Some(a), v(0.2 * x, 1.14, 0.0), false);
        let h = hh.add(format!("{s}Hand"), Some(e), v(0.2 * x, 0.87, 0.0), false);
        hh.tip(h, v(0.2 * x, 0.80, 0.0));
    }
    out.push((
        "head_and_arms",
        take_of(&hh, DQuat::IDENTITY, 0.01, frames, 0.0),
    ));
    // A quadruped: hind legs and tail at the pelvis, a level spine to the
    // shoulders with the front legs, neck and head forward.
    let mut dog = B {
        names: vec![],
        parents: vec![],
        pos: vec![],
        end: vec![],
    };
    let pelvis = dog.add("Hips".into(), None, v(0.0, 0.5, 0.0), false);
    let leg = |d: &mut B, par: usize, s: &str, x: f64, z: f64, tag: &str| {
        let a = d.add(
            format!("{s}{tag}UpLeg"),
            Some(par),
            v(0.08 * x, 0.5, z),
            false,
        );
        let b2 = d.add(
            format!("{s}{tag}Leg"),
            Some(a),
            v(0.08 * x, 0.27, z + 0.02),
            false,
        );
        let c = d.add(
            format!("{s}{tag}Foot"),
            Some(b2),
            v(0.08 * x, 0.05, z),
            false,
        );
        d.tip(c, v(0.08 * x, 0.0, z + 0.06));
    };
    leg(&mut dog, pelvis, "Left", 1.0, 0.0, "Hind");
    leg(&mut dog, pelvis, "Right", -1.0, 0.0, "Hind");
    let tail = dog.add("Tail".into(), Some(pelvis), v(0.0, 0.52, -0.15), false);
    dog.tip(tail, v(0.0, 0.55, -0.45));
    let s1 = dog.add("Spine".into(), Some(pelvis), v(0.0, 0.52, 0.3), false);
    let chest = dog.add("Chest".into(), Some(s1), v(0.0, 0.53, 0.6), false);
    leg(&mut dog, chest, "Left", 1.0, 0.6, "Front");
    leg(&mut dog, chest, "Right", -1.0, 0.6, "Front");
    let n = dog.add("Neck".into(), Some(chest), v(0.0, 0.65, 0.75), false);
    let h = dog.add("Head".into(), Some(n), v(0.0, 0.72, 0.9), false);
    dog.tip(h, v(0.0, 0.72, 1.1));
    out.push((
        "quadruped",
        take_of(&dog, DQuat::IDENTITY, 0.01, frames, 0.0),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_are_well_formed() {
        for f in families() {
            let t = family_take(&f, 3, 0.0);
            for (i, j) in t.skeleton.joints.iter().enumerate() {
                if let Some(p) = j.parent {
                    assert!(p < i, "{}", f.name);
                }
            }
            assert_eq!(t.motion.rotations.len(), 3 * t.skeleton.joints.len());
        }
    }
}
