//! Finding the paper's body points in a skeleton.
//!
//! Built-in maps cover the Bandai Namco skeleton, the VICON/CMU/HDM05 ASF skeleton
//! (as converted by `formats::asf`: one joint per bone, at the bone's start) and
//! Mixamo names. Names are compared after folding: lower case, any prefix up to a
//! `:` removed (`mixamorig:Hips`), and `_`, `-`, `.` and spaces dropped.
//!
//! A point whose joint is an End Site with a zero offset (the Bandai hand, head
//! and toe ends) is extrapolated: it continues the incoming bone of its parent
//! joint along that joint's own axis, `p = p_parent + G_parent * dir(t_parent) * len`,
//! with `len` 0.10 m for the head top, 0.07 m for a hand and 0.10 m otherwise. Only
//! the direction matters once bones are given standard lengths.

use super::Skeleton;
use super::fk::GlobalPoses;
use super::standard_body::{N_POINTS, Point};
use glam::DVec3;
use std::collections::BTreeMap;

/// Errors of body mapping.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BodyMapError {
    /// No built-in map placed every point.
    #[error(
        "cannot place these body points in the skeleton (best built-in map: {map}): {}; joints in the file: {}; give a body-map file (--body-map) that names them",
        missing.join(", "), joints.join(", ")
    )]
    Unmappable {
        /// Name of the built-in map that placed most points.
        map: String,
        /// The points it could not place.
        missing: Vec<String>,
        /// Joint names found in the skeleton.
        joints: Vec<String>,
    },
    /// A user map file could not be read or parsed.
    #[error("body map {file}: {message}")]
    BadMapFile {
        /// The file.
        file: String,
        /// What went wrong (with line where known).
        message: String,
    },
}

/// Where a point's position comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointSource {
    /// The global position of this joint.
    Joint(usize),
    /// Extrapolated from joint `joint`: `p_joint + G_joint * axis * length_m`, where
    /// `axis` is the unit direction of that joint's own rest offset (from its parent).
    Extrapolate {
        /// The joint to extrapolate from.
        joint: usize,
        /// Unit axis in the joint's local frame.
        axis: DVec3,
        /// Distance, metres.
        length_m: f64,
    },
}

/// A complete placement of every [`Point`] in one skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyMap {
    /// Name of the map used (`bandai`, `vicon`, `mixamo`, or `user`).
    pub name: String,
    /// One source per point, in [`Point::ALL`] order.
    pub sources: [PointSource; N_POINTS],
}

/// A named map: candidate joint names per point.
struct NamedMap {
    name: &'static str,
    candidates: fn(Point) -> &'static [&'static str],
}

fn bandai(p: Point) -> &'static [&'static str] {
    use Point::*;
    match p {
        Waist => &["hips"],
        NeckBase => &["neck"],
        Head => &["head"],
        HeadTop => &["headend", "headtop", "headtopend"],
        RShoulder => &["upperarmr"],
        RElbow => &["lowerarmr"],
        RWrist => &["handr"],
        RHand => &["handrend"],
        LShoulder => &["upperarml"],
        LElbow => &["lowerarml"],
        LWrist => &["handl"],
        LHand => &["handlend"],
        RHip => &["upperlegr"],
        RKnee => &["lowerlegr"],
        RAnkle => &["footr"],
        RToe => &["toesr", "toesrend"],
        LHip => &["upperlegl"],
        LKnee => &["lowerlegl"],
        LAnkle => &["footl"],
        LToe => &["toesl", "toeslend"],
    }
}

