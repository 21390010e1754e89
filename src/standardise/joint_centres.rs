//! Joint centres from pairs of 6-DOF sensors (method.md section 2, eqs 1-4;
//! O'Brien et al. 2000).
//!
//! For two adjacent segments, i (nearer the waist) and j, with sensor
//! orientations R (sensor -> world) and positions p (metres, world frame) at
//! frame k, the joint centre is a point fixed in both sensor frames: `c` in
//! sensor i's frame and `l` in sensor j's. Stacking every frame gives the
//! least-squares system `[R_ik  -R_jk] [c; l] = -(p_ik - p_jk)` (eqs 1-3). It is
//! solved in [`super::calibration`] (robustly, from one take or a whole session,
//! with weak directions following a prior and hinges placed on their axis).
//! Per frame the centre is `P_k = ((R_ik c + p_ik) + (R_jk l + p_jk)) / 2` (eq 4).
//!
//! The residual of a joint is the RMS over frames of
//! `|(R_ik c + p_ik) - (R_jk l + p_jk)|`, in millimetres: a badly attached
//! (slipping) sensor or a joint that is not a ball joint shows as a large one.

use super::calibration::{CalibrationParams, calibrate};
use crate::formats::sensors::{N_SEGMENTS, Segment, SensorTake};
use crate::skeleton::standard_body::Point;
use glam::DVec3;

/// Number of estimated joints.
pub const N_JOINTS: usize = 14;

/// The joints between adjacent segments (names are a contract).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum SensorJoint {
    /// chest - head.
    Neck = 0,
    /// waist - chest.
    Spine,
    /// chest - r_upper_arm.
    RShoulder,
    /// r_upper_arm - r_forearm.
    RElbow,
    /// r_forearm - r_hand.
    RWrist,
    /// chest - l_upper_arm.
    LShoulder,
    /// l_upper_arm - l_forearm.
    LElbow,
    /// l_forearm - l_hand.
    LWrist,
    /// waist - r_thigh.
    RHip,
    /// r_thigh - r_shank.
    RKnee,
    /// r_shank - r_foot.
    RAnkle,
    /// waist - l_thigh.
    LHip,
    /// l_thigh - l_shank.
    LKnee,
    /// l_shank - l_foot.
    LAnkle,
}

impl SensorJoint {
    /// Every joint, in index order.
    pub const ALL: [SensorJoint; N_JOINTS] = [
        SensorJoint::Neck,
        SensorJoint::Spine,
        SensorJoint::RShoulder,
        SensorJoint::RElbow,
        SensorJoint::RWrist,
        SensorJoint::LShoulder,
        SensorJoint::LElbow,
        SensorJoint::LWrist,
        SensorJoint::RHip,
        SensorJoint::RKnee,
        SensorJoint::RAnkle,
        SensorJoint::LHip,
        SensorJoint::LKnee,
        SensorJoint::LAnkle,
    ];

