//! The trained model: vocabulary, classes with P(w), CLAFIC bases and Z-norm statistics.

use super::dictionary::Dictionary;
use super::{IndexError, check_rows};
use crate::subspace::factor_space::{coordinates, scaled_rows, shared_basis};
use crate::subspace::{
    ClaficParams, DimRule, FactorSpace, RbfMap, RbfParams, Scaling, SharedBasis,
};
use crate::words::{ArrowSide, ClassKey, ClassMode, Term, Vocabulary, classes_of, tokenize_with};
use std::collections::{BTreeMap, HashMap};

/// Weight of a class in the query score (eq 11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Weighting {
    /// Every class weighs 1.
    None,
    /// `-ln P(w)`: rare pairs say more (the paper).
    NegLogP,
}

/// Everything that shapes training and the default query.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Config {
    /// CLAFIC hyper-parameters (kappa, d rule, scaling of x).
    pub clafic: ClaficParams,
    /// Default query mode (pairs, single words, direction-aware pairs).
    /// Single-word and pair classes are always trained; direction-aware pairs only
    /// when this is `DirectedPairs` or `train_directed` is set.
    pub mode: ClassMode,
    /// Also train direction-aware pair classes.
    pub train_directed: bool,
    /// Default class weighting.
    pub weighting: Weighting,
    /// Default: ZT-normalise scores (method.md section 12).
    pub zt_norm: bool,
    /// A class joins the T-norm cohort when it has at least this many training motions.
    pub min_tnorm_count: usize,
    /// Classes with fewer training motions are not trained at all.
    pub min_class_count: usize,
    /// Largest similarity error accepted from truncating the factor `U = B C` to its
    /// leading directions (relative to each training row's largest similarity, measured
    /// on the training set). 0 keeps the factor exact. Rows cost `2 r (dim + sum d)`
    /// flops on the factored route, and r = the number of training motions is far more
    /// directions than the data needs: on HDM05 whole-body the default keeps about half
    /// of the 225 (see the dictionary bench and docs/performance.md for the AP check).
    pub factor_tol: f64,
    /// RBF-kernel CLAFIC ([`crate::subspace::kernel`]): rows are mapped by a Nystrom
    /// map fitted on the training rows (unit-length scaled before the map), and the
    /// subspaces live in the map's space, where rows are scored unscaled. `None` =
    /// linear CLAFIC on the features themselves.
    #[serde(default)]
    pub kernel: Option<RbfParams>,
}

impl Config {
    /// Configuration "V", the best measured one (method.md section 12): unit-length x,
    /// smallest d with a(d) >= 0.95, pairs, -log P weights, ZT-norm.
    pub fn default_v() -> Self {
        Self {
            clafic: ClaficParams::new()
                .kappa(0.95)
                .rule(DimRule::SmallestAbove)
                .scaling(Scaling::UnitLength),
            mode: ClassMode::Pairs,
            train_directed: false,
            weighting: Weighting::NegLogP,
            zt_norm: true,
            min_tnorm_count: 5,
            min_class_count: 1,
            factor_tol: FACTOR_TOL_DEFAULT,
            kernel: Some(RbfParams::default()),
        }
    }

    /// The paper's literal method: raw x, largest d with a(d) <= 0.9, pairs, -log P,
    /// no ZT-norm.
    pub fn paper() -> Self {
        Self {
            clafic: ClaficParams::paper(),
            zt_norm: false,
            kernel: None,
            ..Self::default_v()
        }
    }

    fn check(&self) -> Result<(), IndexError> {
        self.clafic.check()?;
        if let Some(k) = &self.kernel {
            k.check()?;
            if self.clafic.scaling != Scaling::UnitLength {
                return Err(IndexError::Config(
                    "the RBF kernel needs unit-length scaling",
                ));
            }
        }
        if self.min_class_count == 0 {
            return Err(IndexError::Config("min_class_count must be >= 1"));
        }
        if !(self.factor_tol.is_finite() && (0.0..1.0).contains(&self.factor_tol)) {
            return Err(IndexError::Config("factor_tol must be in [0, 1)"));
        }
        Ok(())
    }

    fn directed(&self) -> bool {
        self.train_directed || self.mode == ClassMode::DirectedPairs
    }
}

impl Default for Config {
    fn default() -> Self {
        Self::default_v()
    }
}

/// One class of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassInfo {
    /// The word, pair or directed pair.
    pub key: ClassKey,
    /// Training motions whose name contains the class.
    pub count: u32,
    /// `P(w) = count / training motions`.
    pub prob: f64,
    /// Subspace size d_j.
    pub d: u32,
    /// First column of this class's basis in [`Model::basis`].
    pub offset: u32,
    /// Mean of this class's similarity over the training motions (Z-norm).
    pub z_mean: f32,
    /// Standard deviation of the same (population; floored at [`Z_STD_FLOOR`]).
    pub z_std: f32,
}

