//! The `buyofu` command: a thin layer over the library. Exit codes: 0 ok, 1 the
//! work failed (a bad file, an unknown id), 2 a usage error (as clap reports it).

mod args;
mod cmd_body_map;
mod cmd_eval;
mod cmd_import;
mod cmd_list;
mod cmd_search;
mod cmd_sensors;
mod output;

use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("buyofu: error: {e:#}");
            ExitCode::from(1)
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
        Command::Eval(a) => cmd_eval::run(a),
        Command::Train(a) => cmd_search::train(&db, a),
        Command::Search(a) => cmd_search::search(&db, a),
        Command::Segment(a) => cmd_search::segment(&db, a),
        Command::Export(a) => cmd_search::export(&db, a),
        Command::Joints(a) => cmd_sensors::joints(&db, a),
        Command::SensorsSim(a) => cmd_sensors::sim(a),
        Command::BodyMap(a) => cmd_body_map::run(a),
    }
}
