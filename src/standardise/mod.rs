//! Standardisation: from a parsed take to a performer-independent body.
//!
//! Steps (method.md section 2): forward kinematics in metres (`units` finds the
//! length unit when the file does not state it), the body map places the paper's
//! points, and `scale` gives every bone the standard body's length along its
//! current direction. Swing rotations against the standard rest directions and
//! facing normalisation depend on the basic motion's frames, so they live in
//! `features`. Sensor takes (`formats::sensors`) get their joint centres from
//! `joint_centres` (eqs 1-4) and their body points from `from_sensors`. The result, [`StandardisedTake`], is what the store keeps.

pub mod calibration;
pub mod from_sensors;
pub mod hinge;
pub mod joint_centres;
pub mod plausible;
pub mod reference_pose;
pub mod scale;
pub mod smooth;
pub mod stored_fits;
pub mod take;
pub mod units;

pub use take::{
    StandardiseError, StandardiseParams, StandardisedTake, standardise, standardise_points,
};
