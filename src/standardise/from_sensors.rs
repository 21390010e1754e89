//! From a sensor take to the 20 body points and a [`StandardisedTake`].
//!
//! The 14 joint centres (`joint_centres`, eqs 1-4) give most points directly:
//! shoulders, elbows, wrists, hips, knees and ankles are the centres of the same
//! name and `neck_base` is the `neck` centre (chest-head). The rest is decided
//! here, all in metres in the file's world frame (y up):
//!
//! - `waist` is the midpoint of the two hip centres: the skeletal formats put the
//!   pelvis joint there (the standard body's waist is within 3 mm of it), while
//!   the waist *sensor* sits on the skin, centimetres away in an unknown
//!   direction.
//! - `head`, `head_top`, `r_hand`, `l_hand`, `r_toe`, `l_toe` are extrapolated
//!   from the neck, wrist and ankle centres along an axis fixed in the head, hand
//!   or foot sensor's frame, by the standard body's bone length times the
//!   performer's size (standard leg / own leg; only the direction matters once
//!   scale standardisation gives bones the standard length). The axis is
//!   *calibrated* ([`ExtremityAxes::Calibrated`], the default) as the mean over
//!   the take of a reference direction seen from the sensor's frame, i.e.
//!   assuming the segment on average continues its neighbour as in a neutral
//!   rest pose (which is what the skeletal body maps assume too):
//!   - head: the trunk direction, waist -> neck centre (`head` and `head_top`
//!     both lie on this axis from the neck centre);
//!   - hand: the forearm direction, elbow -> wrist centre, weighted to the
//!     frames where the forearm hangs (the wrist is relaxed there);
//!   - foot: the standard body's ankle -> toe direction (0.12 m forward, 0.045 m
//!     down) built from the shank (knee -> ankle, "down") and the pelvis's
//!     forward direction (left hip - right hip) x (waist -> neck).
//!
//!   [`ExtremityAxes::TowardSensor`] instead points from the joint centre toward
//!   the sensor (the sensor's own attachment offset then tilts the segment).
//! - The own rest pose (for the "own rest directions" feature option) is the
//!   standard body scaled by the performer's size: sensors have no rest pose.

use super::joint_centres::{JointCentreError, JointCentres, SensorJoint, estimate_joint_centres};
use super::smooth;
use super::take::{StandardiseError, StandardiseParams, StandardisedTake, standardise_points};
use crate::formats::sensors::{Segment, SensorTake};
use crate::skeleton::standard_body::{N_POINTS, Point, standard_leg_length};
use glam::DVec3;

/// Body-map name stored for sensor takes.
pub const SENSOR_BODY_MAP: &str = "sensors";

/// How the head, hand and foot axes are found in their sensors' frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExtremityAxes {
    /// Mean reference direction over the take (see the module doc). Default.
    #[default]
    Calibrated,
    /// From the joint centre toward the sensor.
    TowardSensor,
}

/// Errors of sensor standardisation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensorStandardiseError {
    /// Joint centres could not be estimated.
    #[error(transparent)]
    JointCentres(#[from] JointCentreError),
    /// The body points could not be standardised.
    #[error(transparent)]
    Standardise(#[from] StandardiseError),
}

/// The extrapolation axes, unit vectors in the sensor frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtremityAxesFit {
    /// Head sensor frame: neck centre -> head top.
    pub head: DVec3,
    /// Right hand sensor frame: wrist -> hand.
    pub r_hand: DVec3,
    /// Left hand sensor frame.
    pub l_hand: DVec3,
    /// Right foot sensor frame: ankle -> toe.
    pub r_foot: DVec3,
    /// Left foot sensor frame.
    pub l_foot: DVec3,
}

fn unit_or(v: DVec3, fallback: DVec3) -> DVec3 {
    v.try_normalize().unwrap_or(fallback)
}

/// Own size: median leg length of the joint centres over the standard leg.
fn size_factor(c: &JointCentres) -> f64 {
    let mut legs: Vec<f64> = (0..c.n_frames)
        .map(|f| {
            let side = |h, k, a| {
                (c.position(f, k) - c.position(f, h)).length()
                    + (c.position(f, a) - c.position(f, k)).length()
            };
            0.5 * (side(SensorJoint::RHip, SensorJoint::RKnee, SensorJoint::RAnkle)
                + side(SensorJoint::LHip, SensorJoint::LKnee, SensorJoint::LAnkle))
        })
        .filter(|v| v.is_finite())
        .collect();
    if legs.is_empty() {
        return 1.0;
    }
    legs.sort_by(|a, b| a.total_cmp(b));
    let s = legs[legs.len() / 2] / standard_leg_length();
    if s.is_finite() && s > 1e-3 { s } else { 1.0 }
}