/// Smallest Z-norm standard deviation used (similarity units), so a class whose
/// similarity is constant over the training set does not divide by zero.
pub const Z_STD_FLOOR: f32 = 1e-6;

/// A trained model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) config: Config,
    pub(crate) vocabulary: Vocabulary,
    pub(crate) n_train: usize,
    /// Dimension of the space the bases live in: the features', or the kernel map's
    /// output (then rows enter through [`Model::kernel`]).
    pub(crate) dim: usize,
    /// Dimension of the feature rows the model takes (`dim` without a kernel).
    pub(crate) input_dim: usize,
    /// The Nystrom map of RBF-kernel CLAFIC (`Config::kernel`).
    pub(crate) kernel: Option<RbfMap>,
    pub(crate) classes: Vec<ClassInfo>,
    pub(crate) index: HashMap<ClassKey, usize>,
    /// dim x total_d, column-major (basis vector c is `basis[c*dim..(c+1)*dim]`).
    pub(crate) basis: Vec<f32>,
    pub(crate) total_d: usize,
    /// For each mode code: classes of that mode with count >= min_tnorm_count.
    pub(crate) cohorts: [Vec<u32>; 3],
    /// Optional factorisation `U = B C` used to compute dictionary rows faster.
    pub(crate) factored: Option<Factored>,
    /// The bases packed for the AMX route, built on first use.
    pub(crate) tiles: super::tile_route::TileCache,
    /// Distinct training names as sorted distinct words, with how many motions bore
    /// each (sub-query ranking, [`super::sub_query`]); empty for models written
    /// before version 3.
    pub(crate) names: Vec<(Vec<String>, u32)>,
}

/// Every basis vector lies in the span of the (scaled) training vectors, whose rank r is
/// at most the number of training motions. With B (dim x r, orthonormal) spanning it and
/// `C = B^T U` (r x sum d), `x^T U = (x^T B) C` costs `dim r + r sum d` multiply-adds per
/// row instead of `dim sum d`: about 3x fewer for 250 motions, 1750 dims, sum d ~ 1500.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Factored {
    pub r: usize,
    /// dim x r, column-major.
    pub b: Vec<f32>,
    /// r x total_d, column-major.
    pub c: Vec<f32>,
}

impl Factored {
    /// `B C`, `dim x total_d` column-major: the basis the factored route really uses.
    pub(crate) fn product(&self, dim: usize, total_d: usize) -> Vec<f32> {
        use faer::linalg::matmul::matmul;
        use faer::{Accum, MatMut, MatRef, Par};
        let mut out = vec![0.0f32; dim * total_d];
        let b = MatRef::from_column_major_slice(&self.b, dim, self.r);
        let c = MatRef::from_column_major_slice(&self.c, self.r, total_d);
        matmul(
            MatMut::from_column_major_slice_mut(&mut out, dim, total_d),
            Accum::Replace,
            b,
            c,
            1.0f32,
            Par::Seq,
        );
        out
    }
}

/// Largest |U - B C| entry accepted for the exact factored route (basis vectors are unit
/// length).
const FACTOR_TOL: f64 = 1e-4;

/// Default [`Config::factor_tol`]: AP on hdm05, bandai-performer and bandai-take is
/// unchanged to three decimals (0.03 costs up to 0.017 on bandai-take).
pub const FACTOR_TOL_DEFAULT: f64 = 3e-3;

/// Most training rows `truncated_rank` checks: the check costs `rows r sum d`
/// multiply-adds per trial rank, so with 10,000 motions it would cost more than the
/// training itself; an even spread of 2,048 rows (every row when there are fewer)
/// stands for the rest.
const TRUNCATION_ROWS: usize = 2048;