    /// Index into arrays of joints.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// snake_case name (a contract: JSON keys of `buyofu joints` and import).
    pub fn name(self) -> &'static str {
        use SensorJoint::*;
        match self {
            Neck => "neck",
            Spine => "spine",
            RShoulder => "r_shoulder",
            RElbow => "r_elbow",
            RWrist => "r_wrist",
            LShoulder => "l_shoulder",
            LElbow => "l_elbow",
            LWrist => "l_wrist",
            RHip => "r_hip",
            RKnee => "r_knee",
            RAnkle => "r_ankle",
            LHip => "l_hip",
            LKnee => "l_knee",
            LAnkle => "l_ankle",
        }
    }

    /// The standard body's point at this joint's centre (the neck joint is the
    /// neck base; the spine joint has no point of its own).
    pub fn body_point(self) -> Option<Point> {
        use SensorJoint::*;
        Some(match self {
            Neck => Point::NeckBase,
            Spine => return None,
            RShoulder => Point::RShoulder,
            RElbow => Point::RElbow,
            RWrist => Point::RWrist,
            LShoulder => Point::LShoulder,
            LElbow => Point::LElbow,
            LWrist => Point::LWrist,
            RHip => Point::RHip,
            RKnee => Point::RKnee,
            RAnkle => Point::RAnkle,
            LHip => Point::LHip,
            LKnee => Point::LKnee,
            LAnkle => Point::LAnkle,
        })
    }

    /// The two segments: (i nearer the waist, j beside it).
    pub fn segments(self) -> (Segment, Segment) {
        use Segment as S;
        use SensorJoint::*;
        match self {
            Neck => (S::Chest, S::Head),
            Spine => (S::Waist, S::Chest),
            RShoulder => (S::Chest, S::RUpperArm),
            RElbow => (S::RUpperArm, S::RForearm),
            RWrist => (S::RForearm, S::RHand),
            LShoulder => (S::Chest, S::LUpperArm),
            LElbow => (S::LUpperArm, S::LForearm),
            LWrist => (S::LForearm, S::LHand),
            RHip => (S::Waist, S::RThigh),
            RKnee => (S::RThigh, S::RShank),
            RAnkle => (S::RShank, S::RFoot),
            LHip => (S::Waist, S::LThigh),
            LKnee => (S::LThigh, S::LShank),
            LAnkle => (S::LShank, S::LFoot),
        }
    }
}

/// The fitted centre of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFit {
    /// The joint.
    pub joint: SensorJoint,
    /// Centre in sensor i's frame (the segment nearer the waist), metres.
    pub c: DVec3,
    /// Centre in sensor j's frame, metres.
    pub l: DVec3,
    /// RMS over frames of the distance between the two sides' centres, mm.
    pub residual_mm: f64,
    /// Rotation spread of the joint: square root of the smallest eigenvalue of
    /// `A^T A / K`, about the relative rotation range in radians. Below about
    /// 0.05 the centre is poorly observable.
    pub observability: f64,
    /// The second-smallest spread, radians: with `observability` small and
    /// this large, the joint turned about one axis only (a hinge).
    pub second_observability: f64,
    /// The centre was placed on the hinge axis ([`super::hinge`]).
    pub hinge: bool,
    /// The data (and hinge placement) determine the centre
    /// ([`super::calibration`]); false: the joint barely moved.
    pub determined: bool,
}

/// Joint centres of a whole sensor take.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCentres {
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub n_frames: usize,
    /// One fit per joint, in [`SensorJoint::ALL`] order.
    pub fits: [JointFit; N_JOINTS],
    /// `positions[f * N_JOINTS + j]`: centre P_k (eq 4), metres, world frame.
    pub positions: Vec<DVec3>,
}

impl JointCentres {
    /// Centre of joint `j` at frame `f`, metres, world frame.
    #[inline]
    pub fn position(&self, f: usize, j: SensorJoint) -> DVec3 {
        self.positions[f * N_JOINTS + j.index()]
    }
}

/// Errors of joint-centre estimation.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum JointCentreError {
    /// The take has no frames.
    #[error("the sensor take has no frames")]
    Empty,
    /// The least-squares system of a joint could not be solved (non-finite data).
    #[error(
        "joint {0}: the least-squares system could not be solved (non-finite or degenerate sensor data)"
    )]
    Degenerate(&'static str),
}

/// Estimates all 14 joint centres of a sensor take from that take alone (the
/// paper's per-take estimate, made robust and hinge-aware by
/// [`calibrate`](super::calibration::calibrate)).
pub fn estimate_joint_centres(take: &SensorTake) -> Result<JointCentres, JointCentreError> {
    let cal = calibrate(&[take], &CalibrationParams::default())?;
    centres_from_fits(take, &cal.fits)
}

