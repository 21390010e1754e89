//! Dense kernels the index needs beyond faer: the hand-vectorised kernels with an
//! explicit instruction set (`simd`: scalar, AVX2, AVX-512; `simd::Isa::set_active`), and an
//! f32-accurate matrix product on Intel AMX tiles (`tile_gemm`), used for dictionary
//! rows when the CPU and OS allow it (`amx::set_enabled`, or per call).
//!
//! Why: a dictionary row costs `2 r (dim + sum d)` flops (about 0.7 Mflop for the
//! whole body), which at the machine's f32 FMA peak caps rows per second well below
//! what AMX bf16 tiles reach. Plain bf16 would lose precision (8 significant bits), so
//! every operand is split into a bf16 high part and a bf16 remainder and the product
//! keeps the three largest terms (`hi*hi + hi*lo + lo*hi`, "bf16x3"); the dropped
//! `lo*lo` term and the remainder's own rounding are about 2^-16 relative, close to
//! what f32 accumulation over ~1700 terms already carries.

pub mod amx;
pub mod bf16;
pub mod exp;
pub mod simd;
pub mod tile_gemm;

pub use tile_gemm::{PackedRhs, TileScratch, tile_gemm};