/// The factor `U = B C` of the trained bases: B is the shared basis the classes were
/// fitted in (every such basis lies in its span exactly), extended by the directions
/// of the classes fitted exactly that stick out of it; or, with no shared basis,
/// every direction of the training rows.
#[allow(clippy::too_many_arguments)]
fn factorise(
    features: &[f32],
    dim: usize,
    rows: usize,
    scaling: Scaling,
    basis: &[f32],
    total_d: usize,
    classes: &[ClassInfo],
    tol: f64,
    shared: Option<&SharedBasis>,
    exact_classes: &[usize],
) -> Option<Factored> {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, MatRef, Par};
    // Worth it only when it saves at least 20 % of the multiply-adds.
    let r_max = rows.min(dim);
    if tol == 0.0 && (dim * r_max + r_max * total_d) as f64 > 0.8 * (dim * total_d) as f64 {
        return None;
    }
    let (bcols, extend): (Vec<f32>, bool) = match shared {
        Some(s) => (s.basis.clone(), true),
        None => {
            let (x, _) = scaled_rows(features, dim, scaling);
            (shared_basis(&x, rows, dim, 0.0, 1e-12).ok()?.basis, false)
        }
    };
    let mut bcols: Vec<f64> = bcols.iter().map(|&v| v as f64).collect();
    if extend {
        for &j in exact_classes {
            let c = &classes[j];
            for k in c.offset as usize..(c.offset + c.d) as usize {
                let u: Vec<f64> = basis[k * dim..(k + 1) * dim]
                    .iter()
                    .map(|&v| v as f64)
                    .collect();
                extend_orthonormal(&mut bcols, dim, &u);
            }
        }
    }
    let r = bcols.len() / dim;
    if r == 0 {
        return None;
    }
    let b = MatRef::from_column_major_slice(&bcols, dim, r);
    let u64v: Vec<f64> = basis.iter().map(|&v| v as f64).collect();
    let u = MatRef::from_column_major_slice(&u64v, dim, total_d);
    let mut c = Mat::<f64>::zeros(r, total_d);
    matmul(&mut c, Accum::Replace, b.transpose(), u, 1.0, Par::rayon(0));
    let mut back = Mat::<f64>::zeros(dim, total_d);
    matmul(&mut back, Accum::Replace, b, c.as_ref(), 1.0, Par::rayon(0));
    let mut err = 0.0f64;
    for j in 0..total_d {
        for i in 0..dim {
            err = err.max((back[(i, j)] - u[(i, j)]).abs());
        }
    }
    drop(back);
    if err.is_nan() || err > FACTOR_TOL {
        return None;
    }
    let r = if tol > 0.0 {
        // The sampled rows' coordinates X B (f32); U = B C, so X U = (X B) C.
        let step = rows.div_ceil(TRUNCATION_ROWS).max(1);
        let picked: Vec<f32> = features
            .chunks_exact(dim)
            .step_by(step)
            .flat_map(|row| row.iter().copied())
            .collect();
        let (xs, _) = scaled_rows(&picked, dim, scaling);
        let b32: Vec<f32> = bcols.iter().map(|&v| v as f32).collect();
        let ns = xs.len() / dim;
        let z = coordinates(&xs, ns, dim, &b32);
        let xb = MatRef::from_row_major_slice(&z, ns, r);
        let xb = Mat::<f64>::from_fn(ns, r, |i, k| xb[(i, k)] as f64);
        truncated_rank(&xb, &c, classes, tol)
    } else {
        r
    };
    if (dim * r + r * total_d) as f64 > 0.8 * (dim * total_d) as f64 {
        return None;
    }
    let bf: Vec<f32> = (0..r)
        .flat_map(|k| (0..dim).map(move |i| (k, i)))
        .map(|(k, i)| b[(i, k)] as f32)
        .collect();
    let cf: Vec<f32> = (0..total_d)
        .flat_map(|j| (0..r).map(move |k| (j, k)))
        .map(|(j, k)| c[(k, j)] as f32)
        .collect();
    Some(Factored { r, b: bf, c: cf })
}

/// Appends to the orthonormal columns `b` (`dim` each) the part of `u` orthogonal to
/// them, when that part is more than rounding (two Gram-Schmidt passes).
fn extend_orthonormal(b: &mut Vec<f64>, dim: usize, u: &[f64]) {
    let mut v = u.to_vec();
    let n0: f64 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    for _ in 0..2 {
        for col in b.chunks_exact(dim) {
            let p: f64 = col.iter().zip(&v).map(|(a, b)| a * b).sum();
            for (vi, ci) in v.iter_mut().zip(col) {
                *vi -= p * ci;
            }
        }
    }
    let n: f64 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if n > 1e-6 * n0.max(1e-300) && n > 0.0 {
        b.extend(v.iter().map(|a| a / n));
    }
}

