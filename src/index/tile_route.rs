//! The model's bases packed for the AMX tile product (`linalg::tile_gemm`), built on
//! first use and cached in the model. Dictionary rows take this route when the CPU
//! and OS allow AMX and the caller's `RowProduct` asks for it (by default unless
//! `linalg::amx::set_enabled(false)` turned it off); elsewhere they use faer's f32 product. Both give the same
//! similarities within about 2^-14 of a row's largest one (see the tests in
//! `tests/dictionary_routes.rs`).

use super::model::Model;
use crate::linalg::PackedRhs;
use std::sync::{Arc, OnceLock};

/// Packed operands of one model.
#[derive(Debug)]
pub(crate) enum TileRoute {
    /// `x^T U` in one product (`dim x total_d`).
    Direct(PackedRhs),
    /// `(x^T B) C` (see `model::Factored`).
    Factored { b: PackedRhs, c: PackedRhs },
}

/// A lazily built [`TileRoute`]. It is derived data: clones share it, and it takes no
/// part in comparing models.
#[derive(Clone, Default)]
pub(crate) struct TileCache(OnceLock<Option<Arc<TileRoute>>>);

impl PartialEq for TileCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for TileCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TileCache")
    }
}

impl TileCache {
    /// The packed route for `model`, or `None` where the CPU or OS lacks AMX.
    pub(crate) fn get(&self, model: &Model) -> Option<&TileRoute> {
        self.0.get_or_init(|| build(model).map(Arc::new)).as_deref()
    }
}

fn build(model: &Model) -> Option<TileRoute> {
    let (dim, td) = (model.dim, model.total_d);
    match &model.factored {
        None => PackedRhs::from_column_major(&model.basis, dim, td).map(TileRoute::Direct),
        Some(f) => Some(TileRoute::Factored {
            b: PackedRhs::from_column_major(&f.b, dim, f.r)?,
            c: PackedRhs::from_column_major(&f.c, f.r, td)?,
        }),
    }
}
