//! Which file axis is "up": from the rest pose and from the take.
//!
//! Evidence, from the placed body points (any unit, file axes):
//! - **rest**: head top minus the mid-point of the ankles in the rest pose,
//!   snapped to the nearest signed axis when within 45° and when the rest pose
//!   stands (each ankle to waist and waist to head top also within 45° of it);
//! - **motion**: the same vector per frame; the signed axis it lies within 45° of
//!   in at least half of the frames ("head above feet over the frames").
//!
//! Both agreeing, or one missing, decide at once. When they disagree the rest pose
//! wins (bodies lie down in takes; files rarely stand a body on its side in the rest
//! pose) unless the motion is along its axis in 90 % of the frames, and a warning
//! is given either way. Nothing decided gives +y, the BVH convention.

use super::standard_body::{N_POINTS, Point};
use glam::{DQuat, DVec3};

/// A signed coordinate axis of the file's world frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SignedAxis {
    /// +x.
    PosX,
    /// -x.
    NegX,
    /// +y (the standard).
    PosY,
    /// -y (camera frames).
    NegY,
    /// +z (MakeHuman, Blender).
    PosZ,
    /// -z.
    NegZ,
}

impl SignedAxis {
    /// Every signed axis.
    pub const ALL: [SignedAxis; 6] = [
        SignedAxis::PosX,
        SignedAxis::NegX,
        SignedAxis::PosY,
        SignedAxis::NegY,
        SignedAxis::PosZ,
        SignedAxis::NegZ,
    ];

    /// The unit vector.
    pub fn vector(self) -> DVec3 {
        match self {
            SignedAxis::PosX => DVec3::X,
            SignedAxis::NegX => -DVec3::X,
            SignedAxis::PosY => DVec3::Y,
            SignedAxis::NegY => -DVec3::Y,
            SignedAxis::PosZ => DVec3::Z,
            SignedAxis::NegZ => -DVec3::Z,
        }
    }

    /// `+x`, `-y`, ... as in `--up` and JSON.
    pub fn name(self) -> &'static str {
        match self {
            SignedAxis::PosX => "+x",
            SignedAxis::NegX => "-x",
            SignedAxis::PosY => "+y",
            SignedAxis::NegY => "-y",
            SignedAxis::PosZ => "+z",
            SignedAxis::NegZ => "-z",
        }
    }

    /// Parses `+x`, `x`, `-z`, ... (case-insensitive).
    pub fn from_name(s: &str) -> Option<SignedAxis> {
        let s = s.trim().to_ascii_lowercase();
        let s = s.strip_prefix('+').unwrap_or(&s);
        SignedAxis::ALL
            .iter()
            .copied()
            .find(|a| a.name().trim_start_matches('+') == s)
    }

    /// The axis nearest `v` and the cosine of the angle to it (0 for a zero vector).
    pub fn nearest(v: DVec3) -> (SignedAxis, f64) {
        let u = v.normalize_or_zero();
        SignedAxis::ALL
            .iter()
            .map(|&a| (a, a.vector().dot(u)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap_or((SignedAxis::PosY, 0.0))
    }

    /// The proper rotation taking this axis to +y (world <- file). Axes about
    /// which it turns: x for ±z and -y, z for ±x, so the file's +x stays +x
    /// whenever it is not the up axis.
    pub fn to_y_up(self) -> DQuat {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            SignedAxis::PosY => DQuat::IDENTITY,
            SignedAxis::NegY => DQuat::from_rotation_x(PI),
            SignedAxis::PosZ => DQuat::from_rotation_x(-FRAC_PI_2),
            SignedAxis::NegZ => DQuat::from_rotation_x(FRAC_PI_2),
            SignedAxis::PosX => DQuat::from_rotation_z(FRAC_PI_2),
            SignedAxis::NegX => DQuat::from_rotation_z(-FRAC_PI_2),
        }
    }
}

/// What the evidence says and what was decided.
#[derive(Debug, Clone, PartialEq)]
pub struct UpAxis {
    /// The decided up axis.
    pub axis: SignedAxis,
    /// From the rest pose, when clear.
    pub rest: Option<SignedAxis>,
    /// From the take's frames, when clear.
    pub motion: Option<SignedAxis>,
    /// A warning when the two disagree.
    pub warning: Option<String>,
}