/// Smallest rank r' (a multiple of 16, or the full r) whose truncated factor
/// `B[:, :r'] C[:r', :]` reproduces every training row's similarities within `tol` of that
/// row's largest similarity. B's columns come in descending eigenvalue order, so the
/// leading ones carry most of the training data.
fn truncated_rank(
    xb: &faer::Mat<f64>,
    c: &faer::Mat<f64>,
    classes: &[ClassInfo],
    tol: f64,
) -> usize {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};
    let (rows, r, td) = (xb.nrows(), xb.ncols(), c.ncols());
    let mut exact = Mat::<f64>::zeros(rows, td);
    matmul(
        &mut exact,
        Accum::Replace,
        xb.as_ref(),
        c.as_ref(),
        1.0,
        Par::rayon(0),
    );
    let sims = |p: &Mat<f64>| -> Vec<f64> {
        let mut s = vec![0.0; rows * classes.len()];
        for (j, cl) in classes.iter().enumerate() {
            for k in cl.offset as usize..(cl.offset + cl.d) as usize {
                for i in 0..rows {
                    s[i * classes.len() + j] += p[(i, k)] * p[(i, k)];
                }
            }
        }
        s
    };
    let want = sims(&exact);
    let nc = classes.len().max(1);
    let scale: Vec<f64> = want
        .chunks(nc)
        .map(|row| row.iter().cloned().fold(1e-300, f64::max))
        .collect();
    let mut approx = Mat::<f64>::zeros(rows, td);
    let mut fits = |rr: usize| -> bool {
        matmul(
            &mut approx,
            Accum::Replace,
            xb.as_ref().subcols(0, rr),
            c.as_ref().subrows(0, rr),
            1.0,
            Par::rayon(0),
        );
        let got = sims(&approx);
        got.chunks(nc)
            .zip(want.chunks(nc))
            .zip(&scale)
            .all(|((g, w), &sc)| g.iter().zip(w).all(|(a, b)| (a - b).abs() <= tol * sc))
    };
    // The error shrinks as directions are added (not strictly, but near enough that a
    // binary search over multiples of 16 finds a rank that fits, in log steps).
    let (mut lo, mut hi) = (0usize, r.div_ceil(16));
    // Invariant: rank 16 lo does not fit (or lo == 0); rank min(16 hi, r) fits.
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if fits(16 * mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (16 * hi).min(r)
}

impl Model {
    /// Train on `names[i]` with feature row i of `features` (row-major, `dim` per row).
    pub fn train(
        config: &Config,
        names: &[&str],
        features: &[f32],
        dim: usize,
    ) -> Result<Model, IndexError> {
        config.check()?;
        let rows = check_rows(features, dim)?;
        if rows != names.len() {
            return Err(IndexError::NameCount {
                names: names.len(),
                rows,
            });
        }
        if rows == 0 {
            return Err(IndexError::Empty("no training motion"));
        }
        if rows > u32::MAX as usize {
            return Err(IndexError::TooLarge("training rows"));
        }
        if let Some(kp) = &config.kernel {
            // Fit the map, then linear CLAFIC on the mapped rows, scored unscaled
            // (every mapped row has length at most 1, see `subspace::kernel`).
            let map = kp.fit(features, dim)?;
            let phi = map.map(features)?;
            let inner = Config {
                kernel: None,
                clafic: config.clafic.scaling(Scaling::Raw),
                ..*config
            };
            let mut model = Model::train(&inner, names, &phi, map.r)?;
            model.config = *config;
            model.input_dim = dim;
            model.kernel = Some(map);
            return Ok(model);
        }
        let vocabulary = Vocabulary::learn(names.iter().copied());
        let mut members: BTreeMap<ClassKey, Vec<usize>> = BTreeMap::new();
        let mut modes = vec![ClassMode::Words, ClassMode::Pairs];
        if config.directed() {
            modes.push(ClassMode::DirectedPairs);
        }
        let mut name_sets: BTreeMap<Vec<String>, u32> = BTreeMap::new();
        for (i, name) in names.iter().enumerate() {
            let words = tokenize_with(name, Some(&vocabulary));
            let set = crate::words::distinct_words(&words);
            if !set.is_empty() {
                *name_sets.entry(set).or_insert(0) += 1;
            }
            for &mode in &modes {
                for key in classes_of(&words, mode) {
                    members.entry(key).or_default().push(i);
                }
            }
        }
        members.retain(|_, m| m.len() >= config.min_class_count);
        if members.is_empty() {
            return Err(IndexError::Empty("no class (all names empty?)"));
        }
        let keys: Vec<ClassKey> = members.keys().cloned().collect();
        let lists: Vec<Vec<usize>> = members.into_values().collect();
        let fit =
            config
                .clafic
                .check()?
                .fit_shared(features, dim, &lists, &FactorSpace::default())?;
        let subspaces = fit.subspaces;
        let total_d: usize = subspaces.iter().map(|s| s.d()).sum();
        let mut basis = Vec::with_capacity(total_d * dim);
        let mut classes = Vec::with_capacity(keys.len());
        let mut offset = 0usize;
        for ((key, list), s) in keys.into_iter().zip(&lists).zip(&subspaces) {
            basis.extend_from_slice(&s.basis);
            classes.push(ClassInfo {
                key,
                count: list.len() as u32,
                prob: list.len() as f64 / rows as f64,
                d: s.d() as u32,
                offset: offset as u32,
                z_mean: 0.0,
                z_std: 1.0,
            });
            offset += s.d();
        }
        let factored = factorise(
            features,
            dim,
            rows,
            config.clafic.scaling,
            &basis,
            total_d,
            &classes,
            config.factor_tol,
            fit.shared.as_ref(),
            &fit.exact_classes,
        );
        let mut model = Model::assemble(*config, vocabulary, rows, dim, classes, basis)?;
        model.factored = factored;
        model.names = name_sets.into_iter().collect();
        // Z-norm statistics: each class's similarity over the training motions.
        let train = Dictionary::compute_raw(&model, features, dim)?;
        for (j, c) in model.classes.iter_mut().enumerate() {
            let col = train.column(j);
            let n = col.len() as f64;
            let mean = col.iter().map(|&v| v as f64).sum::<f64>() / n;
            let var = col.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
            c.z_mean = mean as f32;
            c.z_std = (var.sqrt() as f32).max(Z_STD_FLOOR);
        }
        Ok(model)
    }

