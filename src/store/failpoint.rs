//! Failpoints for crash tests (tantivy style): `BUYOFU_FAILPOINT=NAME=N` makes the
//! process abort at the N-th time it passes the failpoint `NAME`, as a kill -9
//! would. Unset (the default) costs one environment read per transaction.

/// Reads the failpoint setting for `name`: `Some(n)` when the environment asks to
/// abort at the n-th pass.
pub fn armed(name: &str) -> Option<u64> {
    let v = std::env::var("BUYOFU_FAILPOINT").ok()?;
    let (k, n) = v.split_once('=')?;
    if k == name { n.parse().ok() } else { None }
}

/// Sleeps at the failpoint `name` when `BUYOFU_PAUSE=NAME=MS` asks for it, so
/// that a crash-image test can copy the files while a transaction is open.
pub fn pause(name: &str) {
    let Ok(v) = std::env::var("BUYOFU_PAUSE") else {
        return;
    };
    if let Some((k, ms)) = v.split_once('=')
        && k == name
        && let Ok(ms) = ms.parse::<u64>()
    {
        std::thread::sleep(std::time::Duration::from_millis(ms.min(10_000)));
    }
}

/// Aborts the process when `armed` equals `count`.
pub fn hit(armed: Option<u64>, count: u64) {
    if armed == Some(count) {
        eprintln!("buyofu: failpoint reached, aborting");
        std::process::abort();
    }
}
