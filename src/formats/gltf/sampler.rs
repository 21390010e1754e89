//! Animation samplers (LINEAR, STEP, CUBICSPLINE) evaluated at any time, and
//! the frame rate a glTF animation is resampled to.
//!
//! glTF keys are times in seconds, not frames; a take needs frames at one
//! rate. The rate is the keys' own: that of the animation's densest channel
//! (its keys less one over its duration), at most [`MAX_RATE_HZ`], snapped to
//! a whole number of frames per second when within 0.1 % of one. Exporters
//! bake at the scene rate (24, 30, 60 Hz), so every key falls on a frame and
//! nothing is invented or averaged away; sparse channels are interpolated by
//! their sampler. A channel's mean interval, unlike its shortest one, is
//! not thrown off by the f32 rounding of key times late in a long take or by
//! the doubled keys exporters write for a jump. A sample time within 10⁻⁶
//! relative of a key is that key's time (f32 key times against f64 frames).

use glam::{DQuat, DVec3};

/// The highest rate a glTF animation is resampled to, Hz (motion capture
/// beyond 240 Hz is rare, and the features resample lower).
pub(super) const MAX_RATE_HZ: f64 = 240.0;

/// The rate when no two keys differ in time (a one-pose animation), Hz.
pub(super) const DEFAULT_RATE_HZ: f64 = 30.0;

/// How a sampler interpolates (glTF `interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interp {
    /// Linear (slerp for rotations).
    Linear,
    /// The previous key's value.
    Step,
    /// Cubic Hermite with in and out tangents per key.
    CubicSpline,
}

/// One channel's keys: `times` strictly increasing, `values` `width`
/// components per key (three values per key for CUBICSPLINE: in-tangent,
/// value, out-tangent).
#[derive(Debug, Clone)]
pub(super) struct Curve {
    pub times: Vec<f64>,
    pub values: Vec<f64>,
    pub width: usize,
    pub interp: Interp,
}

impl Curve {
    fn value(&self, k: usize, which: usize) -> &[f64] {
        let w = self.width;
        let per = if self.interp == Interp::CubicSpline {
            3
        } else {
            1
        };
        let at = (k * per + if per == 3 { which } else { 0 }) * w;
        &self.values[at..at + w]
    }

    /// The curve at time `t` (seconds), held at the first and last key
    /// outside them; `w` components.
    pub fn sample(&self, t: f64) -> Vec<f64> {
        let n = self.times.len();
        let eps = 1e-6 * t.abs().max(1.0);
        let near = self.times.partition_point(|&x| x < t - eps);
        let t = match self.times.get(near) {
            Some(&key) if (key - t).abs() <= eps => key,
            _ => t,
        };
        if t <= self.times[0] || n == 1 {
            return self.value(0, 1).to_vec();
        }
        if t >= self.times[n - 1] {
            return self.value(n - 1, 1).to_vec();
        }
        // The key interval [k, k+1] holding t.
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let s = (t - t0) / dt;
        match self.interp {
            Interp::Step => self.value(k, 1).to_vec(),
            Interp::Linear => {
                let (a, b) = (self.value(k, 1), self.value(k + 1, 1));
                if self.width == 4 {
                    let qa = DQuat::from_xyzw(a[0], a[1], a[2], a[3]).normalize();
                    let qb = DQuat::from_xyzw(b[0], b[1], b[2], b[3]).normalize();
                    qa.slerp(qb, s).to_array().to_vec()
                } else {
                    a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect()
                }
            }
            Interp::CubicSpline => {
                let (v0, b0) = (self.value(k, 1), self.value(k, 2));
                let (a1, v1) = (self.value(k + 1, 0), self.value(k + 1, 1));
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                (0..self.width)
                    .map(|c| h00 * v0[c] + h10 * dt * b0[c] + h01 * v1[c] + h11 * dt * a1[c])
                    .collect()
            }
        }
    }
}

