//! Skeletons and takes as parsed from a file, and forward kinematics.
//!
//! Frames of reference: a [`Take`] is in the file's own units and axes. Every
//! supported format is y-up; the body's left/right is known from joint names
//! (see `body_map`). Forward kinematics ([`fk`]) converts lengths to metres.

pub mod body_map;
pub mod fk;
pub mod names;
pub mod standard_body;
pub mod structural;
pub mod up_axis;

use glam::{DQuat, DVec3};

/// Which file format a take came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceFormat {
    /// Biovision hierarchy.
    Bvh,
    /// Acclaim skeleton + motion (ASF/AMC).
    Amc,
    /// buyofu 6-DOF sensor text format.
    Sensors,
    /// glTF 2.0 (`.gltf`, `.glb`), one take per animation.
    Gltf,
}

impl SourceFormat {
    /// The lower-case name used in the database and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SourceFormat::Bvh => "bvh",
            SourceFormat::Amc => "amc",
            SourceFormat::Sensors => "sensors",
            SourceFormat::Gltf => "gltf",
        }
    }

    /// Parses the stored spelling.
    pub fn from_name(s: &str) -> Option<SourceFormat> {
        match s {
            "bvh" => Some(SourceFormat::Bvh),
            "amc" => Some(SourceFormat::Amc),
            "sensors" => Some(SourceFormat::Sensors),
            "gltf" => Some(SourceFormat::Gltf),
            _ => None,
        }
    }
}

impl std::fmt::Display for SourceFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One joint of a hierarchy, BVH-style: the joint sits at `offset` from its
/// parent (in the parent's local frame, file units); its own local rotation
/// turns the offsets of its children.
///
/// End Sites are joints too (`is_end_site = true`, no channels), so that forward
/// kinematics gives their positions like any other joint's.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name as written in the file (End Sites: `<parent>_end`).
    pub name: String,
    /// Index of the parent joint; `None` for the root. Always smaller than this joint's index.
    pub parent: Option<usize>,
    /// Rest offset from the parent, parent's local frame, file units.
    pub offset: DVec3,
    /// True for a BVH End Site or the tip of an ASF leaf bone.
    pub is_end_site: bool,
}

/// A joint hierarchy in topological order (parents before children).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Skeleton {
    /// Joints, parents first; index 0 is the root.
    pub joints: Vec<Joint>,
}

impl Skeleton {
    /// Index of the first joint whose name equals `name` (exact match).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Indices of the children of joint `i`.
    pub fn children(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(i))
            .map(|(k, _)| k)
    }
}

/// Per-frame local transforms of every joint of a skeleton.
///
/// `rotations[f * n_joints + j]` is joint j's local rotation at frame f (parent
/// frame <- joint frame); `translations[...]` its local translation in the parent's
/// frame, file units (equal to the rest offset unless the file animates it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Motion {
    /// Number of frames.
    pub n_frames: usize,
    /// Number of joints (equals the skeleton's).
    pub n_joints: usize,
    /// Local rotations, frame-major.
    pub rotations: Vec<DQuat>,
    /// Local translations, frame-major, file units.
    pub translations: Vec<DVec3>,
}

/// A parsed take: skeleton, motion and timing, in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Take {
    /// The hierarchy.
    pub skeleton: Skeleton,
    /// The per-frame local transforms.
    pub motion: Motion,
    /// Frames per second.
    pub fps: f64,
    /// Metres per file length unit when the format states it (ASF `:units length`);
    /// `None` when it must be detected (BVH).
    pub metres_per_unit: Option<f64>,
    /// Where the take came from.
    pub format: SourceFormat,
    /// Recoverable defects the reader accepted (e.g. BVH frame rows beyond the
    /// declared count), one message each.
    pub warnings: Vec<String>,
}