/// Finds the extremity axes of a take (see the module doc).
pub fn extremity_axes(
    take: &SensorTake,
    c: &JointCentres,
    mode: ExtremityAxes,
) -> ExtremityAxesFit {
    extremity_axes_session(&[(take, c)], mode)
}

/// Weight of a frame in the hand axes: how much the forearm (unit, world, y
/// up) hangs, `HANG_FLOOR + max(0, -y)^4`. A hanging arm's wrist is relaxed,
/// near the neutral pose the skeletal maps assume; a raised arm's is often
/// bent back for the whole raise (raise up both hands), which pulls a plain
/// mean off. The floor keeps the plain mean where the arms never hang.
fn hang_weight(fore: DVec3) -> f64 {
    HANG_FLOOR + (-fore.y).max(0.0).powi(4)
}

/// See [`hang_weight`].
const HANG_FLOOR: f64 = 1e-3;

/// Sums over one take of the reference directions seen from the head, hand
/// and foot sensors (unnormalised).
fn axis_sums(take: &SensorTake, c: &JointCentres, sums: &mut [DVec3; 5]) {
    use SensorJoint as J;
    for f in 0..c.n_frames.min(take.n_frames) {
        let p = |j: J| c.position(f, j);
        let inv = |s: Segment, v: DVec3| take.orientation(f, s).inverse() * v;
        let waist = 0.5 * (p(J::RHip) + p(J::LHip));
        let up = p(J::Neck) - waist;
        sums[0] += inv(Segment::Head, up.normalize_or_zero());
        for (k, elbow, wrist, seg) in [
            (1, J::RElbow, J::RWrist, Segment::RHand),
            (2, J::LElbow, J::LWrist, Segment::LHand),
        ] {
            let fore = (p(wrist) - p(elbow)).normalize_or_zero();
            sums[k] += inv(seg, fore) * hang_weight(fore);
        }
        let fwd = (p(J::LHip) - p(J::RHip)).cross(up).normalize_or_zero();
        for (k, (knee, ankle)) in [(3, (J::RKnee, J::RAnkle)), (4, (J::LKnee, J::LAnkle))] {
            let down = (p(ankle) - p(knee)).normalize_or_zero();
            let fwd_o = (fwd - fwd.dot(down) * down).normalize_or_zero();
            let t = (0.12 * fwd_o + 0.045 * down).normalize_or_zero();
            let seg = if k == 3 {
                Segment::RFoot
            } else {
                Segment::LFoot
            };
            sums[k] += inv(seg, t);
        }
    }
}

/// The extremity axes of a session: the calibrated mean is taken over every
/// frame of every take (the sensors stay attached between takes, so the axes
/// are the same, and a take whose hands stay bent, e.g. a wave, borrows the
/// neutral hands of the others). With [`ExtremityAxes::TowardSensor`] the
/// first take's offsets are used. An empty list gives the fallback axes.
pub fn extremity_axes_session(
    takes: &[(&SensorTake, &JointCentres)],
    mode: ExtremityAxes,
) -> ExtremityAxesFit {
    use SensorJoint as J;
    let fallback = ExtremityAxesFit {
        head: DVec3::Y,
        r_hand: -DVec3::Y,
        l_hand: -DVec3::Y,
        r_foot: DVec3::Z,
        l_foot: DVec3::Z,
    };
    let Some((_, c0)) = takes.first() else {
        return fallback;
    };
    let toward = |j: J, fallback: DVec3| unit_or(-c0.fits[j.index()].l, fallback);
    let toward_fit = ExtremityAxesFit {
        head: toward(J::Neck, DVec3::Y),
        r_hand: toward(J::RWrist, -DVec3::Y),
        l_hand: toward(J::LWrist, -DVec3::Y),
        r_foot: toward(J::RAnkle, DVec3::Z),
        l_foot: toward(J::LAnkle, DVec3::Z),
    };
    match mode {
        ExtremityAxes::TowardSensor => toward_fit,
        ExtremityAxes::Calibrated => {
            let mut sums = [DVec3::ZERO; 5];
            for (t, c) in takes {
                axis_sums(t, c, &mut sums);
            }
            let fit = ExtremityAxesFit {
                head: unit_or(sums[0], DVec3::Y),
                r_hand: unit_or(sums[1], -DVec3::Y),
                l_hand: unit_or(sums[2], -DVec3::Y),
                r_foot: unit_or(sums[3], DVec3::Z),
                l_foot: unit_or(sums[4], DVec3::Z),
            };
            // Non-finite sensor data cannot reach here (the reader refuses it),
            // but keep the axes usable whatever the input.
            if [fit.head, fit.r_hand, fit.l_hand, fit.r_foot, fit.l_foot]
                .iter()
                .all(|v| v.is_finite())
            {
                fit
            } else {
                toward_fit
            }
        }
    }
}

