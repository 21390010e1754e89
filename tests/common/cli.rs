//! A builder around the `buyofu` binary, in the style of ripgrep's
//! `TestCommand`: `Cli::new().db(&db).args(["search", "walk"]).json()`.
//!
//! Every assertion prints the command line, the exit status and both output
//! streams, so a failing CLI test says what the binary said.

use std::ffi::{OsStr, OsString};
use std::ops::Deref;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

/// A `buyofu` invocation being built.
pub struct Cli {
    cmd: Command,
    line: Vec<OsString>,
    note: String,
}

impl Default for Cli {
    fn default() -> Self {
        Self::new()
    }
}

impl Cli {
    /// The binary with no arguments.
    pub fn new() -> Self {
        Cli {
            cmd: Command::new(env!("CARGO_BIN_EXE_buyofu")),
            line: Vec::new(),
            note: String::new(),
        }
    }

    /// `--db PATH`.
    pub fn db(self, db: impl AsRef<Path>) -> Self {
        self.arg("--db").arg(db.as_ref())
    }

    /// One argument.
    pub fn arg(mut self, a: impl AsRef<OsStr>) -> Self {
        self.line.push(a.as_ref().to_os_string());
        self.cmd.arg(a);
        self
    }

    /// Several arguments.
    pub fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        for a in args {
            self = self.arg(a);
        }
        self
    }

    /// An environment variable of the child.
    pub fn env(mut self, k: impl AsRef<OsStr>, v: impl AsRef<OsStr>) -> Self {
        self.cmd.env(k, v);
        self
    }

    /// Where the child's stdout goes instead of being captured.
    pub fn stdout(mut self, to: impl Into<Stdio>) -> Self {
        self.cmd.stdout(to);
        self
    }

    /// Text put before every failure message (which case of a loop failed).
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }

    /// The command, for callers that set up the streams themselves.
    pub fn command(self) -> Command {
        self.cmd
    }

    fn describe(&self) -> String {
        let line: Vec<_> = self.line.iter().map(|a| a.to_string_lossy()).collect();
        let prefix = if self.note.is_empty() {
            String::new()
        } else {
            format!("{}: ", self.note)
        };
        format!("{prefix}buyofu {}", line.join(" "))
    }

    /// Runs it to the end (stdin empty, both streams captured).
    pub fn run(mut self) -> Run {
        let what = self.describe();
        let output = self
            .cmd
            .stdin(Stdio::null())
            .output()
            .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
        Run { output, what }
    }

    /// Runs it with a deadline; `None` (after killing it) when it overran.
    pub fn run_with_deadline(mut self, secs: u64) -> Option<Run> {
        let what = self.describe();
        super::run_with_deadline(&mut self.cmd, secs).map(|output| Run { output, what })
    }

    /// Starts it with both streams discarded, for tests that kill it part-way.
    pub fn spawn_quiet(mut self) -> Child {
        self.cmd
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start buyofu")
    }

    /// Starts it with the test's own streams, for tests that kill it part-way.
    pub fn spawn(mut self) -> Child {
        self.cmd.spawn().expect("start buyofu")
    }

    /// [`Run::ok`] of [`Cli::run`]: asserts exit 0, returns stdout.
    pub fn ok(self) -> String {
        self.run().ok()
    }

    /// [`Run::json`] of [`Cli::run`]: asserts exit 0, parses stdout.
    pub fn json(self) -> serde_json::Value {
        self.run().json()
    }

    /// [`Run::fails`] of [`Cli::run`]: asserts exit `code`, returns stderr.
    pub fn fails(self, code: i32) -> String {
        self.run().fails(code)
    }
}

/// Kills `child` (SIGKILL) after `ms` milliseconds and reaps it.
pub fn kill_after(mut child: Child, ms: u64) {
    std::thread::sleep(std::time::Duration::from_millis(ms));
    let _ = child.kill();
    let _ = child.wait();
}

/// A finished invocation: its [`Output`] (by deref) and its command line.
pub struct Run {
    /// What the process gave back.
    pub output: Output,
    what: String,
}

impl Deref for Run {
    type Target = Output;
    fn deref(&self) -> &Output {
        &self.output
    }
}

impl Run {
    /// The exit code (-1 when killed by a signal).
    pub fn code(&self) -> i32 {
        self.output.status.code().unwrap_or(-1)
    }

    /// Stdout as text.
    pub fn stdout_text(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    /// Stderr as text.
    pub fn stderr_text(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    /// Everything the run said, for failure messages.
    pub fn report(&self) -> String {
        format!(
            "{}\nstatus: {}\n--- stdout\n{}\n--- stderr\n{}",
            self.what,
            self.output.status,
            self.stdout_text(),
            self.stderr_text()
        )
    }

    /// Asserts exit 0 and no panic message; returns stdout.
    pub fn ok(self) -> String {
        assert!(
            self.output.status.success(),
            "expected success: {}",
            self.report()
        );
        assert!(
            !self.stderr_text().contains("panicked"),
            "panicked: {}",
            self.report()
        );
        self.stdout_text()
    }

    /// Asserts exit `code`; returns stderr.
    pub fn fails(self, code: i32) -> String {
        assert_eq!(self.code(), code, "expected exit {code}: {}", self.report());
        self.stderr_text()
    }

    /// Asserts exit 0 and parses stdout as JSON.
    pub fn json(self) -> serde_json::Value {
        let what = self.what.clone();
        let out = self.ok();
        serde_json::from_str(&out)
            .unwrap_or_else(|e| panic!("{what}: stdout is not JSON: {e}\n{out}"))
    }
}
