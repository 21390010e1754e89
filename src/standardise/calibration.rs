//! Sensor-to-joint offsets estimated once from one or more takes (a *session*):
//! method.md eqs 1-3 stacked over every frame of every take, solved robustly.
//!
//! Why: the paper's per-take least squares cannot see a joint centre along an
//! axis the joint does not turn about (a knee in a hand wave, the hinge axis of
//! every knee and elbow). Sensors that stay attached between takes keep their
//! offsets `c` (in sensor i's frame) and `l` (sensor j's frame), so frames of
//! every take of a session constrain the same six unknowns.
//!
//! Per joint:
//! 1. Normal equations `N x = r` of `[R_ik  -R_jk] [c; l] = -(p_ik - p_jk)`
//!    summed over frames with weights `w_k` (metres, world frame).
//! 2. `N`'s eigen-directions `v` with eigenvalue `lambda`: the rotation spread
//!    along `v` is `sqrt(lambda / W)` radians (`W` = sum of weights).
//!    Orientation jitter (per axis, from the second differences of the
//!    relative rotation) adds `W jitter^2` to every eigenvalue; it is removed,
//!    so that an axis whose only spread is noise counts as still. The solution
//!    takes the data's value along well-spread directions and a prior along
//!    weak ones, blended by `lambda^2 / (lambda^2 + mu^2)` with
//!    `mu = max(W min_spread^2, sigma^2 / prior_sd^2)` (sigma: robust per-axis
//!    scale of the residuals, metres; [`CalibrationParams`]). The prior is
//!    `c = l = 0`, i.e. along a weak direction the point nearest the midpoint
//!    of the two sensors (the paper's Tikhonov choice).
//! 3. Outlier-resistant weights (Huber: 1 up to `huber` times the median
//!    residual, then decreasing as 1/residual), a few reweighting passes.
//! 4. Hinges (knees, elbows): see [`super::hinge`]; the weak direction is the
//!    hinge axis and the centre is placed where it meets the bone line.
//!
//! Observability of a joint is the smallest spread (radians); a joint is
//! *determined* when its second-smallest spread is at least
//! [`CalibrationParams::observable_rad`] and either its smallest is too or it
//! is a hinge placed on its axis.

use super::hinge;
use super::joint_centres::{JointCentreError, JointFit, N_JOINTS, SensorJoint};
use crate::formats::sensors::{N_SEGMENTS, SensorTake};
use glam::{DMat3, DVec3};

/// Options of the calibration; every default is stated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationParams {
    /// Reweighting passes of the robust fit (default 2; 0: plain least squares).
    pub robust_passes: usize,
    /// Huber threshold in multiples of the median residual (default 2.5).
    pub huber: f64,
    /// Rotation spread, radians, below which a direction follows the prior even
    /// without noise (default 1e-4).
    pub min_spread_rad: f64,
    /// Rotation spread, radians, needed to call a direction observed (default 0.05).
    pub observable_rad: f64,
    /// Place knees and elbows on their hinge axis (default true).
    pub hinge: bool,
    /// Prior standard deviation of the centre along a weak direction, metres
    /// (default 0.03): the data's share of a direction with eigenvalue
    /// `lambda` is set against `mu = sigma^2 / prior_sd_m^2`.
    pub prior_sd_m: f64,
}

impl Default for CalibrationParams {
    fn default() -> Self {
        CalibrationParams {
            robust_passes: 2,
            huber: 2.5,
            min_spread_rad: 1e-4,
            observable_rad: 0.05,
            hinge: true,
            prior_sd_m: 0.03,
        }
    }
}

/// The offsets of one session, and how well each is determined.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// One fit per joint, in [`SensorJoint::ALL`] order.
    pub fits: [JointFit; N_JOINTS],
    /// Takes used.
    pub takes: usize,
    /// Frames used (all takes).
    pub frames: usize,
}

impl Calibration {
    /// Joints whose centre the data does not determine (see the module doc).
    pub fn undetermined(&self) -> Vec<SensorJoint> {
        self.fits
            .iter()
            .filter(|f| !f.determined)
            .map(|f| f.joint)
            .collect()
    }
}

/// A take's rotation matrices (world <- sensor), `[f * N_SEGMENTS + s]`.
struct Rotations<'a> {
    take: &'a SensorTake,
    r: Vec<DMat3>,
}