    /// Build the derived tables (index, cohorts) and validate offsets.
    pub(crate) fn assemble(
        config: Config,
        vocabulary: Vocabulary,
        n_train: usize,
        dim: usize,
        classes: Vec<ClassInfo>,
        basis: Vec<f32>,
    ) -> Result<Model, IndexError> {
        let mut index = HashMap::with_capacity(classes.len());
        let mut cohorts: [Vec<u32>; 3] = Default::default();
        let mut expect = 0usize;
        for (j, c) in classes.iter().enumerate() {
            if c.offset as usize != expect {
                return Err(IndexError::Corrupt("class offsets not contiguous".into()));
            }
            expect += c.d as usize;
            if index.insert(c.key.clone(), j).is_some() {
                return Err(IndexError::Corrupt("duplicate class".into()));
            }
            if c.count as usize >= config.min_tnorm_count {
                cohorts[c.key.mode().code() as usize].push(j as u32);
            }
        }
        if expect.checked_mul(dim) != Some(basis.len()) {
            return Err(IndexError::Corrupt(
                "basis size does not match classes".into(),
            ));
        }
        if classes.len() > u32::MAX as usize {
            return Err(IndexError::TooLarge("classes"));
        }
        Ok(Model {
            config,
            vocabulary,
            n_train,
            dim,
            input_dim: dim,
            kernel: None,
            classes,
            index,
            basis,
            total_d: expect,
            cohorts,
            factored: None,
            tiles: Default::default(),
            names: Vec::new(),
        })
    }

    /// The configuration trained with.
    pub fn config(&self) -> &Config {
        &self.config
    }
    /// Vocabulary learned from the training names.
    pub fn vocabulary(&self) -> &Vocabulary {
        &self.vocabulary
    }

    /// Distinct training names (sorted distinct words) and their motion counts.
    pub fn names(&self) -> &[(Vec<String>, u32)] {
        &self.names
    }
    /// Number of training motions.
    pub fn n_train(&self) -> usize {
        self.n_train
    }
    /// Feature dimension of the rows the model takes. (The field `dim` is the bases'
    /// space, [`Model::space_dim`]; they differ with a kernel map.)
    #[allow(clippy::misnamed_getters)]
    pub fn dim(&self) -> usize {
        self.input_dim
    }
    /// Dimension of the space the bases live in (the kernel map's output with
    /// `Config::kernel`, else [`Model::dim`]).
    pub fn space_dim(&self) -> usize {
        self.dim
    }
    /// The RBF kernel map, when the model was trained with one.
    pub fn kernel(&self) -> Option<&RbfMap> {
        self.kernel.as_ref()
    }
    /// True when rows are scaled to unit length in the bases' space (unit-length
    /// scaling without a kernel; a kernel map scales its input instead).
    pub(crate) fn space_unit(&self) -> bool {
        self.kernel.is_none() && self.config.clafic.scaling == Scaling::UnitLength
    }
    /// All classes (dictionary columns), sorted: words, pairs, directed pairs.
    pub fn classes(&self) -> &[ClassInfo] {
        &self.classes
    }
    /// Column of a class.
    pub fn class_index(&self, key: &ClassKey) -> Option<usize> {
        self.index.get(key).copied()
    }
    /// Concatenated bases, `space_dim x total_d` column-major.
    pub fn basis(&self) -> &[f32] {
        &self.basis
    }
    /// Rank r of the factored route (`None` when rows use U directly).
    pub fn factor_rank(&self) -> Option<usize> {
        self.factored.as_ref().map(|f| f.r)
    }
    /// Sum of all d_j.
    pub fn total_d(&self) -> usize {
        self.total_d
    }
    /// Classes of `mode` with at least `min_tnorm_count` training motions.
    pub fn cohort(&self, mode: ClassMode) -> &[u32] {
        &self.cohorts[mode.code() as usize]
    }
    /// Basis of class j, `space_dim x d_j` column-major.
    pub fn class_basis(&self, j: usize) -> &[f32] {
        let c = &self.classes[j];
        let a = c.offset as usize * self.dim;
        &self.basis[a..a + c.d as usize * self.dim]
    }

