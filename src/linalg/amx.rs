//! Intel AMX detection and the few tile instructions the product uses, through stable
//! inline assembly (the tile intrinsics are not stable in Rust).
//!
//! AMX needs three things: the CPU (CPUID leaf 7: AMX-TILE and AMX-BF16), the OS
//! saving tile state, and, on Linux, a per-process permission requested once with
//! `arch_prctl(ARCH_REQ_XCOMP_PERM, XFEATURE_XTILEDATA)`. [`supported`] checks all
//! three once per process. [`set_enabled`] turns the route off as the default
//! ([`available`]; the command line tool does so when its environment variable
//! `BUYOFU_NO_AMX` is set); a caller can still ask for either route per call (`index::dictionary::RowProduct`),
//! so one process can compare both.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// True when the CPU and OS let this process run AMX tiles (checked once, then cached).
pub fn supported() -> bool {
    static SUPPORTED: OnceLock<bool> = OnceLock::new();
    *SUPPORTED.get_or_init(detect)
}

/// Whether the AMX route may be the default (see [`set_enabled`]).
static ENABLED: AtomicBool = AtomicBool::new(true);

/// True when the AMX route is the default here: [`supported`] and not turned off
/// by [`set_enabled`].
pub fn available() -> bool {
    ENABLED.load(Ordering::Relaxed) && supported()
}

/// Lets the AMX route be the default (`true`, the default) or not (`false`: faer's
/// f32 product, e.g. to compare both routes' end-to-end times).
pub fn set_enabled(enabled: bool) {
    ENABLED.store(enabled, Ordering::Relaxed);
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
fn detect() -> bool {
    use std::arch::x86_64::__cpuid_count;
    let max_leaf = __cpuid_count(0, 0).eax;
    if max_leaf < 7 {
        return false;
    }
    let leaf7 = __cpuid_count(7, 0);
    let amx_bf16 = (leaf7.edx >> 22) & 1 == 1;
    let amx_tile = (leaf7.edx >> 24) & 1 == 1;
    if !(amx_bf16 && amx_tile) {
        return false;
    }
    request_tile_permission()
}

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
fn detect() -> bool {
    false
}

/// `arch_prctl(ARCH_REQ_XCOMP_PERM, XFEATURE_XTILEDATA)`; 0 means granted. The kernel
/// answers an error when it (or the hypervisor) does not enable tile state.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
fn request_tile_permission() -> bool {
    const SYS_ARCH_PRCTL: i64 = 158;
    const ARCH_REQ_XCOMP_PERM: i64 = 0x1023;
    const XFEATURE_XTILEDATA: i64 = 18;
    let rc: i64;
    // SAFETY: a plain Linux system call; it reads no memory of ours and clobbers only
    // rcx and r11, as the syscall instruction does.
    unsafe {
        std::arch::asm!(
            "syscall",
            inlateout("rax") SYS_ARCH_PRCTL => rc,
            in("rdi") ARCH_REQ_XCOMP_PERM,
            in("rsi") XFEATURE_XTILEDATA,
            lateout("rcx") _,
            lateout("r11") _,
            options(nostack)
        );
    }
    rc == 0
}

/// The tile configuration (palette 1): all eight tiles 16 rows x 64 bytes, i.e. 16 x 16
/// f32 accumulators or 16 x 32 bf16 operands.
#[repr(C, align(64))]
pub(crate) struct TileConfig([u8; 64]);

impl TileConfig {
    pub(crate) fn full() -> Self {
        let mut c = [0u8; 64];
        c[0] = 1; // palette
        for t in 0..8 {
            c[16 + 2 * t] = 64; // bytes per row, little-endian u16
            c[48 + t] = 16; // rows
        }
        Self(c)
    }
}

/// Loads the configuration on this thread; pair with [`release`].
///
/// # Safety
/// [`supported`] must have returned true in this process.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) unsafe fn configure(cfg: &TileConfig) {
    // SAFETY: the caller checked AMX; `cfg` is a valid 64-byte palette-1 config.
    unsafe { std::arch::asm!("ldtilecfg [{0}]", in(reg) cfg.0.as_ptr(), options(nostack)) };
}

/// Releases the tile state of this thread.
///
/// # Safety
/// After [`configure`] on this thread.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) unsafe fn release() {
    // SAFETY: the caller configured tiles on this thread.
    unsafe { std::arch::asm!("tilerelease", options(nostack)) };
}
