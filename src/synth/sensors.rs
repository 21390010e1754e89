//! A 6-DOF sensor simulator: virtual magnetic/inertial sensors attached to the
//! segments of a skeletal take (BVH or ASF/AMC, or a synthetic performer), for
//! testing joint-centre estimation and for making sensor files.
//!
//! Each of the 15 [`Segment`]s is the rigid frame of one skeleton joint, found
//! with the take's [`BodyMap`]: waist = the waist point's joint, chest = the
//! parent joint of the neck-base joint, head = the head point's joint, upper arm
//! / forearm / hand = the shoulder / elbow / wrist joints, thigh / shank / foot =
//! the hip / knee / ankle joints. A sensor sits halfway along its segment
//! (toward the next point: neck base, head top, elbow, wrist, hand, knee, ankle,
//! toe; on the waist joint for the waist) plus a random offset, uniform in a ball
//! of radius [`SimParams::offset_m`] (or a random direction at a distance in
//! `offset_min_m..=offset_m`), with a uniformly random orientation; both
//! stay fixed for the take (rigid attachment). Optional noise: Gaussian position
//! noise of [`SimParams::noise_mm`] per axis, and a rotation by a rotation vector
//! with [`SimParams::noise_deg`] per axis; optional dropout of whole frames.
//!
//! Units and frames: metres, the take's world frame (y up).

use super::rng::Rng;
use crate::formats::sensors::{MAX_GAP_FRAMES, N_SEGMENTS, Segment, SensorTake};
use crate::skeleton::Take;
use crate::skeleton::body_map::{BodyMap, BodyMapError, PointSource};
use crate::skeleton::fk::{GlobalPoses, forward_kinematics};
use crate::skeleton::standard_body::{N_POINTS, Point};
use crate::standardise::joint_centres::{N_JOINTS, SensorJoint};
use crate::standardise::{scale, units};
use glam::{DQuat, DVec3};

/// Simulation options; every default is stated.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    /// Seed of the attachments, noise and dropout (default 1).
    pub seed: u64,
    /// Radius of the random attachment offset, metres (default 0.03).
    pub offset_m: f64,
    /// Smallest attachment offset, metres (default 0: uniform in the ball of
    /// radius `offset_m`); above 0 the offset has a uniformly random direction
    /// and a length uniform in `offset_min_m..=offset_m` (e.g. 0.03..0.08 as in
    /// a real session, where sensors sit on the skin beside the bone).
    pub offset_min_m: f64,
    /// Seed of the noise and dropout (default `None`: from `seed`). The
    /// attachments depend on `seed` only, so takes of one session simulated
    /// with the same `seed` and skeleton share their sensor placement while a
    /// per-take `noise_seed` keeps their noise independent.
    pub noise_seed: Option<u64>,
    /// Position noise, standard deviation per axis, millimetres (default 0).
    pub noise_mm: f64,
    /// Orientation noise, standard deviation per rotation-vector axis, degrees (default 0).
    pub noise_deg: f64,
    /// Probability that a frame (not the first or last) is dropped from the file (default 0).
    pub dropout: f64,
    /// Metres per file unit of the take; `None` (default) as standardisation
    /// decides (the file's own unit, else detected from the leg length).
    pub metres_per_unit: Option<f64>,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            seed: 1,
            offset_m: 0.03,
            offset_min_m: 0.0,
            noise_seed: None,
            noise_mm: 0.0,
            noise_deg: 0.0,
            dropout: 0.0,
            metres_per_unit: None,
        }
    }
}

/// Errors of the simulator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The body points could not be placed.
    #[error(transparent)]
    BodyMap(#[from] BodyMapError),
    /// The take has no frames or its motion does not fit its skeleton.
    #[error("the take has no frames or its motion does not match its skeleton")]
    Empty,
    /// A segment's joint could not be found.
    #[error("cannot attach the {0} sensor: its body point is not a joint of the skeleton")]
    CannotAttach(&'static str),
    /// A parameter is out of range.
    #[error("{0}")]
    Param(String),
}

/// One sensor's attachment to its joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    /// The segment.
    pub segment: Segment,
    /// The skeleton joint whose frame carries it.
    pub joint: usize,
    /// Position in the joint's frame, metres.
    pub offset: DVec3,
    /// Orientation: joint frame <- sensor frame.
    pub rotation: DQuat,
}

/// A simulated take with its ground truth.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The sensor take (dropped frames carry their true pose and are marked
    /// `interpolated`, so `write_sensors` leaves them out).
    pub sensors: SensorTake,
    /// The attachments, in [`Segment::ALL`] order.
    pub attachments: Vec<Attachment>,
    /// `truth[f * N_JOINTS + j]`: the skeleton's point for each [`SensorJoint`],
    /// metres: the body point of the same name, `neck_base` for `neck` and the
    /// chest joint's position for `spine` (the spine is a chain of several
    /// joints in the skeletons, so no single true centre exists).
    pub truth: Vec<DVec3>,
    /// The skeleton's own 20 body points per frame, metres.
    pub points: Vec<[DVec3; N_POINTS]>,
    /// Metres per file unit used.
    pub metres_per_unit: f64,
}