fn vicon(p: Point) -> &'static [&'static str] {
    use Point::*;
    match p {
        Waist => &["root"],
        NeckBase => &["lowerneck"],
        Head => &["head"],
        HeadTop => &["headend"],
        RShoulder => &["rhumerus"],
        RElbow => &["rradius"],
        RWrist => &["rwrist"],
        RHand => &["rhand", "rwristend"],
        LShoulder => &["lhumerus"],
        LElbow => &["lradius"],
        LWrist => &["lwrist"],
        LHand => &["lhand", "lwristend"],
        RHip => &["rfemur"],
        RKnee => &["rtibia"],
        RAnkle => &["rfoot"],
        RToe => &["rtoes", "rfootend"],
        LHip => &["lfemur"],
        LKnee => &["ltibia"],
        LAnkle => &["lfoot"],
        LToe => &["ltoes", "lfootend"],
    }
}

fn mixamo(p: Point) -> &'static [&'static str] {
    use Point::*;
    match p {
        Waist => &["hips"],
        NeckBase => &["neck"],
        Head => &["head"],
        HeadTop => &["headtopend", "headend", "headtop"],
        RShoulder => &["rightarm"],
        RElbow => &["rightforearm"],
        RWrist => &["righthand"],
        RHand => &["righthandmiddle1", "righthandend"],
        LShoulder => &["leftarm"],
        LElbow => &["leftforearm"],
        LWrist => &["lefthand"],
        LHand => &["lefthandmiddle1", "lefthandend"],
        RHip => &["rightupleg"],
        RKnee => &["rightleg"],
        RAnkle => &["rightfoot"],
        RToe => &["righttoebase", "righttoeend", "rightfootend"],
        LHip => &["leftupleg"],
        LKnee => &["leftleg"],
        LAnkle => &["leftfoot"],
        LToe => &["lefttoebase", "lefttoeend", "leftfootend"],
    }
}

/// buyofu's own standard skeleton (written by `buyofu export`): joints named as
/// the points; leaf points are End Sites of their bone joints.
fn buyofu_map(p: Point) -> &'static [&'static str] {
    use Point::*;
    match p {
        Waist => &["waist"],
        NeckBase => &["neckbase"],
        Head => &["head"],
        HeadTop => &["headtop", "headtoheadtopend"],
        RShoulder => &["rshoulder"],
        RElbow => &["relbow"],
        RWrist => &["rwrist"],
        RHand => &["rhand", "rwristtorhandend"],
        LShoulder => &["lshoulder"],
        LElbow => &["lelbow"],
        LWrist => &["lwrist"],
        LHand => &["lhand", "lwristtolhandend"],
        RHip => &["rhip"],
        RKnee => &["rknee"],
        RAnkle => &["rankle"],
        RToe => &["rtoe", "rankletortoeend"],
        LHip => &["lhip"],
        LKnee => &["lknee"],
        LAnkle => &["lankle"],
        LToe => &["ltoe", "lankletoltoeend"],
    }
}

const BUILT_IN: [NamedMap; 4] = [
    NamedMap {
        name: "bandai",
        candidates: bandai,
    },
    NamedMap {
        name: "vicon",
        candidates: vicon,
    },
    NamedMap {
        name: "mixamo",
        candidates: mixamo,
    },
    NamedMap {
        name: "buyofu",
        candidates: buyofu_map,
    },
];

/// Folds a joint name for matching: lower case, prefix up to `:` dropped,
/// separators removed.
pub fn fold_name(name: &str) -> String {
    let tail = name.rsplit(':').next().unwrap_or(name);
    tail.chars()
        .filter(|c| !matches!(c, '_' | '-' | '.' | ' '))
        .flat_map(|c| c.to_lowercase())
        .collect()
}

fn extrapolation_length(p: Point) -> f64 {
    match p {
        Point::HeadTop => 0.10,
        Point::RHand | Point::LHand => 0.07,
        _ => 0.10,
    }
}

