//! Joint centres from pairs of 6-DOF sensors (method.md section 2, eqs 1-4;
//! O'Brien et al. 2000).
//!
//! For two adjacent segments, i (nearer the waist) and j, with sensor
//! orientations R (sensor -> world) and positions p (metres, world frame) at
//! frame k, the joint centre is a point fixed in both sensor frames: `c` in
//! sensor i's frame and `l` in sensor j's. Stacking every frame gives the
//! least-squares system `[R_ik  -R_jk] [c; l] = -(p_ik - p_jk)` (eqs 1-3), solved
//! here through its 6x6 normal equations with a tiny Tikhonov term
//! `lambda = K * 1e-6` (K frames): when the joint hardly rotates (less than about
//! a tenth of a degree of spread) the centre is not observable and the term picks the
//! smallest `|c|^2 + |l|^2`, i.e. a point between the two sensors, instead of
//! an arbitrary one; on a joint with 0.1 rad of rotation spread it moves the centre by about
//! 0.05 mm, less on joints that move more.
//! Per frame the centre is `P_k = ((R_ik c + p_ik) + (R_jk l + p_jk)) / 2` (eq 4).
//!
//! The residual of a joint is the RMS over frames of
//! `|(R_ik c + p_ik) - (R_jk l + p_jk)|`, in millimetres: a badly attached
//! (slipping) sensor or a joint that is not a ball joint shows as a large one.

use crate::formats::sensors::{N_SEGMENTS, Segment, SensorTake};
use glam::{DMat3, DVec3};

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

/// Solves a symmetric positive definite 6x6 system by Cholesky; `None` if not SPD.
#[allow(clippy::needless_range_loop)]
fn cholesky_solve(a: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0f64; 6];
    for i in (0..6).rev() {
        let mut s = y[i];
        for k in i + 1..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Smallest eigenvalue of the symmetric 6x6 matrix (Jacobi sweeps).
#[allow(clippy::needless_range_loop)]
fn min_eigenvalue(m: &[[f64; 6]; 6]) -> f64 {
    let mut a = *m;
    for _ in 0..30 {
        let mut off = 0.0;
        for (p, row) in a.iter().enumerate() {
            for v in &row[p + 1..] {
                off += v * v;
            }
        }
        if off < 1e-24 {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..6 {
                    let akp = a[k][p];
                    let akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..6 {
                    let apk = a[p][k];
                    let aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..6).map(|i| a[i][i]).fold(f64::INFINITY, f64::min)
}

/// Fits one joint from sensors `i` and `j` over every frame of `take`.
/// Returns `None` for an empty take or a degenerate (non-finite) system.
pub fn fit_joint(take: &SensorTake, joint: SensorJoint) -> Option<JointFit> {
    let (si, sj) = joint.segments();
    let k = take.n_frames;
    if k == 0 || take.positions.len() < k * N_SEGMENTS || take.orientations.len() < k * N_SEGMENTS {
        return None;
    }
    // Normal equations: A^T A = [[K I, -S], [-S^T, K I]], S = sum R_i^T R_j;
    // A^T b = [sum R_i^T b_k; -sum R_j^T b_k], b_k = -(p_i - p_j).
    let mut s = DMat3::ZERO;
    let mut bi = DVec3::ZERO;
    let mut bj = DVec3::ZERO;
    for f in 0..k {
        let ri = DMat3::from_quat(take.orientation(f, si));
        let rj = DMat3::from_quat(take.orientation(f, sj));
        let b = -(take.position(f, si) - take.position(f, sj));
        s += ri.transpose() * rj;
        bi += ri.transpose() * b;
        bj -= rj.transpose() * b;
    }
    let kf = k as f64;
    let lambda = kf * 1e-6;
    let mut ata = [[0.0f64; 6]; 6];
    for r in 0..3 {
        ata[r][r] = kf;
        ata[r + 3][r + 3] = kf;
        for c in 0..3 {
            // DMat3 is column-major: s.col(c)[r] is row r, column c.
            let v = -s.col(c)[r];
            ata[r][c + 3] = v;
            ata[c + 3][r] = v;
        }
    }
    let observability = (min_eigenvalue(&ata).max(0.0) / kf).sqrt();
    let mut reg = ata;
    for (d, row) in reg.iter_mut().enumerate() {
        row[d] += lambda;
    }
    let x = cholesky_solve(&reg, &[bi.x, bi.y, bi.z, bj.x, bj.y, bj.z])?;
    let c = DVec3::new(x[0], x[1], x[2]);
    let l = DVec3::new(x[3], x[4], x[5]);
    let mut sq = 0.0;
    for f in 0..k {
        let a = take.orientation(f, si) * c + take.position(f, si);
        let b = take.orientation(f, sj) * l + take.position(f, sj);
        sq += (a - b).length_squared();
    }
    let residual_mm = (sq / kf).sqrt() * 1000.0;
    residual_mm.is_finite().then_some(JointFit {
        joint,
        c,
        l,
        residual_mm,
        observability,
    })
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

/// Estimates all 14 joint centres (eqs 1-4) of a sensor take.
pub fn estimate_joint_centres(take: &SensorTake) -> Result<JointCentres, JointCentreError> {
    if take.n_frames == 0 {
        return Err(JointCentreError::Empty);
    }
    let mut fits = Vec::with_capacity(N_JOINTS);
    for j in SensorJoint::ALL {
        fits.push(fit_joint(take, j).ok_or(JointCentreError::Degenerate(j.name()))?);
    }
    let fits: [JointFit; N_JOINTS] = fits.try_into().map_err(|_| JointCentreError::Empty)?;
    let mut positions = Vec::with_capacity(take.n_frames * N_JOINTS);
    for f in 0..take.n_frames {
        for fit in &fits {
            let (si, sj) = fit.joint.segments();
            let a = take.orientation(f, si) * fit.c + take.position(f, si);
            let b = take.orientation(f, sj) * fit.l + take.position(f, sj);
            positions.push((a + b) * 0.5);
        }
    }
    Ok(JointCentres {
        fps: take.fps,
        n_frames: take.n_frames,
        fits,
        positions,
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
        let fit = fit_joint(&take, SensorJoint::Neck).unwrap();
        assert!((fit.c - c_true).length() < 1e-4, "{:?}", fit.c);
        assert!((fit.l - l_true).length() < 1e-4, "{:?}", fit.l);
        assert!(fit.residual_mm < 0.1, "{}", fit.residual_mm);
        assert!(fit.observability > 0.1, "{}", fit.observability);
        // Spine: both sensors fixed relative to each other: unobservable, but finite.
        let spine = fit_joint(&take, SensorJoint::RElbow).unwrap();
        assert!(spine.observability < 1e-6 && spine.c.is_finite());
    }
}
