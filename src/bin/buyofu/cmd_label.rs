//! `label` and `labels export`: naming motions without writing a labels file.

use crate::UsageError;
use buyofu::engine::labels::{self, NewLabel};
use buyofu::engine::{EngineError, output::Protected};
use buyofu::store::{OpenMode, Store};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// `buyofu label TAKE START END NAME` | `buyofu label --remove MOTION`.
#[derive(Debug, Args)]
pub struct LabelArgs {
    /// The take's id (as `motions`, `show` and `search --json` give it).
    pub take: Option<i64>,
    /// First frame, 0-based.
    pub start: Option<i64>,
    /// Last frame, inclusive (at least START + 1).
    pub end: Option<i64>,
    /// The motion's name, up to 200 characters, e.g. "hikite -> mae geri".
    pub name: Option<String>,
    /// The part the name is about: whole, head, right-arm, left-arm, chest, legs [default: whole].
    #[arg(long, default_value = "whole")]
    pub part: buyofu::features::Part,
    /// Delete this labelled motion (its id) instead of adding one.
    #[arg(long, value_name = "MOTION", conflicts_with_all = ["take", "start", "end", "name"])]
    pub remove: Option<i64>,
    /// Print JSON: `{"motion":{..}}` (added) or `{"removed":{..}}` [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu labels ...`.
#[derive(Debug, Args)]
pub struct LabelsArgs {
    #[command(subcommand)]
    pub action: LabelsAction,
}

/// What to do with the labels.
#[derive(Debug, Subcommand)]
pub enum LabelsAction {
    /// Write every label as a labels file (the `import --labels` format).
    Export {
        /// The file to write.
        file: PathBuf,
        /// Only this collection's labels (repeatable) [default: all].
        #[arg(long = "collection", visible_alias = "in")]
        collections: Vec<String>,
        /// Replace an existing file [default: off].
        #[arg(long)]
        force: bool,
    },
}

/// A label's field out of its limits is a usage error (exit 2).
fn usage(e: EngineError) -> anyhow::Error {
    match e {
        EngineError::Label { .. } => UsageError(e.to_string()).into(),
        other => other.into(),
    }
}

pub fn label(db: &Path, a: LabelArgs) -> anyhow::Result<()> {
    if let Some(id) = a.remove {
        let mut store = Store::open_with(db, OpenMode::Existing)?;
        let m = labels::remove_label(&mut store, id).map_err(usage)?;
        if a.json {
            return crate::output::json(&serde_json::json!({ "removed": m }));
        }
        crate::outln!(
            "removed motion {id} ({}, take {}, frames {}..={})",
            m.name.as_deref().unwrap_or("unnamed"),
            m.take,
            m.start_frame,
            m.end_frame
        );
        return Ok(());
    }
    let (Some(take), Some(start), Some(end), Some(name)) = (a.take, a.start, a.end, a.name) else {
        return Err(UsageError(
            "give TAKE START END NAME (e.g. `buyofu label 3 120 180 \"hikite -> mae geri\"`), or --remove MOTION".into(),
        )
        .into());
    };
    // Checked before the database is opened: a bad name never waits for a lock.
    labels::check_name(&name).map_err(usage)?;
    let mut store = Store::open_with(db, OpenMode::Existing)?;
    let l = NewLabel {
        take,
        start_frame: start,
        end_frame: end,
        part: a.part,
        name,
    };
    let m = labels::add_label(&mut store, &l).map_err(usage)?;
    if a.json {
        return crate::output::json(&serde_json::json!({ "motion": m }));
    }
    crate::outln!(
        "added motion {} `{}` (take {}, frames {}..={}, part {})",
        m.id,
        m.name.as_deref().unwrap_or(""),
        m.take,
        m.start_frame,
        m.end_frame,
        m.part
    );
    Ok(())
}

pub fn labels_cmd(db: &Path, a: LabelsArgs) -> anyhow::Result<()> {
    match a.action {
        LabelsAction::Export {
            file,
            collections,
            force,
        } => {
            let store = Store::open_with(db, OpenMode::ReadOnly)?;
            let text = labels::export_labels(&store, &collections)?;
            let n = text.lines().count() - 1;
            buyofu::engine::output::write_output(&file, force, &Protected::database(db), |w| {
                w.write_all(text.as_bytes())
            })?;
            crate::outln!("wrote {n} labels to {}", file.display());
        }
    }
    Ok(())
}

/// `buyofu suggest TAKE START END`.
#[derive(Debug, Args)]
pub struct SuggestArgs {
    /// The take's id.
    pub take: i64,
    /// First frame, 0-based.
    pub start: usize,
    /// Last frame, inclusive (at least START + 1).
    pub end: usize,
    /// The part whose model scores the span: whole, head, right-arm, left-arm, chest, legs [default: whole].
    #[arg(long, default_value = "whole")]
    pub part: buyofu::features::Part,
    /// How many names [default: 3].
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub top: u16,
    /// Print JSON: `{"take", "start_frame", "end_frame", "part", "names": [{"name", "score", "count"}]}` [default: off].
    #[arg(long)]
    pub json: bool,
}

pub fn suggest(db: &Path, a: SuggestArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    let s = buyofu::engine::suggest::suggest_names(
        &store,
        a.take,
        a.start,
        a.end,
        a.part,
        usize::from(a.top),
    )
    .map_err(|e| match e {
        EngineError::Param { .. } => UsageError(e.to_string()).into(),
        other => anyhow::Error::from(other),
    })?;
    if a.json {
        return crate::output::json(&s);
    }
    crate::outln!(
        "names for take {}, frames {}..={} (part {}), best first:",
        s.take,
        s.start_frame,
        s.end_frame,
        s.part
    );
    for n in &s.names {
        crate::outln!("  {:>7.2}  {} ({} trained)", n.score, n.name, n.count);
    }
    Ok(())
}