/// Decides a point's source given the joint index the map found for it.
fn source_for(skeleton: &Skeleton, p: Point, j: usize) -> PointSource {
    let joint = &skeleton.joints[j];
    if joint.offset.length() > 1e-9 {
        return PointSource::Joint(j);
    }
    // A zero-length bone: extrapolate from the parent along the parent's own axis.
    match joint.parent {
        Some(pj) => {
            let axis = skeleton.joints[pj].offset.normalize_or_zero();
            if axis == DVec3::ZERO {
                PointSource::Joint(j)
            } else {
                PointSource::Extrapolate {
                    joint: pj,
                    axis,
                    length_m: extrapolation_length(p),
                }
            }
        }
        None => PointSource::Joint(j),
    }
}

fn apply_map(
    skeleton: &Skeleton,
    index: &BTreeMap<String, usize>,
    map: &NamedMap,
) -> (Vec<Option<PointSource>>, usize) {
    let mut placed = 0;
    let sources: Vec<Option<PointSource>> = Point::ALL
        .iter()
        .map(|&p| {
            let found = (map.candidates)(p)
                .iter()
                .find_map(|c| index.get(*c).copied());
            if found.is_some() {
                placed += 1;
            }
            found.map(|j| source_for(skeleton, p, j))
        })
        .collect();
    (sources, placed)
}

fn name_index(skeleton: &Skeleton) -> BTreeMap<String, usize> {
    let mut index = BTreeMap::new();
    for (i, j) in skeleton.joints.iter().enumerate() {
        index.entry(fold_name(&j.name)).or_insert(i);
    }
    index
}

impl BodyMap {
    /// Finds every point with the built-in maps; the first map that places all of
    /// them wins.
    pub fn detect(skeleton: &Skeleton) -> Result<BodyMap, BodyMapError> {
        let index = name_index(skeleton);
        let mut best: Option<(&str, Vec<Option<PointSource>>, usize)> = None;
        for map in &BUILT_IN {
            let (sources, placed) = apply_map(skeleton, &index, map);
            if placed == N_POINTS {
                let sources: Vec<PointSource> = sources.into_iter().flatten().collect();
                return Ok(BodyMap {
                    name: map.name.to_string(),
                    sources: sources.try_into().expect("all placed"),
                });
            }
            if best.as_ref().is_none_or(|b| placed > b.2) {
                best = Some((map.name, sources, placed));
            }
        }
        let (name, sources, _) = best.expect("at least one built-in map");
        Err(BodyMapError::Unmappable {
            map: name.to_string(),
            missing: Point::ALL
                .iter()
                .zip(sources.iter())
                .filter(|(_, s)| s.is_none())
                .map(|(p, _)| p.name().to_string())
                .collect(),
            joints: skeleton.joints.iter().map(|j| j.name.clone()).collect(),
        })
    }