/// The rate of an animation's curves (see the module docs), Hz.
pub(super) fn rate_of(curves: &[&Curve]) -> f64 {
    let min_dt = curves
        .iter()
        .filter(|c| c.times.len() > 1)
        .map(|c| (c.times[c.times.len() - 1] - c.times[0]) / (c.times.len() - 1) as f64)
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !min_dt.is_finite() {
        return DEFAULT_RATE_HZ;
    }
    let rate = (1.0 / min_dt).min(MAX_RATE_HZ);
    let whole = rate.round();
    if whole >= 1.0 && ((rate - whole) / whole).abs() < 1e-3 {
        whole
    } else {
        rate.max(*crate::formats::options::FRAME_RATE_HZ.start())
    }
}

/// A curve's value as a vector (translation, scale).
pub(super) fn vec3(v: &[f64]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

/// A curve's value as a unit quaternion (glTF order x, y, z, w); a zero
/// quaternion is the identity.
pub(super) fn quat(v: &[f64]) -> DQuat {
    let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
    if q.length_squared() > 1e-24 {
        q.normalize()
    } else {
        DQuat::IDENTITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(interp: Interp, times: Vec<f64>, values: Vec<f64>, width: usize) -> Curve {
        Curve {
            times,
            values,
            width,
            interp,
        }
    }

    #[test]
    fn linear_and_step_between_keys() {
        let c = curve(
            Interp::Linear,
            vec![0.0, 1.0],
            vec![0.0, 0.0, 0.0, 2.0, 4.0, 6.0],
            3,
        );
        assert_eq!(c.sample(0.25), vec![0.5, 1.0, 1.5]);
        assert_eq!(c.sample(-1.0), vec![0.0, 0.0, 0.0]);
        assert_eq!(c.sample(5.0), vec![2.0, 4.0, 6.0]);
        let s = Curve {
            interp: Interp::Step,
            ..c
        };
        assert_eq!(s.sample(0.99), vec![0.0, 0.0, 0.0]);
        assert_eq!(s.sample(1.0), vec![2.0, 4.0, 6.0]);
        // A frame time a rounding short of a key is the key.
        assert_eq!(s.sample(1.0 - 1e-8), vec![2.0, 4.0, 6.0]);
    }

    #[test]
    fn linear_rotation_is_slerp() {
        let q0 = DQuat::IDENTITY;
        let q1 = DQuat::from_rotation_y(1.0);
        let mut v = q0.to_array().to_vec();
        v.extend(q1.to_array());
        let c = curve(Interp::Linear, vec![0.0, 2.0], v, 4);
        let q = quat(&c.sample(0.5));
        assert!(q.angle_between(DQuat::from_rotation_y(0.25)) < 1e-12);
    }

    /// A Hermite spline with the derivative as tangents reproduces a cubic
    /// polynomial exactly between its keys.
    #[test]
    fn cubic_spline_reproduces_a_cubic() {
        let f = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t * t;
        let df = |t: f64| -2.0 + 1.5 * t * t;
        let times = vec![0.0, 0.7, 2.0];
        let mut values = Vec::new();
        for &t in &times {
            values.extend([df(t), f(t), df(t)]);
        }
        let c = curve(Interp::CubicSpline, times, values, 1);
        for t in [0.1, 0.35, 0.69, 1.2, 1.9] {
            assert!((c.sample(t)[0] - f(t)).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn rate_is_the_keys_own() {
        let t30: Vec<f64> = (0..10).map(|k| (k as f32 / 30.0) as f64).collect();
        let c = curve(Interp::Linear, t30, vec![0.0; 10], 1);
        assert_eq!(rate_of(&[&c]), 30.0);
        let late: Vec<f64> = (30_000..30_010).map(|k| (k as f32 / 30.0) as f64).collect();
        let c = curve(Interp::Linear, late, vec![0.0; 10], 1);
        assert_eq!(rate_of(&[&c]), 30.0);
        let sparse = curve(Interp::Step, vec![0.0, 0.5, 0.500001, 3.0], vec![0.0; 4], 1);
        assert_eq!(rate_of(&[&sparse]), 1.0);
        let one = curve(Interp::Step, vec![0.0], vec![0.0], 1);
        assert_eq!(rate_of(&[&one]), DEFAULT_RATE_HZ);
    }
}