/// The 20 body points per frame, metres, world frame (see the module doc).
pub fn body_points(
    take: &SensorTake,
    c: &JointCentres,
    axes: &ExtremityAxesFit,
) -> Vec<[DVec3; N_POINTS]> {
    use SensorJoint as J;
    let s = size_factor(c);
    let len = |p: Point| p.standard_bone_length() * s;
    (0..c.n_frames.min(take.n_frames))
        .map(|f| {
            let j = |x: J| c.position(f, x);
            let mut out = [DVec3::ZERO; N_POINTS];
            let mut set = |p: Point, v: DVec3| out[p.index()] = v;
            set(Point::Waist, 0.5 * (j(J::RHip) + j(J::LHip)));
            for x in J::ALL {
                if let Some(p) = x.body_point() {
                    set(p, j(x));
                }
            }
            let head_dir = take.orientation(f, Segment::Head) * axes.head;
            let head = j(J::Neck) + head_dir * len(Point::Head);
            set(Point::Head, head);
            set(Point::HeadTop, head + head_dir * len(Point::HeadTop));
            for (p, base, seg, axis) in [
                (Point::RHand, J::RWrist, Segment::RHand, axes.r_hand),
                (Point::LHand, J::LWrist, Segment::LHand, axes.l_hand),
                (Point::RToe, J::RAnkle, Segment::RFoot, axes.r_foot),
                (Point::LToe, J::LAnkle, Segment::LFoot, axes.l_foot),
            ] {
                set(p, j(base) + take.orientation(f, seg) * axis * len(p));
            }
            out
        })
        .collect()
}

/// A sensor take standardised, with what was estimated on the way.
#[derive(Debug, Clone)]
pub struct SensorStandardised {
    /// The standardised take (body map [`SENSOR_BODY_MAP`]).
    pub take: StandardisedTake,
    /// The joint centres (world frame, metres) and their fits.
    pub centres: JointCentres,
    /// The extremity axes used.
    pub axes: ExtremityAxesFit,
    /// The take's measured position noise, mm per axis ([`smooth::noise_mm`]),
    /// that the body points were smoothed for.
    pub noise_mm: f64,
}

/// Joint centres -> body points -> [`standardise_points`], exactly as for
/// skeletal data. `params.metres_per_unit` is ignored: the file states its unit.
/// The centres come from this take alone (per-take estimate).
pub fn standardise_sensors(
    take: &SensorTake,
    params: &StandardiseParams,
    mode: ExtremityAxes,
) -> Result<SensorStandardised, SensorStandardiseError> {
    let centres = estimate_joint_centres(take)?;
    let axes = extremity_axes(take, &centres, mode);
    standardise_with_centres(take, centres, &axes, params)
}

/// As [`standardise_sensors`], with centres already estimated (e.g. from a
/// session's [`Calibration`](super::calibration::Calibration) via
/// [`centres_from_fits`](super::joint_centres::centres_from_fits)). The body
/// points are smoothed by the take's measured jitter ([`super::smooth`]).
/// `axes` from [`extremity_axes`] or, for a session, [`extremity_axes_session`].
pub fn standardise_with_centres(
    take: &SensorTake,
    centres: JointCentres,
    axes: &ExtremityAxesFit,
    params: &StandardiseParams,
) -> Result<SensorStandardised, SensorStandardiseError> {
    let axes = *axes;
    let mut raw = body_points(take, &centres, &axes);
    let noise = smooth::noise_mm(take);
    if noise >= smooth::MIN_NOISE_MM {
        smooth::smooth_points_adaptive(&mut raw, noise / 1000.0, take.fps, smooth::ICI_GAMMA);
    }
    let s = size_factor(&centres);
    let w = Point::Waist.standard_position();
    let rest: [DVec3; N_POINTS] =
        std::array::from_fn(|i| (Point::ALL[i].standard_position() - w) * s);
    let st = standardise_points(
        &raw,
        &rest,
        take.fps,
        take.metres_per_unit,
        SENSOR_BODY_MAP,
        params,
    )?;
    Ok(SensorStandardised {
        take: st,
        centres,
        axes,
        noise_mm: noise,
    })
}
