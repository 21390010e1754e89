//! Failpoints for crash tests (tantivy style), compiled only with the cargo feature
//! `failpoints`: [`arm`] makes the process abort at the N-th time it passes the
//! failpoint `NAME`, as a kill -9 would, and [`arm_pause`] makes it sleep there (so
//! that a crash-image test can copy the files while a transaction is open). The
//! command-line tool arms them from `BUYOFU_FAILPOINT=NAME=N` and
//! `BUYOFU_PAUSE=NAME=MS`. Without the feature (release builds, the Python package)
//! every call below is an empty inline function.

#[cfg(feature = "failpoints")]
mod armed {
    use std::sync::Mutex;

    /// The armed failpoint and its count, and the armed pause and its milliseconds.
    pub static ABORT: Mutex<Option<(String, u64)>> = Mutex::new(None);
    pub static PAUSE: Mutex<Option<(String, u64)>> = Mutex::new(None);

    pub fn get(slot: &Mutex<Option<(String, u64)>>, name: &str) -> Option<u64> {
        let g = slot.lock().unwrap_or_else(|p| p.into_inner());
        g.as_ref().filter(|(k, _)| k == name).map(|&(_, n)| n)
    }

    pub fn set(slot: &Mutex<Option<(String, u64)>>, name: &str, n: u64) {
        *slot.lock().unwrap_or_else(|p| p.into_inner()) = Some((name.to_owned(), n));
    }
}

/// Makes the process abort at the `n`-th pass of the failpoint `name`.
#[cfg(feature = "failpoints")]
pub fn arm(name: &str, n: u64) {
    armed::set(&armed::ABORT, name, n);
}

/// Makes the process sleep `ms` milliseconds (at most 10 s) at every pass of the
/// pause point `name`.
#[cfg(feature = "failpoints")]
pub fn arm_pause(name: &str, ms: u64) {
    armed::set(&armed::PAUSE, name, ms);
}

/// `Some(n)` when the failpoint `name` is armed to abort at its n-th pass.
#[inline]
pub fn armed(name: &str) -> Option<u64> {
    #[cfg(feature = "failpoints")]
    {
        armed::get(&armed::ABORT, name)
    }
    #[cfg(not(feature = "failpoints"))]
    {
        let _ = name;
        None
    }
}

/// Sleeps at the pause point `name` when [`arm_pause`] asked for it.
#[inline]
pub fn pause(name: &str) {
    #[cfg(feature = "failpoints")]
    if let Some(ms) = armed::get(&armed::PAUSE, name) {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(10_000)));
    }
    #[cfg(not(feature = "failpoints"))]
    let _ = name;
}

/// Aborts the process when `armed` equals `count`.
#[inline]
pub fn hit(armed: Option<u64>, count: u64) {
    if armed == Some(count) {
        eprintln!("buyofu: failpoint reached, aborting");
        std::process::abort();
    }
}
