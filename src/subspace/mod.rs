//! CLAFIC subspaces, one per word pair (paper section 3.5, eqs 7-9).
//!
//! ```
//! use buyofu::subspace::{ClaficParams, DimRule, Scaling};
//! let dim = 3;
//! let x = [1.0f32, 0.0, 0.0, 0.9, 0.1, 0.0, 0.0, 0.0, 1.0];
//! let subs = ClaficParams::new().kappa(0.9).fit(&x, dim, &[vec![0, 1], vec![2]]).unwrap();
//! assert_eq!(subs[1].d(), 1);
//! assert!((subs[1].similarity(&[0.0, 0.0, 2.0], Scaling::UnitLength).unwrap() - 1.0).abs() < 1e-6);
//! ```

pub mod clafic;
pub mod errors;
pub mod factor_space;
pub mod gram;
pub mod kernel;
pub mod params;

pub use clafic::{Subspace, check_features};
pub use errors::SubspaceError;
pub use factor_space::{FactorSpace, SharedBasis, SharedFit};
pub use gram::Route;
pub use kernel::{KernelScratch, RbfMap, RbfParams};
pub use params::{ClaficParams, ClaficValidParams, DimRule, Scaling};
