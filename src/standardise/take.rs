//! From a parsed [`Take`] to a [`StandardisedTake`].

use super::{scale, units};
use crate::skeleton::body_map::{BodyMap, BodyMapError};
use crate::skeleton::fk::forward_kinematics;
use crate::skeleton::standard_body::{N_POINTS, Point};
use crate::skeleton::up_axis::{self, SignedAxis};
use crate::skeleton::{Motion, Take};
use glam::{DQuat, DVec3};

/// Checked options of standardisation.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardiseParams {
    /// Rebuild the body with the standard bone lengths (default: true).
    pub scale: bool,
    /// Metres per file unit; `None` (default) uses the file's own unit (ASF) or
    /// detects it from the leg length (BVH, see `units`).
    pub metres_per_unit: Option<f64>,
    /// The file's up axis; `None` (default) detects it from the rest pose and
    /// the take (see `skeleton::up_axis`).
    pub up: Option<SignedAxis>,
}

impl Default for StandardiseParams {
    fn default() -> Self {
        StandardiseParams {
            scale: true,
            metres_per_unit: None,
            up: None,
        }
    }
}

/// Errors of standardisation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StandardiseError {
    /// The skeleton's joints could not be mapped to the body points.
    #[error(transparent)]
    BodyMap(#[from] BodyMapError),
    /// The take has no frames.
    #[error("the take has no frames")]
    Empty,
    /// Forward kinematics produced a non-finite position.
    #[error("frame {frame}: forward kinematics gave a non-finite position for {point}")]
    NonFinite {
        /// Frame index, 0-based.
        frame: usize,
        /// Body point.
        point: &'static str,
    },
    /// The points are finite but physically absurd.
    #[error(transparent)]
    Implausible(#[from] super::plausible::Implausible),
    /// The motion arrays do not match the skeleton.
    #[error("motion has {found} values per frame, skeleton has {expected} joints")]
    Shape {
        /// Joints in the skeleton.
        expected: usize,
        /// Joints in the motion.
        found: usize,
    },
}

/// A take on the standard body: the 20 [`Point`]s per frame.
///
/// Positions are metres in the world frame turned y up (see `up_axis`), after scale
/// standardisation when it was on. Facing is not normalised here.
#[derive(Debug, Clone, PartialEq)]
pub struct StandardisedTake {
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub n_frames: usize,
    /// `points[f * N_POINTS + p]`, metres.
    pub points: Vec<[f32; 3]>,
    /// The skeleton's own rest pose on the same body (points at the rest pose,
    /// waist at the origin), for the "own rest directions" option.
    pub rest: Vec<[f32; 3]>,
    /// The performer's own median leg length, metres.
    pub own_leg_m: f64,
    /// Metres per file unit that was used.
    pub metres_per_unit: f64,
    /// Which body map placed the points.
    pub body_map: String,
    /// The file's up axis that was turned to +y (`+y`, `+z`, `-y`, ...).
    pub up_axis: String,
    /// Name of the length unit (`cm`, `inch`, `cmu`, ..., `measured`, `declared`).
    pub units: String,
    /// Things the user should know (disagreeing up-axis evidence, ...).
    pub warnings: Vec<String>,
}

impl StandardisedTake {
    /// Position of point `p` at frame `f`, metres.
    #[inline]
    pub fn point(&self, f: usize, p: Point) -> DVec3 {
        let v = self.points[f * N_POINTS + p.index()];
        DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
    }

    /// Duration in seconds (frames - 1) / fps.
    pub fn duration_s(&self) -> f64 {
        if self.n_frames > 1 {
            (self.n_frames - 1) as f64 / self.fps
        } else {
            0.0
        }
    }
}

fn to_f32(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Standardises a take with the built-in body maps (or `map` when given).
pub fn standardise(
    take: &Take,
    params: &StandardiseParams,
    map: Option<&BodyMap>,
) -> Result<StandardisedTake, StandardiseError> {
    let m = &take.motion;
    if m.n_frames == 0 {
        return Err(StandardiseError::Empty);
    }
    let nj = take.skeleton.joints.len();
    if m.n_joints != nj
        || m.rotations.len() != m.n_frames * nj
        || m.translations.len() != m.n_frames * nj
    {
        return Err(StandardiseError::Shape {
            expected: nj,
            found: m.n_joints,
        });
    }
    let detected;
    let map = match map {
        Some(m) => m,
        None => {
            detected = BodyMap::detect_in_take(take)?;
            &detected
        }
    };
    // Rest pose, in file units, to measure the leg and find the unit.
    let rest_motion = Motion {
        n_frames: 1,
        n_joints: nj,
        rotations: vec![DQuat::IDENTITY; nj],
        translations: take.skeleton.joints.iter().map(|j| j.offset).collect(),
    };
    let rest_raw = map.points_at(&forward_kinematics(&take.skeleton, &rest_motion, 1.0), 0);
    let (mpu, unit_name) = match params.metres_per_unit.or(take.metres_per_unit) {
        Some(m) => (m, units::name_of(m, "declared")),
        None => {
            let d = units::detect_unit(scale::leg_length(&rest_raw));
            (d.metres_per_unit, d.name)
        }
    };
    let poses = forward_kinematics(&take.skeleton, m, mpu);
    let mut raw: Vec<[DVec3; N_POINTS]> =
        (0..m.n_frames).map(|f| map.points_at(&poses, f)).collect();
    let mut warnings = take.warnings.clone();
    let up = match params.up {
        Some(a) => a,
        None => {
            let u = up_axis::detect(&rest_raw, &raw);
            warnings.extend(u.warning);
            u.axis
        }
    };
    let turn = up.to_y_up();
    if up != SignedAxis::PosY {
        for pts in raw.iter_mut() {
            for p in pts.iter_mut() {
                *p = turn * *p;
            }
        }
    }
    let rest_m = rest_raw.map(|p| turn * ((p - rest_raw[Point::Waist.index()]) * mpu));
    let mut out = standardise_points(&raw, &rest_m, take.fps, mpu, &map.name, params)?;
    out.up_axis = up.name().to_string();
    out.units = unit_name.to_string();
    out.warnings = warnings;
    Ok(out)
}

/// Standardises body points that are already in metres in a y-up world frame
/// (from forward kinematics, or joint centres estimated from sensors).
/// `rest` is the body's own rest pose (waist at the origin), for the "own rest
/// directions" feature option.
pub fn standardise_points(
    raw: &[[DVec3; N_POINTS]],
    rest: &[DVec3; N_POINTS],
    fps: f64,
    metres_per_unit: f64,
    body_map: &str,
    params: &StandardiseParams,
) -> Result<StandardisedTake, StandardiseError> {
    if raw.is_empty() {
        return Err(StandardiseError::Empty);
    }
    let mut legs = Vec::with_capacity(raw.len());
    for (f, pts) in raw.iter().enumerate() {
        if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
            return Err(StandardiseError::NonFinite {
                frame: f,
                point: Point::ALL[i].name(),
            });
        }
        super::plausible::check_frame(f, pts)?;
        legs.push(scale::leg_length(pts));
    }
    legs.sort_by(|a, b| a.total_cmp(b));
    let own_leg_m = legs[legs.len() / 2];
    super::plausible::check_leg(own_leg_m)?;
    let waist_scale = scale::waist_scale(own_leg_m);
    let mut points = Vec::with_capacity(raw.len() * N_POINTS);
    for pts in raw {
        let out = if params.scale {
            scale::rebuild_standard(pts, waist_scale)
        } else {
            *pts
        };
        points.extend(out.iter().map(|&p| to_f32(p)));
    }
    let rest = if params.scale {
        scale::rebuild_standard(rest, 1.0)
    } else {
        *rest
    };
    Ok(StandardisedTake {
        fps,
        n_frames: raw.len(),
        points,
        rest: rest.iter().map(|&p| to_f32(p)).collect(),
        own_leg_m,
        metres_per_unit,
        body_map: body_map.to_string(),
        up_axis: SignedAxis::PosY.name().to_string(),
        units: units::name_of(metres_per_unit, "declared").to_string(),
        warnings: Vec::new(),
    })
}
