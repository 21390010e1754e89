//! `words`, `motions` and `synonyms`: what the database knows, so a user can find
//! the words to type and the ids to `show`.

use crate::output;
use anyhow::Context;
use buyofu::features::Part;
use buyofu::store::Store;
use buyofu::words::Synonyms;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// `buyofu words`.
#[derive(Debug, Args)]
pub struct WordsArgs {
    /// Part whose model to read: whole, head, right-arm, left-arm, chest, legs [default: whole].
    #[arg(long, default_value = "whole")]
    pub part: Part,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu motions`.
#[derive(Debug, Args)]
pub struct MotionsArgs {
    /// Only this collection (also spelled `--in`) [default: all].
    #[arg(long, visible_alias = "in")]
    pub collection: Option<String>,
    /// Only motions whose name contains this text, case-insensitive [default: all].
    #[arg(long)]
    pub name: Option<String>,
    /// Only the motions of this take id [default: all].
    #[arg(long)]
    pub take: Option<i64>,
    /// Also list auto candidates [default: off: labelled motions and takes only].
    #[arg(long)]
    pub auto: bool,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu synonyms`.
#[derive(Debug, Args)]
pub struct SynonymsArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: SynonymsAction,
}

/// Synonym actions.
#[derive(Debug, Subcommand)]
pub enum SynonymsAction {
    /// Replace the stored synonyms with a TOML file of `typed = "trained words"` lines.
    Set {
        /// The TOML file, e.g. `stroll = "walk"`.
        file: PathBuf,
    },
    /// Print the stored synonyms.
    Show,
    /// Remove every stored synonym.
    Clear,
}

pub fn words(db: &Path, a: WordsArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, buyofu::store::OpenMode::ReadOnly)?;
    let v = match buyofu::engine::vocabulary::vocabulary(&store, a.part) {
        Err(buyofu::engine::EngineError::NoModel(_)) => anyhow::bail!(
            "no trained model for part `{}` in {}; run `buyofu train` first",
            a.part,
            db.display()
        ),
        other => other?,
    };
    if a.json {
        return output::json(&v);
    }
    let (words, pairs, synonyms) = (&v.words, &v.pairs, &v.synonyms);
    crate::outln!(
        "{} words, {} word pairs (part {}; counts are training motions):",
        words.len(),
        pairs.len(),
        a.part
    );
    let cells: Vec<String> = words
        .iter()
        .map(|w| format!("{} ({})", w.word, w.count))
        .collect();
    print_wrapped("  ", &cells)?;
    crate::outln!("pairs:");
    let cells: Vec<String> = pairs
        .iter()
        .map(|p| format!("{}+{} ({})", p.pair[0], p.pair[1], p.count))
        .collect();
    print_wrapped("  ", &cells)?;
    if synonyms.is_empty() {
        crate::outln!("synonyms: none (buyofu synonyms set FILE.toml)");
    } else {
        crate::outln!("synonyms:");
        for (k, v) in synonyms {
            crate::outln!("  {k} = {v}");
        }
    }
    Ok(())
}

/// Prints cells separated by two spaces, wrapped at 100 columns.
fn print_wrapped(indent: &str, cells: &[String]) -> anyhow::Result<()> {
    let mut line = String::from(indent);
    for c in cells {
        if line.len() > indent.len() && line.len() + c.len() + 2 > 100 {
            crate::outln!("{line}");
            line = String::from(indent);
        }
        if line.len() > indent.len() {
            line.push_str("  ");
        }
        line.push_str(c);
    }
    if line.len() > indent.len() {
        crate::outln!("{line}");
    }
    Ok(())
}

pub fn motions(db: &Path, a: MotionsArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, buyofu::store::OpenMode::ReadOnly)?;
    let rows = buyofu::engine::listing::list_motions(
        &store,
        &buyofu::engine::listing::ListOptions {
            collections: a.collection.iter().cloned().collect(),
            name: a.name.clone(),
            take: a.take,
            auto: a.auto,
        },
    )?;
    if a.json {
        return output::json(&serde_json::json!({ "motions": rows }));
    }
    if rows.is_empty() {
        crate::outln!("no basic motions match (buyofu list shows the collections)");
        return Ok(());
    }
    crate::outln!(
        "{:>6}  {:<30} {:<10} {:<26} {:>13} {:>7}",
        "id",
        "name",
        "collection",
        "take",
        "frames",
        "seconds"
    );
    for r in &rows {
        crate::outln!(
            "{:>6}  {:<30} {:<10} {:<26} {:>13} {:>7.2}",
            r.motion,
            output::fit(&r.label, 30),
            output::fit(&r.collection, 10),
            output::fit_middle(&r.take_stem, 26),
            format!("{}-{}", r.start_frame, r.end_frame),
            r.seconds
        );
    }
    crate::outln!("{} motions", rows.len());
    Ok(())
}

pub fn synonyms(db: &Path, a: SynonymsArgs) -> anyhow::Result<()> {
    let mut store = Store::open_with(db, buyofu::store::OpenMode::Existing)?;
    match a.action {
        SynonymsAction::Set { file } => {
            let text = buyofu::ingest::side_file::read_side_text(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            let s = Synonyms::from_toml(&text).with_context(|| file.display().to_string())?;
            store.set_synonyms(&s.pairs())?;
            crate::outln!("stored {} synonyms in {}", s.pairs().len(), db.display());
        }
        SynonymsAction::Show => {
            for (k, v) in store.synonyms()? {
                crate::outln!("{k} = \"{v}\"");
            }
        }
        SynonymsAction::Clear => {
            store.set_synonyms(&[])?;
            crate::outln!("removed every synonym from {}", db.display());
        }
    }
    Ok(())
}