/// The metres per unit that standardisation uses for this take.
pub fn take_metres_per_unit(take: &Take, map: &BodyMap, given: Option<f64>) -> f64 {
    if let Some(m) = given.or(take.metres_per_unit) {
        return m;
    }
    let nj = take.skeleton.joints.len();
    let rest = crate::skeleton::Motion {
        n_frames: 1,
        n_joints: nj,
        rotations: vec![DQuat::IDENTITY; nj],
        translations: take.skeleton.joints.iter().map(|j| j.offset).collect(),
    };
    let rest_raw = map.points_at(&forward_kinematics(&take.skeleton, &rest, 1.0), 0);
    units::detect_from_leg_length(scale::leg_length(&rest_raw))
}

fn joint_of(map: &BodyMap, p: Point) -> Option<usize> {
    match map.sources[p.index()] {
        PointSource::Joint(j) => Some(j),
        PointSource::Extrapolate { .. } => None,
    }
}

/// Each limb's segments from the trunk outward, and the points along it (the
/// i-th segment runs from point i to point i + 1).
const LIMBS: [([Segment; 3], [Point; 4]); 4] = {
    use Point as P;
    use Segment as S;
    [
        (
            [S::RUpperArm, S::RForearm, S::RHand],
            [P::RShoulder, P::RElbow, P::RWrist, P::RHand],
        ),
        (
            [S::LUpperArm, S::LForearm, S::LHand],
            [P::LShoulder, P::LElbow, P::LWrist, P::LHand],
        ),
        (
            [S::RThigh, S::RShank, S::RFoot],
            [P::RHip, P::RKnee, P::RAnkle, P::RToe],
        ),
        (
            [S::LThigh, S::LShank, S::LFoot],
            [P::LHip, P::LKnee, P::LAnkle, P::LToe],
        ),
    ]
};

/// The skeleton joint carrying each segment, and the point toward which its
/// sensor sits (None: on the joint).
fn segment_joint(take: &Take, map: &BodyMap, s: Segment) -> Option<(usize, Option<Point>)> {
    use Point as P;
    use Segment as S;
    let (p, distal) = match s {
        S::Waist => (P::Waist, None),
        S::Chest => {
            let neck = joint_of(map, P::NeckBase)?;
            return take
                .skeleton
                .joints
                .get(neck)?
                .parent
                .map(|j| (j, Some(P::NeckBase)));
        }
        S::Head => (P::Head, Some(P::HeadTop)),
        // A limb segment sits on its proximal point, toward the next one.
        limb => LIMBS.iter().find_map(|(segs, pts)| {
            let i = segs.iter().position(|&x| x == limb)?;
            Some((pts[i], Some(pts[i + 1])))
        })?,
    };
    Some((joint_of(map, p)?, distal))
}

fn random_unit_quat(rng: &mut Rng) -> DQuat {
    loop {
        let q = DQuat::from_xyzw(rng.normal(), rng.normal(), rng.normal(), rng.normal());
        if q.length() > 1e-6 {
            return q.normalize();
        }
    }
}

fn random_in_ball(rng: &mut Rng, r: f64) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        if v.length_squared() <= 1.0 {
            return v * r;
        }
    }
}

/// The skeleton's point for each sensor joint at frame `f` (see [`Simulated::truth`]).
fn truth_at(points: &[DVec3; N_POINTS], chest: DVec3) -> [DVec3; N_JOINTS] {
    use SensorJoint as J;
    std::array::from_fn(|i| {
        let p = match SensorJoint::ALL[i] {
            J::Neck => Point::NeckBase,
            J::Spine => return chest,
            J::RShoulder => Point::RShoulder,
            J::RElbow => Point::RElbow,
            J::RWrist => Point::RWrist,
            J::LShoulder => Point::LShoulder,
            J::LElbow => Point::LElbow,
            J::LWrist => Point::LWrist,
            J::RHip => Point::RHip,
            J::RKnee => Point::RKnee,
            J::RAnkle => Point::RAnkle,
            J::LHip => Point::LHip,
            J::LKnee => Point::LKnee,
            J::LAnkle => Point::LAnkle,
        };
        points[p.index()]
    })
}