impl<'a> Rotations<'a> {
    fn new(take: &'a SensorTake) -> Option<Self> {
        let n = take.n_frames * N_SEGMENTS;
        if take.positions.len() < n || take.orientations.len() < n {
            return None;
        }
        Some(Rotations {
            take,
            r: take.orientations[..n]
                .iter()
                .map(|q| DMat3::from_quat(*q))
                .collect(),
        })
    }
}

/// Eigen-decomposition of a symmetric 6x6 matrix by cyclic Jacobi sweeps:
/// eigenvalues ascending, `vectors[k]` the unit eigenvector of `values[k]`.
#[allow(clippy::needless_range_loop)]
pub(crate) fn eigen6(m: &[[f64; 6]; 6]) -> ([f64; 6], [[f64; 6]; 6]) {
    let mut a = *m;
    let mut v = [[0.0f64; 6]; 6];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let scale: f64 = (0..6).map(|i| a[i][i].abs()).sum::<f64>().max(1e-300);
    for _ in 0..50 {
        let mut off = 0.0;
        for (p, row) in a.iter().enumerate() {
            for x in &row[p + 1..] {
                off += x * x;
            }
        }
        if off.is_nan() || off <= 1e-30 * scale * scale {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = if theta == 0.0 {
                    1.0
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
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
                for row in v.iter_mut() {
                    let vp = row[p];
                    let vq = row[q];
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut idx: [usize; 6] = [0, 1, 2, 3, 4, 5];
    idx.sort_by(|&x, &y| a[x][x].total_cmp(&a[y][y]));
    let values = idx.map(|i| a[i][i]);
    let vectors = idx.map(|i| std::array::from_fn(|r| v[r][i]));
    (values, vectors)
}

/// One joint's weighted normal equations.
struct Normal {
    n: [[f64; 6]; 6],
    rhs: [f64; 6],
    w: f64,
}

/// One joint's per-frame terms over every frame of the session, fixed over
/// the reweighting passes: the relative rotation `M = R_i^T R_j`,
/// `u = R_i^T (p_i - p_j)` and `v = M^T u = R_j^T (p_i - p_j)`. The normal
/// equations are then weighted sums of them, and the distance between the two
/// sides' centres is `|R_i c + p_i - R_j l - p_j| = |c - M l + u|` (rotations
/// keep lengths), so each pass costs a few multiply-adds per frame.
struct JointFrames {
    m: Vec<DMat3>,
    u: Vec<DVec3>,
    v: Vec<DVec3>,
}

impl JointFrames {
    fn new(rots: &[Rotations], joint: SensorJoint, n_frames: usize) -> Self {
        let (si, sj) = joint.segments();
        let mut out = JointFrames {
            m: Vec::with_capacity(n_frames),
            u: Vec::with_capacity(n_frames),
            v: Vec::with_capacity(n_frames),
        };
        for t in rots {
            for f in 0..t.take.n_frames {
                let ri = t.r[f * N_SEGMENTS + si.index()];
                let rj = t.r[f * N_SEGMENTS + sj.index()];
                let d = t.take.position(f, si) - t.take.position(f, sj);
                out.m.push(ri.transpose() * rj);
                out.u.push(ri.transpose() * d);
                out.v.push(rj.transpose() * d);
            }
        }
        out
    }
}

fn accumulate(jf: &JointFrames, weights: &[f64]) -> Normal {
    let mut s = DMat3::ZERO;
    let mut bi = DVec3::ZERO;
    let mut bj = DVec3::ZERO;
    let mut w = 0.0;
    for (((m, u), v), &wk) in jf.m.iter().zip(&jf.u).zip(&jf.v).zip(weights) {
        if wk == 0.0 {
            continue;
        }
        // b = -(p_i - p_j) w: R_i^T b = -w u, -R_j^T b = w v.
        s += *m * wk;
        bi -= *u * wk;
        bj += *v * wk;
        w += wk;
    }
    let mut n = [[0.0f64; 6]; 6];
    for r in 0..3 {
        n[r][r] = w;
        n[r + 3][r + 3] = w;
        for c in 0..3 {
            // DMat3 is column-major: s.col(c)[r] is row r, column c.
            let v = -s.col(c)[r];
            n[r][c + 3] = v;
            n[c + 3][r] = v;
        }
    }
    Normal {
        n,
        rhs: [bi.x, bi.y, bi.z, bj.x, bj.y, bj.z],
        w,
    }
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The blended solve of the module doc; returns `x` and the data share `g` of
/// each eigen-direction.
fn solve(
    values: &[f64; 6],
    vectors: &[[f64; 6]; 6],
    rhs: &[f64; 6],
    prior: &[f64; 6],
    mu: f64,
) -> ([f64; 6], [f64; 6]) {
    let mut x = [0.0f64; 6];
    let mut g = [0.0f64; 6];
    for k in 0..6 {
        let lam = values[k].max(0.0);
        let v = &vectors[k];
        let denom = lam * lam + mu * mu;
        let y = if denom > 0.0 {
            (lam * dot6(v, rhs) + mu * mu * dot6(v, prior)) / denom
        } else {
            dot6(v, prior)
        };
        g[k] = if denom > 0.0 { lam * lam / denom } else { 0.0 };
        for (xi, vi) in x.iter_mut().zip(v) {
            *xi += y * vi;
        }
    }
    (x, g)
}

/// Per-frame distances between the two sides' centres, metres.
fn distances(jf: &JointFrames, c: DVec3, l: DVec3, out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        jf.m.iter()
            .zip(&jf.u)
            .map(|(m, u)| (c - *m * l + *u).length()),
    );
}

/// Orientation jitter of a joint, radians per axis, from the second
/// differences `d` of the relative rotation `R_i^T R_j` (rotation vectors
/// between consecutive frames): the smallest eigenvalue of their second-moment
/// matrix over 6 (its value for white noise). The smallest, so that a hinge's
/// own flexion (one axis) and a joint's motion in general count as little as
/// possible.
#[allow(clippy::needless_range_loop)]
fn relative_jitter(rots: &[Rotations], joint: SensorJoint) -> f64 {
    let (si, sj) = joint.segments();
    let mut m = DMat3::ZERO;
    let mut n_d = 0usize;
    for t in rots {
        let n = t.take.n_frames;
        if n < 3 {
            continue;
        }
        let rel = |f: usize| t.take.orientation(f, si).inverse() * t.take.orientation(f, sj);
        let mut prev_q = rel(0);
        let mut prev_step: Option<DVec3> = None;
        for f in 1..n {
            let q = rel(f);
            let mut dq = prev_q.inverse() * q;
            if dq.w < 0.0 {
                dq = -dq;
            }
            let step = dq.to_scaled_axis();
            if let Some(p) = prev_step {
                let a = step - p;
                m += DMat3::from_cols(a * a.x, a * a.y, a * a.z);
                n_d += 1;
            }
            prev_step = Some(step);
            prev_q = q;
        }
    }
    if n_d == 0 {
        return 0.0;
    }
    let m = m * (1.0 / n_d as f64);
    let big = m.col(0).x + m.col(1).y + m.col(2).z + 1.0;
    let mut m6 = [[0.0f64; 6]; 6];
    for (r, row) in m6.iter_mut().enumerate() {
        if r < 3 {
            for c in 0..3 {
                row[c] = m.col(c)[r];
            }
        } else {
            row[r] = big;
        }
    }
    let v = (eigen6(&m6).0[0].max(0.0) / 6.0).sqrt();
    if v.is_finite() { v } else { 0.0 }
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    let m = s.len() / 2;
    let (_, x, _) = s.select_nth_unstable_by(m, |a, b| a.total_cmp(b));
    *x
}

/// A joint's fit before hinge placement, with what hinge placement needs.
pub(crate) struct RawFit {
    pub fit: JointFit,
    /// Eigenvector of the weakest direction (c part, l part).
    pub weak: (DVec3, DVec3),
    /// Data share along the weakest direction (0: prior only, 1: data only).
    pub weak_share: f64,
}

fn fit_one(
    rots: &[Rotations],
    joint: SensorJoint,
    n_frames: usize,
    p: &CalibrationParams,
) -> Option<RawFit> {
    let mut weights = vec![1.0f64; n_frames];
    let mut d = Vec::with_capacity(n_frames);
    let prior = [0.0f64; 6];
    let mut mu_noise = 0.0f64;
    let jitter = relative_jitter(rots, joint);
    let mut last = None;
    let jf = JointFrames::new(rots, joint, n_frames);
    for pass in 0..=p.robust_passes {
        let nm = accumulate(&jf, &weights);
        if nm.w.is_nan() || nm.w <= 0.0 {
            return None;
        }
        let (values, vectors) = eigen6(&nm.n);
        // Orientation jitter adds `jitter^2` to every direction's spread^2
        // (the mean relative rotation shrinks by 1 - jitter^2): remove it so
        // that a still axis is not fitted to the noise.
        let floor = nm.w * jitter * jitter;
        let data_values = values.map(|v| (v - floor).max(0.0));
        let mu = (nm.w * p.min_spread_rad * p.min_spread_rad).max(mu_noise);
        let (x, g) = solve(&data_values, &vectors, &nm.rhs, &prior, mu);
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        let c = DVec3::new(x[0], x[1], x[2]);
        let l = DVec3::new(x[3], x[4], x[5]);
        distances(&jf, c, l, &mut d);
        let med = median(&d);
        // Chi distribution with 3 degrees of freedom: median = 1.538 sigma.
        let sigma = med / 1.538;
        let w_sum: f64 = weights.iter().sum();
        let sq: f64 = d.iter().zip(&weights).map(|(x, w)| w * x * x).sum();
        let residual_mm = (sq / w_sum.max(1e-300)).sqrt() * 1000.0;
        let spread = |k: usize| (data_values[k] / nm.w).sqrt();
        let v0 = vectors[0];
        last = Some(RawFit {
            fit: JointFit {
                joint,
                c,
                l,
                residual_mm,
                observability: spread(0),
                second_observability: spread(1),
                hinge: false,
                determined: false,
            },
            weak: (
                DVec3::new(v0[0], v0[1], v0[2]),
                DVec3::new(v0[3], v0[4], v0[5]),
            ),
            weak_share: g[0],
        });
        if pass == p.robust_passes {
            break;
        }
        mu_noise = if p.prior_sd_m > 0.0 {
            (sigma / p.prior_sd_m).powi(2)
        } else {
            0.0
        };
        let cut = p.huber * med;
        for (w, x) in weights.iter_mut().zip(&d) {
            *w = if *x <= cut || cut <= 0.0 {
                1.0
            } else {
                cut / x
            };
        }
    }
    last.filter(|r| r.fit.residual_mm.is_finite())
}

/// Calibrates the 14 joints from every frame of `takes` (one session).
pub fn calibrate(
    takes: &[&SensorTake],
    p: &CalibrationParams,
) -> Result<Calibration, JointCentreError> {
    let rots: Vec<Rotations> = takes
        .iter()
        .filter(|t| t.n_frames > 0)
        .map(|t| Rotations::new(t).ok_or(JointCentreError::Empty))
        .collect::<Result<_, _>>()?;
    let n_frames: usize = rots.iter().map(|t| t.take.n_frames).sum();
    if n_frames == 0 {
        return Err(JointCentreError::Empty);
    }
    // Joints are independent: fit them in parallel (each fit is the same
    // sequential computation, so results do not depend on the thread count).
    use rayon::prelude::*;
    let fitted: Vec<Option<RawFit>> = SensorJoint::ALL
        .par_iter()
        .map(|&j| fit_one(&rots, j, n_frames, p))
        .collect();
    let mut raw = Vec::with_capacity(N_JOINTS);
    for (j, f) in SensorJoint::ALL.iter().zip(fitted) {
        raw.push(f.ok_or(JointCentreError::Degenerate(j.name()))?);
    }
    let hinged = if p.hinge {
        hinge::place_hinges(&raw, p)
    } else {
        [None; N_JOINTS]
    };
    let fits: [JointFit; N_JOINTS] = std::array::from_fn(|i| {
        let r = &raw[i];
        let mut f = r.fit;
        if let Some((c, l)) = hinged[i] {
            f.c = c;
            f.l = l;
            f.hinge = true;
        }
        f.determined = f.second_observability >= p.observable_rad
            && (f.observability >= p.observable_rad || f.hinge);
        f
    });
    Ok(Calibration {
        fits,
        takes: rots.len(),
        frames: n_frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn eigen6_diagonalises() {
        let mut m = [[0.0f64; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] = 1.0 / (1.0 + i as f64 + j as f64);
            }
            m[i][i] += i as f64;
        }
        let (vals, vecs) = eigen6(&m);
        for k in 0..6 {
            for i in 0..6 {
                let mv: f64 = (0..6).map(|j| m[i][j] * vecs[k][j]).sum();
                assert!((mv - vals[k] * vecs[k][i]).abs() < 1e-9);
            }
        }
        assert!(vals.windows(2).all(|w| w[0] <= w[1]));
    }
}
