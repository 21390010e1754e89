//! The standard body: the H-Anim (ISO/IEC 19774) default humanoid.
//!
//! Metres; y up; the humanoid faces +z; +x is its LEFT side. Values are the joint
//! centres of `shared/reference/hanim-standard-model.md`. Two points are not in
//! H-Anim and are chosen here: the head top is the skull base plus 0.10 m up, and
//! the toe is the ankle plus 0.12 m forward and 0.045 m down (about the ball of
//! the foot, near the floor).

use glam::DVec3;

/// The body points that buyofu tracks, in a fixed order.
///
/// The paper's joints (waist, head, shoulders, elbows, wrists, hips, knees,
/// ankles) plus the bone ends needed for their directions (neck base, head top,
/// hands, toes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Point {
    /// Pelvis centre (H-Anim sacroiliac).
    Waist = 0,
    /// Base of the neck (H-Anim vc7).
    NeckBase,
    /// Skull base: the paper's "head" joint.
    Head,
    /// Top of the head.
    HeadTop,
    /// Right shoulder (gleno-humeral) centre.
    RShoulder,
    /// Right elbow.
    RElbow,
    /// Right wrist.
    RWrist,
    /// Right hand (middle-finger base).
    RHand,
    /// Left shoulder.
    LShoulder,
    /// Left elbow.
    LElbow,
    /// Left wrist.
    LWrist,
    /// Left hand.
    LHand,
    /// Right hip.
    RHip,
    /// Right knee.
    RKnee,
    /// Right ankle.
    RAnkle,
    /// Right toe (ball of the foot).
    RToe,
    /// Left hip.
    LHip,
    /// Left knee.
    LKnee,
    /// Left ankle.
    LAnkle,
    /// Left toe.
    LToe,
}

/// Number of [`Point`]s.
pub const N_POINTS: usize = 20;

impl Point {
    /// Every point, in index order.
    pub const ALL: [Point; N_POINTS] = [
        Point::Waist,
        Point::NeckBase,
        Point::Head,
        Point::HeadTop,
        Point::RShoulder,
        Point::RElbow,
        Point::RWrist,
        Point::RHand,
        Point::LShoulder,
        Point::LElbow,
        Point::LWrist,
        Point::LHand,
        Point::RHip,
        Point::RKnee,
        Point::RAnkle,
        Point::RToe,
        Point::LHip,
        Point::LKnee,
        Point::LAnkle,
        Point::LToe,
    ];

    /// Index into arrays of points.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// snake_case name, as used in user body-map files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Point::Waist => "waist",
            Point::NeckBase => "neck_base",
            Point::Head => "head",
            Point::HeadTop => "head_top",
            Point::RShoulder => "r_shoulder",
            Point::RElbow => "r_elbow",
            Point::RWrist => "r_wrist",
            Point::RHand => "r_hand",
            Point::LShoulder => "l_shoulder",
            Point::LElbow => "l_elbow",
            Point::LWrist => "l_wrist",
            Point::LHand => "l_hand",
            Point::RHip => "r_hip",
            Point::RKnee => "r_knee",
            Point::RAnkle => "r_ankle",
            Point::RToe => "r_toe",
            Point::LHip => "l_hip",
            Point::LKnee => "l_knee",
            Point::LAnkle => "l_ankle",
            Point::LToe => "l_toe",
        }
    }

    /// The point with this snake_case name.
    pub fn from_name(name: &str) -> Option<Point> {
        Point::ALL.iter().copied().find(|p| p.name() == name)
    }

    /// The point this one hangs from when the body is rebuilt outward from the
    /// waist (scale standardisation); `None` for the waist.
    pub fn parent(self) -> Option<Point> {
        use Point::*;
        Some(match self {
            Waist => return None,
            NeckBase => Waist,
            Head => NeckBase,
            HeadTop => Head,
            RShoulder | LShoulder => NeckBase,
            RElbow => RShoulder,
            RWrist => RElbow,
            RHand => RWrist,
            LElbow => LShoulder,
            LWrist => LElbow,
            LHand => LWrist,
            RHip | LHip => Waist,
            RKnee => RHip,
            RAnkle => RKnee,
            RToe => RAnkle,
            LKnee => LHip,
            LAnkle => LKnee,
            LToe => LAnkle,
        })
    }

    /// Joint centre of the standard body, metres (y up, facing +z, +x left).
    pub fn standard_position(self) -> DVec3 {
        use Point::*;
        let v = |x, y, z| DVec3::new(x, y, z);
        match self {
            Waist => v(0.0, 0.9149, 0.0016),
            NeckBase => v(0.0066, 1.5132, -0.0301),
            Head => v(0.0044, 1.6209, 0.0236),
            HeadTop => v(0.0044, 1.7209, 0.0236),
            RShoulder => v(-0.1907, 1.4407, -0.0325),
            RElbow => v(-0.1949, 1.1388, -0.062),
            RWrist => v(-0.1959, 0.8694, -0.0521),
            RHand => v(-0.1972, 0.806, -0.0468),
            LShoulder => v(0.2029, 1.4376, -0.0387),
            LElbow => v(0.2014, 1.1357, -0.0682),
            LWrist => v(0.1984, 0.8663, -0.0583),
            LHand => v(0.1987, 0.8029, -0.053),
            RHip => v(-0.095, 0.9171, 0.0029),
            RKnee => v(-0.0867, 0.4913, 0.0318),
            RAnkle => v(-0.0801, 0.0712, -0.0766),
            RToe => v(-0.0801, 0.0262, 0.0434),
            LHip => v(0.0961, 0.9124, -0.0001),
            LKnee => v(0.104, 0.4867, 0.0308),
            LAnkle => v(0.1101, 0.0656, -0.0736),
            LToe => v(0.1101, 0.0206, 0.0464),
        }
    }

    /// Length of the bone from [`Point::parent`] to this point in the standard
    /// body, metres (0 for the waist).
    pub fn standard_bone_length(self) -> f64 {
        match self.parent() {
            Some(p) => (self.standard_position() - p.standard_position()).length(),
            None => 0.0,
        }
    }
}

/// Standard leg length (hip to knee plus knee to ankle, mean of both sides), metres.
pub fn standard_leg_length() -> f64 {
    let side = |h: Point, k: Point, a: Point| {
        (k.standard_position() - h.standard_position()).length()
            + (a.standard_position() - k.standard_position()).length()
    };
    0.5 * (side(Point::RHip, Point::RKnee, Point::RAnkle)
        + side(Point::LHip, Point::LKnee, Point::LAnkle))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_parents_come_first() {
        for p in Point::ALL {
            assert_eq!(Point::from_name(p.name()), Some(p));
            if let Some(q) = p.parent() {
                assert!(q.index() < p.index(), "{p:?}");
            }
        }
    }

    #[test]
    fn standard_leg_is_about_0_84_m() {
        let l = standard_leg_length();
        assert!((0.80..0.88).contains(&l), "{l}");
    }
}