/// Joint centres of `take` with offsets fitted elsewhere (a session's
/// calibration): eq 4 per frame.
pub fn centres_from_fits(
    take: &SensorTake,
    fits: &[JointFit; N_JOINTS],
) -> Result<JointCentres, JointCentreError> {
    let n = take.n_frames * N_SEGMENTS;
    if take.n_frames == 0 || take.positions.len() < n || take.orientations.len() < n {
        return Err(JointCentreError::Empty);
    }
    let mut positions = Vec::with_capacity(take.n_frames * N_JOINTS);
    for f in 0..take.n_frames {
        for fit in fits {
            let (si, sj) = fit.joint.segments();
            let a = take.orientation(f, si) * fit.c + take.position(f, si);
            let b = take.orientation(f, sj) * fit.l + take.position(f, sj);
            positions.push((a + b) * 0.5);
        }
    }
    Ok(JointCentres {
        fps: take.fps,
        n_frames: take.n_frames,
        fits: *fits,
        positions,
    })
}

/// RMS over the frames of `take` of the distance between the two sides'
/// centres (`|(R_i c + p_i) - (R_j l + p_j)|`) of each fit, mm (0 on an
/// empty take).
pub fn residuals_mm(take: &SensorTake, fits: &[JointFit; N_JOINTS]) -> [f64; N_JOINTS] {
    let n = take.n_frames;
    if n == 0 || take.positions.len() < n * N_SEGMENTS || take.orientations.len() < n * N_SEGMENTS {
        return [0.0; N_JOINTS];
    }
    fits.map(|fit| {
        let (si, sj) = fit.joint.segments();
        let sq: f64 = (0..n)
            .map(|f| {
                let a = take.orientation(f, si) * fit.c + take.position(f, si);
                let b = take.orientation(f, sj) * fit.l + take.position(f, sj);
                (a - b).length_squared()
            })
            .sum();
        (sq / n as f64).sqrt() * 1000.0
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    /// Two segments joined by a ball joint at a known point, rotating freely.
    #[test]
    fn recovers_a_ball_joint_exactly() {
        let n = 200;
        let mut take = SensorTake {
            fps: 30.0,
            metres_per_unit: 1.0,
            n_frames: n,
            ..Default::default()
        };
        let c_true = DVec3::new(0.05, -0.20, 0.03);
        let l_true = DVec3::new(-0.02, 0.15, 0.04);
        for f in 0..n {
            let t = f as f64 * 0.05;
            for s in Segment::ALL {
                let (p, q) = match s {
                    Segment::Chest => (
                        DVec3::new(0.1 * t.sin(), 1.2, 0.0),
                        DQuat::from_rotation_y(0.3 * t) * DQuat::from_rotation_x(0.2 * t.cos()),
                    ),
                    _ => (DVec3::ZERO, DQuat::IDENTITY),
                };
                take.positions.push(p);
                take.orientations.push(q);
            }
            take.interpolated.push(false);
        }
        // Place the head so that its l_true coincides with the chest's c_true.
        for f in 0..n {
            let t = f as f64 * 0.05;
            let qi = take.orientation(f, Segment::Chest);
            let centre = qi * c_true + take.position(f, Segment::Chest);
            let qj = DQuat::from_rotation_z(0.8 * (1.3 * t).sin())
                * DQuat::from_rotation_x(0.6 * (0.7 * t).cos());
            take.orientations[f * N_SEGMENTS + Segment::Head.index()] = qj;
            take.positions[f * N_SEGMENTS + Segment::Head.index()] = centre - qj * l_true;
        }
        let cal = calibrate(&[&take], &CalibrationParams::default()).unwrap();
        let fit = cal.fits[SensorJoint::Neck.index()];
        assert!((fit.c - c_true).length() < 1e-4, "{:?}", fit.c);
        assert!((fit.l - l_true).length() < 1e-4, "{:?}", fit.l);
        assert!(fit.residual_mm < 0.1, "{}", fit.residual_mm);
        assert!(fit.observability > 0.1, "{}", fit.observability);
        // Spine: both sensors fixed relative to each other: unobservable, but finite.
        let elbow = cal.fits[SensorJoint::RElbow.index()];
        assert!(elbow.observability < 1e-6 && elbow.c.is_finite() && !elbow.determined);
    }
}
