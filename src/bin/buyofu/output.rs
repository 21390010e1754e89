//! Printing helpers: progress bars, JSON, errors, and stdout writes that turn a
//! closed pipe into an error the caller can end on quietly.

use std::io::IsTerminal;

/// `println!` that returns an error instead of panicking when stdout is closed
/// (the enclosing function returns `anyhow::Result`).
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?;
    }};
}

/// A progress bar on a terminal (stderr), hidden when piped.
pub fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    if std::io::stderr().is_terminal() {
        let pb = indicatif::ProgressBar::new(len);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(what.to_string());
        pb
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// Prints a value as one line of JSON.
pub fn json<T: serde::Serialize>(v: &T) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string(v)?);
    Ok(())
}

/// True when the error is a write to a closed pipe.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The error's message with its causes, each said once: a cause whose text the
/// message already holds (SQLite and I/O errors repeat themselves down the
/// chain) is left out.
pub fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for c in e.chain() {
        let text = c.to_string();
        if text.is_empty() || out.contains(&text) || text.starts_with("Error code ") {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Where the error happened, when a library error says so.
fn location(e: &anyhow::Error) -> (Option<String>, Option<usize>) {
    for c in e.chain() {
        if let Some(i) = c.downcast_ref::<buyofu::ingest::IngestError>() {
            let (f, l) = i.location();
            return (f.map(str::to_string), l);
        }
        if let Some(f) = c.downcast_ref::<buyofu::formats::FormatError>() {
            return (Some(f.file().to_string()), f.pos().map(|p| p.line));
        }
    }
    (None, None)
}

/// Reports an error on stderr: `buyofu: error: ...`, or under `--json` one
/// JSON object `{"error":..,"file":..,"line":..}`.
pub fn error(e: &anyhow::Error, json: bool) {
    let mut msg = message(e);
    // The library names what is missing; the CLI says which command makes it.
    match e.downcast_ref::<buyofu::EngineError>() {
        Some(buyofu::EngineError::NoModel(_)) => msg.push_str(" (run `buyofu train`)"),
        Some(buyofu::EngineError::NoTraining(_)) => msg.push_str(
            " (import named motions first: `buyofu import --labels FILE.tsv TAKES...`, or \
             `--dataset bandai|hdm05|mocap6|synth` for a known dataset's names; then `buyofu train`)",
        ),
        _ => {}
    }
    if json {
        let (file, line) = location(e);
        eprintln!(
            "{}",
            serde_json::json!({ "error": msg, "file": file, "line": line })
        );
    } else {
        eprintln!("buyofu: error: {msg}");
    }
}

/// The items joined with `, `, or `none` when there are none.
pub fn joined_or(items: &[String], none: &str) -> String {
    if items.is_empty() {
        none.to_string()
    } else {
        items.join(", ")
    }
}

/// `s` cut to at most `width` characters (an ellipsis marks the cut).
pub fn fit(s: &str, width: usize) -> String {
    if width == 0 {
        return String::new();
    }
    if s.chars().count() <= width {
        return s.to_string();
    }
    let mut t: String = s.chars().take(width.saturating_sub(1)).collect();
    t.push('…');
    t
}

/// `s` in at most `width` characters, shortened in the middle (its start and
/// its end kept: take stems differ at the end as often as at the start, as in
/// `HDM_bd_kickLFront1Reps_001_120` and `..._002_120`).
pub fn fit_middle(s: &str, width: usize) -> String {
    let n = s.chars().count();
    if n <= width {
        return s.to_string();
    }
    if width < 5 {
        return fit(s, width);
    }
    let tail = (width - 1) / 2;
    let head = width - 1 - tail;
    let mut t: String = s.chars().take(head).collect();
    t.push('…');
    t.extend(s.chars().skip(n - tail));
    t
}

/// A score in at most 7 characters (scientific notation when large).
pub fn score(s: f64) -> String {
    if s.abs() < 9999.5 {
        format!("{s:.2}")
    } else {
        format!("{s:.1e}")
    }
}
