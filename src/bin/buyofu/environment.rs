//! The `BUYOFU_*` environment variables: read here, in the binary only, and handed
//! to the library as typed settings (the library and the Python package read no
//! environment).
//!
//! - `BUYOFU_DB`: the database file (through clap, see `args`).
//! - `BUYOFU_ISA` (`scalar`, `avx2`, `avx512`): the instruction set of the kernels;
//!   one the CPU lacks, or an unknown name, is a usage error, not a silent fallback.
//! - `BUYOFU_NO_AMX` (any value): faer's f32 product instead of the AMX tiles.
//! - `BUYOFU_BUSY_TIMEOUT_MS`: how long to wait for another process's write lock
//!   (default 10,000).
//! - `BUYOFU_INDEX_BATCH_ROWS` (at least 1): candidates indexed per batch (tests
//!   index a small library in many pieces).
//! - `BUYOFU_FAILPOINT=NAME=N`, `BUYOFU_PAUSE=NAME=MS`: crash-test failpoints, only
//!   in builds with the cargo feature `failpoints`.

use crate::UsageError;
use buyofu::linalg::{amx, simd::Isa};

/// Applies every `BUYOFU_*` setting of the environment; an error (exit 2) for a value
/// that cannot be honoured.
pub fn apply() -> anyhow::Result<()> {
    if let Some(v) = std::env::var_os("BUYOFU_ISA") {
        let isa = Isa::require(&v.to_string_lossy())
            .map_err(|e| UsageError(format!("BUYOFU_ISA={e}")))?;
        Isa::set_active(isa);
    }
    if std::env::var_os("BUYOFU_NO_AMX").is_some() {
        amx::set_enabled(false);
    }
    if let Some(ms) = number("BUYOFU_BUSY_TIMEOUT_MS", 0)? {
        buyofu::store::set_busy_timeout(std::time::Duration::from_millis(ms));
    }
    if let Some(n) = number("BUYOFU_INDEX_BATCH_ROWS", 1)? {
        buyofu::engine::register::set_batch_rows(n as usize);
    }
    #[cfg(feature = "failpoints")]
    {
        use buyofu::store::failpoint;
        for (var, arm) in [
            ("BUYOFU_FAILPOINT", failpoint::arm as fn(&str, u64)),
            ("BUYOFU_PAUSE", failpoint::arm_pause),
        ] {
            if let Ok(v) = std::env::var(var) {
                let (name, n) = v
                    .split_once('=')
                    .and_then(|(k, n)| Some((k, n.parse::<u64>().ok()?)))
                    .ok_or_else(|| UsageError(format!("{var}={v:?}: expected NAME=N")))?;
                arm(name, n);
            }
        }
    }
    Ok(())
}

/// The whole number of at least `min` in the variable `var`, if set.
fn number(var: &str, min: u64) -> Result<Option<u64>, UsageError> {
    let Some(v) = std::env::var_os(var) else {
        return Ok(None);
    };
    v.to_str()
        .and_then(|v| v.parse::<u64>().ok())
        .filter(|&n| n >= min)
        .map(Some)
        .ok_or_else(|| {
            UsageError(format!(
                "{var}={v:?}: expected a whole number of at least {min}"
            ))
        })
}