    /// A map from a user TOML file: a `[points]` table naming a joint for each
    /// point, e.g. `waist = "pelvis"`, `head_top = "head_end"`. Points left out
    /// fall back to the built-in maps.
    pub fn from_toml(skeleton: &Skeleton, text: &str, file: &str) -> Result<BodyMap, BodyMapError> {
        let bad = |message: String| BodyMapError::BadMapFile {
            file: file.to_string(),
            message,
        };
        let value: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| bad(e.to_string()))?;
        let points = value
            .get("points")
            .and_then(|v| v.as_table())
            .ok_or_else(|| bad("expected a [points] table".into()))?;
        let index = name_index(skeleton);
        let mut chosen: Vec<Option<PointSource>> = vec![None; N_POINTS];
        for (key, v) in points {
            let p = Point::from_name(key).ok_or_else(|| {
                bad(format!(
                    "unknown point `{key}`; expected one of {}",
                    Point::ALL
                        .iter()
                        .map(|p| p.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let joint = v
                .as_str()
                .ok_or_else(|| bad(format!("point `{key}`: expected a joint name string")))?;
            let j = index.get(&fold_name(joint)).copied().ok_or_else(|| {
                bad(format!(
                    "point `{key}`: no joint named `{joint}` in the skeleton"
                ))
            })?;
            chosen[p.index()] = Some(source_for(skeleton, p, j));
        }
        // Fill the rest from the best built-in map.
        let fallback = BUILT_IN
            .iter()
            .map(|m| apply_map(skeleton, &index, m))
            .max_by_key(|(_, n)| *n)
            .map(|(s, _)| s)
            .unwrap_or_else(|| vec![None; N_POINTS]);
        let mut missing = Vec::new();
        for (i, slot) in chosen.iter_mut().enumerate() {
            if slot.is_none() {
                *slot = fallback[i];
            }
            if slot.is_none() {
                missing.push(Point::ALL[i].name().to_string());
            }
        }
        if !missing.is_empty() {
            return Err(BodyMapError::Unmappable {
                map: "user".into(),
                missing,
                joints: skeleton.joints.iter().map(|j| j.name.clone()).collect(),
            });
        }
        let sources: Vec<PointSource> = chosen.into_iter().flatten().collect();
        Ok(BodyMap {
            name: "user".into(),
            sources: sources.try_into().expect("all placed"),
        })
    }

    /// Positions of every point at frame `f`, metres, world frame.
    pub fn points_at(&self, poses: &GlobalPoses, f: usize) -> [DVec3; N_POINTS] {
        let mut out = [DVec3::ZERO; N_POINTS];
        for (o, s) in out.iter_mut().zip(self.sources.iter()) {
            *o = match *s {
                PointSource::Joint(j) => poses.position(f, j),
                PointSource::Extrapolate {
                    joint,
                    axis,
                    length_m,
                } => poses.position(f, joint) + poses.orientation(f, joint) * axis * length_m,
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn named(names: &[&str]) -> Skeleton {
        Skeleton {
            joints: names
                .iter()
                .enumerate()
                .map(|(i, n)| Joint {
                    name: n.to_string(),
                    parent: if i == 0 { None } else { Some(i - 1) },
                    offset: DVec3::X,
                    is_end_site: false,
                })
                .collect(),
        }
    }

    #[test]
    fn folds_mixamo_prefix() {
        assert_eq!(fold_name("mixamorig:LeftUpLeg"), "leftupleg");
        assert_eq!(fold_name("UpperArm_L"), "upperarml");
    }

    #[test]
    fn unmappable_lists_missing_points() {
        let sk = named(&["Hips", "Spine", "Head"]);
        let err = BodyMap::detect(&sk).unwrap_err().to_string();
        assert!(err.contains("l_knee") && err.contains("r_wrist"), "{err}");
        assert!(err.contains("Spine"), "{err}");
    }

    #[test]
    fn mixamo_names_map() {
        let names = [
            "mixamorig:Hips",
            "mixamorig:Neck",
            "mixamorig:Head",
            "mixamorig:HeadTop_End",
            "mixamorig:RightArm",
            "mixamorig:RightForeArm",
            "mixamorig:RightHand",
            "mixamorig:RightHandMiddle1",
            "mixamorig:LeftArm",
            "mixamorig:LeftForeArm",
            "mixamorig:LeftHand",
            "mixamorig:LeftHandMiddle1",
            "mixamorig:RightUpLeg",
            "mixamorig:RightLeg",
            "mixamorig:RightFoot",
            "mixamorig:RightToeBase",
            "mixamorig:LeftUpLeg",
            "mixamorig:LeftLeg",
            "mixamorig:LeftFoot",
            "mixamorig:LeftToeBase",
        ];
        let m = BodyMap::detect(&named(&names)).unwrap();
        assert_eq!(m.name, "mixamo");
        assert_eq!(m.sources[Point::LToe.index()], PointSource::Joint(19));
    }

    #[test]
    fn user_map_names_joints() {
        let sk = named(&["pelvis", "a", "b"]);
        let err = BodyMap::from_toml(&sk, "[points]\nwaist = \"pelvis\"\n", "map.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("neck_base"), "{err}");
        let err = BodyMap::from_toml(&sk, "[points]\nwaste = \"pelvis\"\n", "map.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown point `waste`"), "{err}");
    }
}