    /// Serialise: a versioned little-endian binary with a trailing FNV-1a checksum.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Vec::new();
        w.extend_from_slice(MAGIC);
        put_u32(&mut w, VERSION);
        let c = &self.config;
        put_f64(&mut w, c.clafic.kappa);
        w.push(match c.clafic.rule {
            DimRule::LargestBelow => 0,
            DimRule::SmallestAbove => 1,
        });
        w.push(match c.clafic.scaling {
            Scaling::Raw => 0,
            Scaling::UnitLength => 1,
        });
        put_u64(&mut w, c.clafic.max_dim.map(|m| m as u64).unwrap_or(0));
        put_f64(&mut w, c.clafic.rel_floor);
        w.push(c.mode.code());
        w.push(c.train_directed as u8);
        w.push(match c.weighting {
            Weighting::None => 0,
            Weighting::NegLogP => 1,
        });
        w.push(c.zt_norm as u8);
        put_u64(&mut w, c.min_tnorm_count as u64);
        put_u64(&mut w, c.min_class_count as u64);
        put_f64(&mut w, c.factor_tol);
        put_u64(&mut w, self.n_train as u64);
        put_u64(&mut w, self.dim as u64);
        put_u64(&mut w, self.vocabulary.len() as u64);
        for (word, count) in self.vocabulary.iter() {
            put_str(&mut w, word);
            put_u32(&mut w, count);
        }
        put_u64(&mut w, self.classes.len() as u64);
        for c in &self.classes {
            match &c.key {
                ClassKey::Word(a) => {
                    w.push(0);
                    put_str(&mut w, a);
                }
                ClassKey::Pair(a, b) => {
                    w.push(1);
                    put_str(&mut w, a);
                    put_str(&mut w, b);
                }
                ClassKey::DirectedPair(a, b) => {
                    w.push(2);
                    put_str(&mut w, &a.word);
                    w.push(a.side.code());
                    put_str(&mut w, &b.word);
                    w.push(b.side.code());
                }
            }
            put_u32(&mut w, c.count);
            put_f64(&mut w, c.prob);
            put_u32(&mut w, c.d);
            put_u32(&mut w, c.offset);
            put_f32(&mut w, c.z_mean);
            put_f32(&mut w, c.z_std);
        }
        put_u64(&mut w, self.basis.len() as u64);
        for &v in &self.basis {
            put_f32(&mut w, v);
        }
        match &self.factored {
            None => w.push(0),
            Some(f) => {
                w.push(1);
                put_u64(&mut w, f.r as u64);
                for &v in f.b.iter().chain(&f.c) {
                    put_f32(&mut w, v);
                }
            }
        }
        put_u64(&mut w, self.names.len() as u64);
        for (words, count) in &self.names {
            put_u64(&mut w, words.len() as u64);
            for word in words {
                put_str(&mut w, word);
            }
            put_u32(&mut w, *count);
        }
        match (&self.config.kernel, &self.kernel) {
            (Some(p), Some(k)) => {
                w.push(1);
                put_f64(&mut w, p.gscale);
                put_u64(&mut w, p.max_landmarks as u64);
                put_f64(&mut w, p.rel_floor);
                put_u64(&mut w, k.dim as u64);
                put_u64(&mut w, k.m as u64);
                put_u64(&mut w, k.r as u64);
                put_f64(&mut w, k.gamma);
                for &v in k.landmarks.iter().chain(&k.w) {
                    put_f32(&mut w, v);
                }
            }
            _ => w.push(0),
        }
        let h = fnv1a(&w);
        put_u64(&mut w, h);
        w
    }

    /// Parse bytes written by [`Model::to_bytes`]. Validates everything; never panics.
    pub fn from_bytes(bytes: &[u8]) -> Result<Model, IndexError> {
        let bad = |s: &str| IndexError::Corrupt(s.to_string());
        if bytes.len() < MAGIC.len() + 4 + 8 {
            return Err(bad("too short"));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let stored = u64::from_le_bytes(tail.try_into().map_err(|_| bad("tail"))?);
        if &body[..MAGIC.len()] != MAGIC {
            return Err(bad("bad magic"));
        }
        if fnv1a(body) != stored {
            return Err(bad("checksum mismatch"));
        }
        let mut r = Reader {
            buf: body,
            pos: MAGIC.len(),
        };
        let version = r.u32()?;
        if !(1..=VERSION).contains(&version) {
            return Err(IndexError::Corrupt(format!(
                "unsupported version {version}"
            )));
        }
        let kappa = r.f64()?;
        let rule = match r.u8()? {
            0 => DimRule::LargestBelow,
            1 => DimRule::SmallestAbove,
            _ => return Err(bad("rule")),
        };
        let scaling = match r.u8()? {
            0 => Scaling::Raw,
            1 => Scaling::UnitLength,
            _ => return Err(bad("scaling")),
        };
        let max_dim = match r.u64()? {
            0 => None,
            m => Some(usize::try_from(m).map_err(|_| bad("max_dim"))?),
        };
        let rel_floor = r.f64()?;
        let mode = ClassMode::from_code(r.u8()?).ok_or_else(|| bad("mode"))?;
        let train_directed = r.bool()?;
        let weighting = match r.u8()? {
            0 => Weighting::None,
            1 => Weighting::NegLogP,
            _ => return Err(bad("weighting")),
        };
        let zt_norm = r.bool()?;
        let min_tnorm_count = r.usize()?;
        let min_class_count = r.usize()?;
        // Version 1 had no truncation: its factor is exact.
        let factor_tol = if version >= 2 { r.f64()? } else { 0.0 };
        let config = Config {
            clafic: ClaficParams {
                kappa,
                rule,
                scaling,
                max_dim,
                rel_floor,
            },
            mode,
            train_directed,
            weighting,
            zt_norm,
            min_tnorm_count,
            min_class_count,
            factor_tol,
            kernel: None,
        };
        config
            .check()
            .map_err(|_| bad("configuration out of range"))?;
        let n_train = r.usize()?;
        let dim = r.usize()?;
        if dim == 0 || n_train == 0 {
            return Err(bad("zero dim or training size"));
        }
        let nv = r.len(5)?;
        let mut vocab = Vec::with_capacity(nv);
        for _ in 0..nv {
            let w = r.string()?;
            let c = r.u32()?;
            vocab.push((w, c));
        }
        let nc = r.len(1 + 4 + 4 + 8 + 4 + 4 + 4 + 4)?;
        let mut classes = Vec::with_capacity(nc);
        for _ in 0..nc {
            let key = match r.u8()? {
                0 => ClassKey::Word(r.string()?),
                1 => ClassKey::Pair(r.string()?, r.string()?),
                2 => {
                    let a = r.string()?;
                    let sa = ArrowSide::from_code(r.u8()?).ok_or_else(|| bad("side"))?;
                    let b = r.string()?;
                    let sb = ArrowSide::from_code(r.u8()?).ok_or_else(|| bad("side"))?;
                    ClassKey::DirectedPair(Term { word: a, side: sa }, Term { word: b, side: sb })
                }
                _ => return Err(bad("class kind")),
            };
            let count = r.u32()?;
            let prob = r.f64()?;
            let d = r.u32()?;
            let offset = r.u32()?;
            let z_mean = r.f32()?;
            let z_std = r.f32()?;
            if !(prob.is_finite() && prob > 0.0 && prob <= 1.0)
                || count == 0
                || d == 0
                || !z_mean.is_finite()
                || !(z_std.is_finite() && z_std > 0.0)
            {
                return Err(bad("class values out of range"));
            }
            classes.push(ClassInfo {
                key,
                count,
                prob,
                d,
                offset,
                z_mean,
                z_std,
            });
        }
        let nb = r.len(4)?;
        let basis = r.finite_f32s(nb, "basis")?;
        let factored = if r.bool()? {
            let rank = r.len(4)?;
            let total_d: usize = classes.iter().map(|c| c.d as usize).sum();
            let nb = rank.checked_mul(dim).ok_or_else(|| bad("factor size"))?;
            let nc = rank
                .checked_mul(total_d)
                .ok_or_else(|| bad("factor size"))?;
            let mut v = r.finite_f32s(nb.saturating_add(nc), "factor")?;
            let c = v.split_off(nb);
            Some(Factored { r: rank, b: v, c })
        } else {
            None
        };
        let mut names = Vec::new();
        if version >= 3 {
            let nn = r.len(8 + 4)?;
            for _ in 0..nn {
                let nw = r.len(4)?;
                let mut words = Vec::with_capacity(nw);
                for _ in 0..nw {
                    words.push(r.string()?);
                }
                names.push((words, r.u32()?));
            }
        }
        let kernel = if version >= 4 && r.bool()? {
            let params = RbfParams {
                gscale: r.f64()?,
                max_landmarks: r.usize()?,
                rel_floor: r.f64()?,
            };
            params.check().map_err(|_| bad("kernel parameters"))?;
            let (kd, km, kr) = (r.usize()?, r.usize()?, r.usize()?);
            let gamma = r.f64()?;
            if kd == 0 || km < 2 || kr != dim || kr > km || !(gamma.is_finite() && gamma > 0.0) {
                return Err(bad("kernel map shape"));
            }
            let nl = km.checked_mul(kd).ok_or_else(|| bad("kernel size"))?;
            let nw = km.checked_mul(kr).ok_or_else(|| bad("kernel size"))?;
            let mut v = r.finite_f32s(nl.saturating_add(nw), "kernel map")?;
            let w = v.split_off(nl);
            Some((
                params,
                RbfMap {
                    dim: kd,
                    m: km,
                    r: kr,
                    gamma,
                    landmarks: v,
                    w,
                },
            ))
        } else {
            None
        };
        if r.pos != r.buf.len() {
            return Err(bad("trailing bytes"));
        }
        let mut config = config;
        if let Some((p, _)) = &kernel {
            config.kernel = Some(*p);
            config
                .check()
                .map_err(|_| bad("configuration out of range"))?;
        }
        let mut m = Model::assemble(
            config,
            Vocabulary::from_counts(vocab),
            n_train,
            dim,
            classes,
            basis,
        )?;
        m.factored = factored;
        m.names = names;
        if let Some((_, map)) = kernel {
            m.input_dim = map.dim;
            m.kernel = Some(map);
        }
        Ok(m)
    }
}

