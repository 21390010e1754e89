//! The `buyofu` command: a thin layer over the library. Exit codes: 0 ok, 1 the
//! work failed (a bad file, an unknown id), 2 a usage error (as clap reports it,
//! or a value out of range). A closed output pipe (`buyofu list | head -1`) is a
//! quiet, successful exit.

mod args;
mod choices;
mod cmd_body_map;
mod cmd_eval;
mod cmd_import;
mod cmd_label;
mod cmd_list;
mod cmd_maintenance;
mod cmd_search;
mod cmd_sensors;
mod cmd_serve;
mod cmd_words;
mod environment;
mod output;

use args::{Cli, Command};

/// Large vectors (columns, row maps, the catalogue) on transparent huge pages:
/// a cold query at 10^6 candidates spent half its time faulting 4 KiB pages.
#[global_allocator]
static ALLOC: buyofu::huge_pages::HugePageAlloc = buyofu::huge_pages::HugePageAlloc;
use std::process::ExitCode;

/// An argument that parsed but is out of range: exit 2, like clap's own errors.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

fn main() -> ExitCode {
    let cli = match args::parse() {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // Under `--json` a usage error is JSON too, as every other error is.
            if std::env::args_os().any(|a| a == "--json") {
                let text = e.render().to_string();
                let first = text.lines().next().unwrap_or_default();
                let msg = first.strip_prefix("error: ").unwrap_or(first);
                eprintln!(
                    "{}",
                    serde_json::json!({ "error": msg, "file": null, "line": null, "usage": true })
                );
            } else {
                let _ = e.print();
            }
            return ExitCode::from(2);
        }
    };
    let json = cli.command.wants_json();
    if let Err(e) = environment::apply() {
        output::error(&e, json);
        return ExitCode::from(2);
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if output::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let usage = e.downcast_ref::<UsageError>().is_some();
            output::error(&e, json);
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let db = cli.db.clone();
    match cli.command {
        Command::Import(a) => cmd_import::run(&db, a),
        Command::List(a) => cmd_list::list(&db, a),
        Command::Show(a) => cmd_list::show(&db, a),
        Command::Synth(a) => cmd_import::synth(a),
        Command::Demo(a) => cmd_import::demo(a),
        Command::Eval(a) => cmd_eval::run(&db, a),
        Command::Train(a) => cmd_search::train(&db, a),
        Command::Search(a) => cmd_search::search(&db, a),
        Command::Segment(a) => cmd_search::segment(&db, a),
        Command::Export(a) => cmd_search::export(&db, a),
        Command::Remove(a) => cmd_maintenance::remove(&db, a),
        Command::Check(a) => cmd_maintenance::check(&db, a),
        Command::Joints(a) => cmd_sensors::joints(&db, a),
        Command::SensorsSim(a) => cmd_sensors::sim(&db, a),
        Command::Words(a) => cmd_words::words(&db, a),
        Command::Motions(a) => cmd_words::motions(&db, a),
        Command::Synonyms(a) => cmd_words::synonyms(&db, a),
        Command::BodyMap(a) => cmd_body_map::run(a),
        Command::Serve(a) => cmd_serve::serve(&db, a),
        Command::Label(a) => cmd_label::label(&db, a),
        Command::Labels(a) => cmd_label::labels_cmd(&db, a),
        Command::Suggest(a) => cmd_label::suggest(&db, a),
    }
}