/// Cosine of 45°: a vector within this of an axis counts for it.
const WITHIN: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn body_up(p: &[DVec3; N_POINTS]) -> DVec3 {
    p[Point::HeadTop.index()] - 0.5 * (p[Point::LAnkle.index()] + p[Point::RAnkle.index()])
}

/// Decides the up axis from the rest-pose points and the frames' points (see
/// the module docs). At most about 2,000 frames are looked at.
pub fn detect(rest: &[DVec3; N_POINTS], frames: &[[DVec3; N_POINTS]]) -> UpAxis {
    // The rest pose counts only when it stands: feet-to-waist and waist-to-head
    // along the same axis (rigs whose zero-rotation pose is no posture give none).
    let (ra, rc) = SignedAxis::nearest(body_up(rest));
    let feet = 0.5 * (rest[Point::LAnkle.index()] + rest[Point::RAnkle.index()]);
    let waist = rest[Point::Waist.index()];
    let head = rest[Point::HeadTop.index()];
    let along = |v: DVec3| v.normalize_or_zero().dot(ra.vector()) > WITHIN;
    let legs_down =
        along(waist - rest[Point::LAnkle.index()]) && along(waist - rest[Point::RAnkle.index()]);
    let rest_axis =
        (rc > WITHIN && along(waist - feet) && along(head - waist) && legs_down).then_some(ra);
    let mut counts = [0usize; 6];
    let step = (frames.len() / 2000).max(1);
    let mut n = 0usize;
    for f in frames.iter().step_by(step) {
        let (a, c) = SignedAxis::nearest(body_up(f));
        if c > WITHIN
            && let Some(k) = SignedAxis::ALL.iter().position(|&x| x == a)
        {
            counts[k] += 1;
        }
        n += 1;
    }
    let (best_k, best_n) = counts
        .iter()
        .enumerate()
        .max_by_key(|(_, c)| **c)
        .map(|(k, c)| (k, *c))
        .unwrap_or((2, 0));
    let frac = if n > 0 { best_n as f64 / n as f64 } else { 0.0 };
    let motion_axis = (frac >= 0.5).then_some(SignedAxis::ALL[best_k]);
    let (axis, warning) = match (rest_axis, motion_axis) {
        (Some(r), Some(m)) if r != m => {
            let use_motion = frac >= 0.9;
            let chosen = if use_motion { m } else { r };
            (
                chosen,
                Some(format!(
                    "up axis: the rest pose stands along {} but the take along {} ({:.0} % of frames); using {} (force with --up)",
                    r.name(),
                    m.name(),
                    100.0 * frac,
                    chosen.name()
                )),
            )
        }
        (Some(r), _) => (r, None),
        (None, Some(m)) => (m, None),
        (None, None) => (SignedAxis::PosY, None),
    };
    UpAxis {
        axis,
        rest: rest_axis,
        motion: motion_axis,
        warning,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_axis_turns_to_y_and_round_trips_its_name() {
        for a in SignedAxis::ALL {
            let v = a.to_y_up() * a.vector();
            assert!((v - DVec3::Y).length() < 1e-12, "{a:?} -> {v}");
            assert_eq!(SignedAxis::from_name(a.name()), Some(a));
        }
        assert_eq!(SignedAxis::from_name("z"), Some(SignedAxis::PosZ));
        assert_eq!(SignedAxis::from_name("up"), None);
    }

    fn standing(up: DVec3) -> [DVec3; N_POINTS] {
        let mut p = [DVec3::ZERO; N_POINTS];
        p[Point::HeadTop.index()] = up * 1.7;
        p[Point::Waist.index()] = up * 0.9;
        p
    }

    #[test]
    fn rest_and_motion_agree_or_warn() {
        let z = standing(DVec3::Z);
        let u = detect(&z, &vec![z; 10]);
        assert_eq!(u.axis, SignedAxis::PosZ);
        assert!(u.warning.is_none());
        // Lying for 60 % of the take: the rest pose wins, with a warning.
        let y = standing(DVec3::Y);
        let mut frames = vec![y; 4];
        frames.extend(vec![standing(DVec3::X); 6]);
        let u = detect(&y, &frames);
        assert_eq!(u.axis, SignedAxis::PosY);
        assert!(u.warning.unwrap().contains("+x"));
        // Rest unclear (zero vector): the motion decides.
        let u = detect(&[DVec3::ZERO; N_POINTS], &vec![standing(-DVec3::Y); 3]);
        assert_eq!(u.axis, SignedAxis::NegY);
    }
}