const MAGIC: &[u8; 8] = b"BUYOFUMD";
/// 4 added the RBF kernel map.
const VERSION: u32 = 4;

fn fnv1a(b: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn put_u32(w: &mut Vec<u8>, v: u32) {
    w.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(w: &mut Vec<u8>, v: u64) {
    w.extend_from_slice(&v.to_le_bytes());
}
fn put_f32(w: &mut Vec<u8>, v: f32) {
    w.extend_from_slice(&v.to_le_bytes());
}
fn put_f64(w: &mut Vec<u8>, v: f64) {
    w.extend_from_slice(&v.to_le_bytes());
}
fn put_str(w: &mut Vec<u8>, s: &str) {
    put_u32(w, s.len() as u32);
    w.extend_from_slice(s.as_bytes());
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], IndexError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| IndexError::Corrupt("unexpected end".into()))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn arr<const N: usize>(&mut self) -> Result<[u8; N], IndexError> {
        let s = self.take(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, IndexError> {
        Ok(self.arr::<1>()?[0])
    }
    fn bool(&mut self) -> Result<bool, IndexError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(IndexError::Corrupt("bool".into())),
        }
    }
    fn u32(&mut self) -> Result<u32, IndexError> {
        Ok(u32::from_le_bytes(self.arr()?))
    }
    fn u64(&mut self) -> Result<u64, IndexError> {
        Ok(u64::from_le_bytes(self.arr()?))
    }
    fn usize(&mut self) -> Result<usize, IndexError> {
        usize::try_from(self.u64()?).map_err(|_| IndexError::Corrupt("size".into()))
    }
    fn f32(&mut self) -> Result<f32, IndexError> {
        Ok(f32::from_le_bytes(self.arr()?))
    }
    fn f64(&mut self) -> Result<f64, IndexError> {
        Ok(f64::from_le_bytes(self.arr()?))
    }
    /// `n` finite f32 values, checked against what is left before allocating (so a
    /// corrupt count cannot trigger a huge allocation); `what` names them in errors.
    fn finite_f32s(&mut self, n: usize, what: &str) -> Result<Vec<f32>, IndexError> {
        if n.saturating_mul(4) > self.buf.len() - self.pos {
            return Err(IndexError::Corrupt(format!("{what} exceeds data")));
        }
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            let x = self.f32()?;
            if !x.is_finite() {
                return Err(IndexError::Corrupt(format!("non-finite {what} value")));
            }
            v.push(x);
        }
        Ok(v)
    }
    /// A count of items of at least `min_item` bytes each, checked against what is left,
    /// so a corrupt count cannot trigger a huge allocation.
    fn len(&mut self, min_item: usize) -> Result<usize, IndexError> {
        let n = self.usize()?;
        if n.saturating_mul(min_item) > self.buf.len() - self.pos {
            return Err(IndexError::Corrupt("count exceeds data".into()));
        }
        Ok(n)
    }
    fn string(&mut self) -> Result<String, IndexError> {
        let n = self.u32()? as usize;
        let s = self.take(n)?;
        String::from_utf8(s.to_vec()).map_err(|_| IndexError::Corrupt("utf-8".into()))
    }
}
