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
//! the direction matters once bones are given standard lengths. Leaf joints
//! without End Sites (many exporters' hands) are continued the same way from
//! the joint itself: a user map's `{ extend = "JOINT" }`, a hand named by its
//! wrist's joint, or the structural mapper.

use super::fk::{GlobalPoses, forward_kinematics};
use super::standard_body::{N_POINTS, Point};
use super::structural::{self, StructuralError};
use super::{Motion, Skeleton, Take};
use glam::DVec3;
use std::collections::BTreeMap;

/// Errors of body mapping.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BodyMapError {
    /// A user map left points unplaced.
    #[error(
        "cannot place these body points in the skeleton (map: {map}): {}; {}; name them in the body-map file (`buyofu body-map FILE.bvh` writes one to edit)",
        missing.join(", "), joint_list(joints)
    )]
    Unmappable {
        /// Name of the map (`user`).
        map: String,
        /// The points it could not place.
        missing: Vec<String>,
        /// Joint names found in the skeleton.
        joints: Vec<String>,
    },
    /// No built-in map matched and the structural mapper found no human body.
    #[error(
        "no human body found in the skeleton: {chain}; {}; if it is a human body, write a map with `buyofu body-map FILE.bvh > map.toml`, edit it and import with --body-map map.toml",
        joint_list(joints)
    )]
    NoBody {
        /// Which chain was not found (a field, not a `source`, so that the
        /// message is printed once in an error chain).
        chain: StructuralError,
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

/// At most this many joint names go into a message.
const JOINTS_SHOWN: usize = 12;

/// `N joints: a, b, c, ...` with at most [`JOINTS_SHOWN`] names.
fn joint_list(joints: &[String]) -> String {
    let shown: Vec<&str> = joints
        .iter()
        .take(JOINTS_SHOWN)
        .map(|s| s.as_str())
        .collect();
    let more = joints.len().saturating_sub(JOINTS_SHOWN);
    format!(
        "{} joints: {}{}",
        joints.len(),
        shown.join(", "),
        if more > 0 {
            format!(", ... ({more} more)")
        } else {
            String::new()
        }
    )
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
    /// Name of the map used (`bandai`, `vicon`, `mixamo`, `buyofu`, `structural` or `user`).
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

/// A TOML basic string for a joint name.
fn toml_string(s: &str) -> String {
    // JSON string escapes (\" \\ \n \t \uXXXX) are valid in TOML basic strings.
    serde_json::Value::String(s.to_string()).to_string()
}

/// `{ extend = "JOINT", metres = M, axis = [x, y, z] }` (axis optional: the
/// joint's own rest offset direction, i.e. along its incoming bone).
fn extend_source(
    skeleton: &Skeleton,
    key: &str,
    t: &toml::Table,
    joint_of: &dyn Fn(&str, &str) -> Result<usize, BodyMapError>,
    bad: &dyn Fn(String) -> BodyMapError,
) -> Result<PointSource, BodyMapError> {
    let joint = t
        .get("extend")
        .and_then(|v| v.as_str())
        .ok_or_else(|| bad(format!("point `{key}`: expected `extend = \"JOINT\"`")))?;
    let j = joint_of(key, joint)?;
    let metres = match t.get("metres") {
        Some(v) => v
            .as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .filter(|m| m.is_finite() && *m >= 0.0 && *m < 10.0)
            .ok_or_else(|| {
                bad(format!(
                    "point `{key}`: `metres` must be a number in [0, 10)"
                ))
            })?,
        None => 0.07,
    };
    let axis = match t.get("axis") {
        Some(v) => {
            let a = v
                .as_array()
                .filter(|a| a.len() == 3)
                .ok_or_else(|| bad(format!("point `{key}`: `axis` must be [x, y, z]")))?;
            let mut c = [0.0; 3];
            for (k, x) in a.iter().enumerate() {
                c[k] = x
                    .as_float()
                    .or_else(|| x.as_integer().map(|i| i as f64))
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(format!("point `{key}`: `axis` must hold numbers")))?;
            }
            DVec3::from_array(c)
        }
        None => skeleton.joints[j].offset,
    };
    let axis = axis.normalize_or_zero();
    if axis == DVec3::ZERO {
        return Err(bad(format!(
            "point `{key}`: joint `{joint}` has a zero offset; give `axis = [x, y, z]`"
        )));
    }
    for k in t.keys() {
        if !matches!(k.as_str(), "extend" | "metres" | "axis") {
            return Err(bad(format!(
                "point `{key}`: unknown key `{k}` (expected extend, metres, axis)"
            )));
        }
    }
    Ok(PointSource::Extrapolate {
        joint: j,
        axis,
        length_m: metres,
    })
}

/// End points and the joint point they continue: a hand, head top or toe named
/// by the same joint as its wrist, head or ankle would make a zero-length bone.
const END_POINTS: [(Point, Point); 5] = [
    (Point::HeadTop, Point::Head),
    (Point::RHand, Point::RWrist),
    (Point::LHand, Point::LWrist),
    (Point::RToe, Point::RAnkle),
    (Point::LToe, Point::LAnkle),
];

/// Turns an end point placed on the same joint as its base point (a leaf hand
/// joint without an End Site named as both `l_wrist` and `l_hand`) into an
/// extrapolation along that joint's incoming bone, as for zero-length End Sites
/// ([`source_for`]): 0.07 m for a hand, 0.10 m for the head top. A toe cannot be
/// continued along the shin (it points forward), so there the map must say how.
fn extend_collapsed_ends(skeleton: &Skeleton, sources: &mut [PointSource]) -> Result<(), String> {
    for (end, base) in END_POINTS {
        let (PointSource::Joint(e), PointSource::Joint(b)) =
            (sources[end.index()], sources[base.index()])
        else {
            continue;
        };
        if e != b {
            continue;
        }
        let joint = &skeleton.joints[e];
        let axis = joint.offset.normalize_or_zero();
        if matches!(end, Point::RToe | Point::LToe) || axis == DVec3::ZERO {
            return Err(format!(
                "point `{}` names joint `{}`, the same as `{}` (a zero-length bone); give `{} = {{ extend = \"{}\", metres = M, axis = [x, y, z] }}` (axis in the joint's rest frame)",
                end.name(),
                joint.name,
                base.name(),
                end.name(),
                joint.name
            ));
        }
        sources[end.index()] = PointSource::Extrapolate {
            joint: e,
            axis,
            length_m: extrapolation_length(end),
        };
    }
    Ok(())
}

/// The first built-in map that places every point.
fn built_in_full(skeleton: &Skeleton, index: &BTreeMap<String, usize>) -> Option<BodyMap> {
    BUILT_IN.iter().find_map(|map| {
        let (sources, placed) = apply_map(skeleton, index, map);
        if placed != N_POINTS {
            return None;
        }
        let sources: Vec<PointSource> = sources.into_iter().flatten().collect();
        Some(BodyMap {
            name: map.name.to_string(),
            sources: sources.try_into().ok()?,
        })
    })
}

/// The built-in map placing the most points (for a partial `body-map` guess).
fn built_in_best(
    skeleton: &Skeleton,
    index: &BTreeMap<String, usize>,
) -> (&'static str, Vec<Option<PointSource>>) {
    BUILT_IN
        .iter()
        .map(|m| {
            let (s, n) = apply_map(skeleton, index, m);
            (m.name, s, n)
        })
        .max_by_key(|t| t.2)
        .map(|(n, s, _)| (n, s))
        .unwrap_or(("none", vec![None; N_POINTS]))
}

fn joint_names(skeleton: &Skeleton) -> Vec<String> {
    skeleton.joints.iter().map(|j| j.name.clone()).collect()
}

impl BodyMap {
    /// Finds every point: the built-in maps first (the first that places all of
    /// them wins: fast, tested paths for known skeletons), else the structural
    /// mapper (`structural`), which needs no names.
    pub fn detect(skeleton: &Skeleton) -> Result<BodyMap, BodyMapError> {
        let index = name_index(skeleton);
        if let Some(m) = built_in_full(skeleton, &index) {
            return Ok(m);
        }
        match structural::map_structure(skeleton) {
            Ok(sources) => Ok(BodyMap {
                name: "structural".into(),
                sources,
            }),
            Err(chain) => Err(BodyMapError::NoBody {
                chain,
                joints: joint_names(skeleton),
            }),
        }
    }

    /// [`BodyMap::detect`], and when the rest pose shows no body (rigs whose
    /// zero-rotation pose is no posture), the structural mapper on frames of the
    /// take (the first, then 47 more spread over it: in a run the legs are
    /// parallel enough only between strides). The rest pose's error is returned when no
    /// frame shows a body either.
    pub fn detect_in_take(take: &Take) -> Result<BodyMap, BodyMapError> {
        let first = match BodyMap::detect(&take.skeleton) {
            Ok(m) => return Ok(m),
            Err(e) => e,
        };
        let m = &take.motion;
        let nj = take.skeleton.joints.len();
        if m.n_joints != nj || m.rotations.len() < m.n_frames * nj {
            return Err(first);
        }
        // The first frame, then 47 more spread over the take.
        let mut frames: Vec<usize> = (0..48).map(|k| k * m.n_frames / 48).collect();
        frames.dedup();
        for f in frames.into_iter().filter(|&f| f < m.n_frames) {
            let one = Motion {
                n_frames: 1,
                n_joints: nj,
                rotations: m.rotations[f * nj..(f + 1) * nj].to_vec(),
                translations: m.translations[f * nj..(f + 1) * nj].to_vec(),
            };
            let poses = forward_kinematics(&take.skeleton, &one, 1.0);
            if let Ok(sources) =
                structural::map_posed(&take.skeleton, poses.positions, poses.orientations)
            {
                return Ok(BodyMap {
                    name: "structural".into(),
                    sources,
                });
            }
        }
        Err(first)
    }

    /// A map from a user TOML file: a `[points]` table naming a joint for each
    /// point, e.g. `waist = "pelvis"`, `head_top = "head_end"`, or an
    /// extrapolation from a leaf joint, `l_hand = { extend = "LeftHand", metres =
    /// 0.07 }` (along the joint's own rest offset, i.e. its incoming bone, or
    /// along `axis = [x, y, z]` in the joint's rest frame). A hand or head top
    /// named by the same joint as its wrist or head (a leaf joint without an End
    /// Site) is extended that way by itself. Points left out are
    /// taken from the detected map ([`BodyMap::detect`]) when there is one.
    pub fn from_toml(skeleton: &Skeleton, text: &str, file: &str) -> Result<BodyMap, BodyMapError> {
        Self::from_toml_with(skeleton, text, file, &|| BodyMap::detect(skeleton).ok())
    }

    /// [`BodyMap::from_toml`] for a take: points left out come from
    /// [`BodyMap::detect_in_take`].
    pub fn from_toml_in_take(take: &Take, text: &str, file: &str) -> Result<BodyMap, BodyMapError> {
        Self::from_toml_with(&take.skeleton, text, file, &|| {
            BodyMap::detect_in_take(take).ok()
        })
    }

    fn from_toml_with(
        skeleton: &Skeleton,
        text: &str,
        file: &str,
        detected: &dyn Fn() -> Option<BodyMap>,
    ) -> Result<BodyMap, BodyMapError> {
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
        let joint_of = |key: &str, joint: &str| {
            index.get(&fold_name(joint)).copied().ok_or_else(|| {
                bad(format!(
                    "point `{key}`: no joint named `{joint}` in the skeleton"
                ))
            })
        };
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
            let source = match v {
                toml::Value::String(joint) => source_for(skeleton, p, joint_of(key, joint)?),
                toml::Value::Table(t) => extend_source(skeleton, key, t, &joint_of, &bad)?,
                _ => {
                    return Err(bad(format!(
                        "point `{key}`: expected a joint name string or {{ extend = \"JOINT\", metres = M }}"
                    )));
                }
            };
            chosen[p.index()] = Some(source);
        }
        let fallback: Option<BodyMap> = if chosen.iter().any(|c| c.is_none()) {
            detected()
        } else {
            None
        };
        let mut missing = Vec::new();
        for (i, slot) in chosen.iter_mut().enumerate() {
            if slot.is_none() {
                *slot = fallback.as_ref().map(|m| m.sources[i]);
            }
            if slot.is_none() {
                missing.push(Point::ALL[i].name().to_string());
            }
        }
        if !missing.is_empty() {
            return Err(BodyMapError::Unmappable {
                map: "user".into(),
                missing,
                joints: joint_names(skeleton),
            });
        }
        let mut sources: Vec<PointSource> = chosen.into_iter().flatten().collect();
        extend_collapsed_ends(skeleton, &mut sources).map_err(bad)?;
        Ok(BodyMap {
            name: "user".into(),
            sources: sources
                .try_into()
                .map_err(|_| bad("internal: point count".into()))?,
        })
    }

    /// A ready-to-edit TOML body map for `skeleton`: the detected map's choices,
    /// or, when none is found, the best built-in map's partial guesses with the
    /// unplaced points marked `UNPLACED` and the reason given.
    pub fn guess_toml(take: &Take, file: &str) -> String {
        let skeleton = &take.skeleton;
        use std::fmt::Write as _;
        let mut out = String::new();
        let _ = writeln!(out, "# buyofu body map for {file}");
        let _ = writeln!(
            out,
            "# Each point names a joint, or extends a leaf joint along its incoming bone:"
        );
        let _ = writeln!(
            out,
            "#   l_hand = {{ extend = \"LeftHand\", metres = 0.07 }}   (optional axis = [x, y, z])"
        );
        let _ = writeln!(out, "# Use with: buyofu import --body-map THIS.toml {file}");
        let (how, sources): (String, Vec<Option<PointSource>>) = match BodyMap::detect_in_take(take)
        {
            Ok(m) => (
                format!("every point placed by the `{}` map", m.name),
                m.sources.iter().map(|s| Some(*s)).collect(),
            ),
            Err(e) => {
                let index = name_index(skeleton);
                let (name, s) = built_in_best(skeleton, &index);
                let why = match &e {
                    BodyMapError::NoBody { chain, .. } => chain.to_string(),
                    other => other.to_string(),
                };
                (
                    format!("structural mapper: {why}; guesses from the `{name}` map"),
                    s,
                )
            }
        };
        let _ = writeln!(out, "# Guess: {how}.");
        let _ = writeln!(out, "\n[points]");
        for (p, s) in Point::ALL.iter().zip(sources.iter()) {
            let name = |j: usize| toml_string(&skeleton.joints[j].name);
            match s {
                Some(PointSource::Joint(j)) => {
                    let _ = writeln!(out, "{} = {}", p.name(), name(*j));
                }
                Some(PointSource::Extrapolate {
                    joint,
                    axis,
                    length_m,
                }) => {
                    let own = skeleton.joints[*joint].offset.normalize_or_zero();
                    let axis_text = if (own - *axis).length() < 1e-6 {
                        String::new()
                    } else {
                        format!(", axis = [{:.4}, {:.4}, {:.4}]", axis.x, axis.y, axis.z)
                    };
                    let _ = writeln!(
                        out,
                        "{} = {{ extend = {}, metres = {length_m}{axis_text} }}",
                        p.name(),
                        name(*joint)
                    );
                }
                None => {
                    let _ = writeln!(out, "# {} = \"\"   # UNPLACED: name a joint", p.name());
                }
            }
        }
        out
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
        assert!(err.contains("no human body found"), "{err}");
        assert!(err.contains("Spine") && err.contains("body-map"), "{err}");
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

    /// A map naming every point, `l_hand` and `r_hand` on their wrist joints.
    fn map_with(hand_l: &str, toe_l: &str) -> String {
        let mut t = String::from("[points]\n");
        for (k, p) in Point::ALL.iter().enumerate() {
            let j = match *p {
                Point::LHand => hand_l.to_string(),
                Point::LToe => toe_l.to_string(),
                Point::RHand => format!("j{}", Point::RWrist.index()),
                _ => format!("j{k}"),
            };
            t.push_str(&format!("{} = \"{j}\"\n", p.name()));
        }
        t
    }

    #[test]
    fn user_map_hand_named_as_its_wrist_joint_extends_along_the_forearm() {
        let names: Vec<String> = (0..N_POINTS).map(|k| format!("j{k}")).collect();
        let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        let sk = named(&refs);
        let lw = format!("j{}", Point::LWrist.index());
        let lt = format!("j{}", Point::LToe.index());
        let m = BodyMap::from_toml(&sk, &map_with(&lw, &lt), "map.toml").unwrap();
        for (hand, wrist) in [(Point::LHand, Point::LWrist), (Point::RHand, Point::RWrist)] {
            assert_eq!(
                m.sources[hand.index()],
                PointSource::Extrapolate {
                    joint: wrist.index(),
                    axis: DVec3::X,
                    length_m: 0.07
                },
                "{hand:?}"
            );
        }
        assert_eq!(
            m.sources[Point::LToe.index()],
            PointSource::Joint(Point::LToe.index())
        );
        // A toe on its ankle joint cannot follow the shin: the message says how.
        let la = format!("j{}", Point::LAnkle.index());
        let err = BodyMap::from_toml(&sk, &map_with(&lw, &la), "map.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("map.toml") && err.contains("l_toe") && err.contains("axis"),
            "{err}"
        );
    }
}