/// Checks that `take` has frames that fit its skeleton, and returns `map` or, when
/// `None`, the built-in map detected for it (kept in `detected`).
pub(super) fn checked_take_map<'m>(
    take: &Take,
    map: Option<&'m BodyMap>,
    detected: &'m mut Option<BodyMap>,
) -> Result<&'m BodyMap, SimError> {
    let m = &take.motion;
    let nj = take.skeleton.joints.len();
    if m.n_frames == 0
        || m.n_joints != nj
        || m.rotations.len() != m.n_frames * nj
        || m.translations.len() != m.n_frames * nj
    {
        return Err(SimError::Empty);
    }
    match map {
        Some(m) => Ok(m),
        None => Ok(detected.insert(BodyMap::detect(&take.skeleton)?)),
    }
}

/// Attaches virtual sensors to `take` (body points from `map`, or the built-in
/// maps) and records them for every frame.
pub fn simulate(
    take: &Take,
    map: Option<&BodyMap>,
    params: &SimParams,
) -> Result<Simulated, SimError> {
    for (name, v) in [
        ("offset_m", params.offset_m),
        ("offset_min_m", params.offset_min_m),
        ("noise_mm", params.noise_mm),
        ("noise_deg", params.noise_deg),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimError::Param(format!(
                "{name} must be a finite number >= 0, got {v}"
            )));
        }
    }
    if params.offset_min_m > params.offset_m {
        return Err(SimError::Param(format!(
            "offset_min_m ({}) must not exceed offset_m ({})",
            params.offset_min_m, params.offset_m
        )));
    }
    if !(0.0..1.0).contains(&params.dropout) {
        return Err(SimError::Param(format!(
            "dropout must be in 0..1, got {}",
            params.dropout
        )));
    }
    let mut detected = None;
    let map = checked_take_map(take, map, &mut detected)?;
    let m = &take.motion;
    let mpu = take_metres_per_unit(take, map, params.metres_per_unit);
    let poses: GlobalPoses = forward_kinematics(&take.skeleton, m, mpu);
    let points: Vec<[DVec3; N_POINTS]> =
        (0..m.n_frames).map(|f| map.points_at(&poses, f)).collect();
    let mut rng = Rng::derive(params.seed, &[0x5e45_0125]);
    let mut attachments = Vec::with_capacity(N_SEGMENTS);
    for s in Segment::ALL {
        let (j, distal) = segment_joint(take, map, s).ok_or(SimError::CannotAttach(s.name()))?;
        let g0 = poses.orientation(0, j);
        let mid = match distal {
            Some(p) => 0.5 * (g0.inverse() * (points[0][p.index()] - poses.position(0, j))),
            None => DVec3::ZERO,
        };
        let offset = mid
            + if params.offset_min_m > 0.0 {
                random_in_ball(&mut rng, 1.0).normalize_or(DVec3::X)
                    * rng.uniform(params.offset_min_m, params.offset_m)
            } else {
                random_in_ball(&mut rng, params.offset_m)
            };
        attachments.push(Attachment {
            segment: s,
            joint: j,
            offset,
            rotation: random_unit_quat(&mut rng),
        });
    }
    let chest_joint = attachments[Segment::Chest.index()].joint;
    let mut noise = match params.noise_seed {
        None => Rng::derive(params.seed, &[0x5e45_0125, 1]),
        Some(n) => Rng::derive(params.seed, &[0x5e45_0125, 2, n]),
    };
    let sigma_m = params.noise_mm / 1000.0;
    let sigma_rad = params.noise_deg.to_radians();
    let nf = m.n_frames;
    let mut sensors = SensorTake {
        fps: take.fps,
        metres_per_unit: 1.0,
        n_frames: nf,
        first_frame: 0,
        positions: Vec::with_capacity(nf * N_SEGMENTS),
        orientations: Vec::with_capacity(nf * N_SEGMENTS),
        interpolated: Vec::with_capacity(nf),
    };
    let mut truth = Vec::with_capacity(nf * N_JOINTS);
    let mut run = 0u64;
    for (f, pts) in points.iter().enumerate() {
        for a in &attachments {
            let g = poses.orientation(f, a.joint);
            let mut p = poses.position(f, a.joint) + g * a.offset;
            let mut q = g * a.rotation;
            if sigma_m > 0.0 {
                p += DVec3::new(noise.normal(), noise.normal(), noise.normal()) * sigma_m;
            }
            if sigma_rad > 0.0 {
                let v = DVec3::new(noise.normal(), noise.normal(), noise.normal()) * sigma_rad;
                q = (DQuat::from_scaled_axis(v) * q).normalize();
            }
            sensors.positions.push(p);
            sensors.orientations.push(q);
        }
        let drop = params.dropout > 0.0
            && f > 0
            && f + 1 < nf
            && run < MAX_GAP_FRAMES
            && noise.f64() < params.dropout;
        run = if drop { run + 1 } else { 0 };
        sensors.interpolated.push(drop);
        truth.extend(truth_at(pts, poses.position(f, chest_joint)));
    }
    Ok(Simulated {
        sensors,
        attachments,
        truth,
        points,
        metres_per_unit: mpu,
    })
}
