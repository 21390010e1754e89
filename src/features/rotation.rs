//! Joint rotations from bone directions (method.md section 2, "Angle").

use glam::{DMat3, DQuat, DVec3};

/// The swing rotation that turns rest direction `q` into current direction `v`
/// (axis `q x v`, angle `arccos(q.v)`), as a matrix. Opposite directions turn
/// about an axis perpendicular to `q`; a zero `v` gives the identity.
pub fn swing(q: DVec3, v: DVec3) -> DMat3 {
    match (q.try_normalize(), v.try_normalize()) {
        (Some(q), Some(v)) => DMat3::from_quat(DQuat::from_rotation_arc(q, v)),
        _ => DMat3::IDENTITY,
    }
}

/// The waist's full frame: columns left (+x), up (+y), forward (+z), from the
/// spine (`up` = neck base - waist) and the hip axis (`left` = left hip - right hip).
/// The standard body at rest gives nearly the identity.
pub fn waist_frame(up: DVec3, left: DVec3) -> DMat3 {
    let Some(u) = up.try_normalize() else {
        return DMat3::IDENTITY;
    };
    let Some(l) = (left - u * left.dot(u)).try_normalize() else {
        return DMat3::IDENTITY;
    };
    DMat3::from_cols(l, u, l.cross(u))
}

/// Yaw (radians about +y) of the body's forward direction `(left_hip - right_hip) x up`;
/// `Ry(-yaw)` turns the body to face +z. 0 when the hips are vertical.
pub fn facing_yaw(left_hip: DVec3, right_hip: DVec3) -> f64 {
    let f = (left_hip - right_hip).cross(DVec3::Y);
    if f.x == 0.0 && f.z == 0.0 {
        0.0
    } else {
        f.x.atan2(f.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swing_turns_q_into_v() {
        let q = DVec3::new(0.0, -1.0, 0.0);
        for v in [DVec3::X, DVec3::new(0.3, 0.2, -0.9), -q, q] {
            let r = swing(q, v);
            assert!((r * q - v.normalize()).length() < 1e-12, "{v}");
        }
    }

    #[test]
    fn facing_plus_z_has_zero_yaw() {
        assert!(facing_yaw(DVec3::X, DVec3::ZERO).abs() < 1e-15);
        // Left hip towards -z: the body faces +x.
        let yaw = facing_yaw(-DVec3::Z, DVec3::ZERO);
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let fwd = DVec3::new(yaw.sin(), 0.0, yaw.cos());
        let back = DMat3::from_rotation_y(-yaw) * fwd;
        assert!((back - DVec3::Z).length() < 1e-12);
    }
}
