//! `remove` and `check`.

use crate::args::{CheckArgs, RemoveArgs};
use crate::output;
use buyofu::engine::maintenance::{self, Removal};
use buyofu::store::{OpenMode, Store};
use std::path::Path;

pub fn remove(db: &Path, a: RemoveArgs) -> anyhow::Result<()> {
    let what = match (a.take, a.collection) {
        (Some(t), _) => Removal::Take(t),
        (None, Some(c)) => Removal::Collection(c),
        (None, None) => {
            return Err(crate::UsageError("give --take ID or --collection NAME".into()).into());
        }
    };
    let mut store = Store::open_with(db, OpenMode::Existing)?;
    let s = maintenance::remove(&mut store, &what)?;
    if a.json {
        return output::json(&s);
    }
    crate::outln!(
        "removed {} takes and {} basic motions/candidates from {}; {} dictionary rows remain",
        s.takes_removed,
        s.motions_removed,
        db.display(),
        s.indexed_motions
    );
    Ok(())
}

pub fn check(db: &Path, a: CheckArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    let r = maintenance::check(&store)?;
    if a.json {
        output::json(&r)?;
    } else if r.ok {
        crate::outln!(
            "{}: ok ({} takes, {} motions, trained parts: {})",
            db.display(),
            r.takes,
            r.motions,
            crate::output::joined_or(&r.indexed_parts, "none")
        );
    } else {
        for p in &r.problems {
            crate::outln!("problem: {p}");
        }
    }
    if !r.ok {
        anyhow::bail!("{}: {} problem(s) found", db.display(), r.problems.len());
    }
    Ok(())
}
