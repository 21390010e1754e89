//! `list` and `show`.

use crate::args::{ListArgs, ShowArgs};
use crate::output;
use buyofu::store::{OpenMode, Store};
use std::path::Path;

pub fn list(db: &Path, a: ListArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    if let Some(name) = &a.collection {
        buyofu::engine::check_collections(&store, std::slice::from_ref(name))?;
    }
    let cols = store.collections(a.collection.as_deref())?;
    if a.json {
        return output::json(&serde_json::json!({ "collections": cols }));
    }
    if cols.is_empty() {
        crate::outln!(
            "{} holds no collections yet (buyofu import PATH...)",
            db.display()
        );
    }
    for c in cols {
        crate::outln!(
            "{}: {} takes, {} basic motions, {} frames; performers: {}",
            c.name,
            c.takes,
            c.basic_motions,
            c.frames,
            crate::output::joined_or(&c.performers, "-")
        );
    }
    Ok(())
}

pub fn show(db: &Path, a: ShowArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    let d = match buyofu::engine::show::motion_detail(&store, a.motion_id) {
        Err(buyofu::engine::EngineError::Store(buyofu::store::StoreError::NoSuchMotion(id))) => {
            anyhow::bail!("no basic motion with id {id} in {}", db.display())
        }
        other => other?,
    };
    if a.json {
        return output::json(&d);
    }
    let (m, t) = (&d.motion, &d.take);
    crate::outln!(
        "motion {} ({}): {}",
        m.id,
        m.source,
        buyofu::engine::motion_label(m.name.as_deref(), m.source, None)
    );
    crate::outln!(
        "  words: {}",
        if m.words.is_empty() {
            "-".into()
        } else {
            m.words.join(" ")
        }
    );
    crate::outln!(
        "  frames {}..={} of take {} ({} frames at {} fps), part {}",
        m.start_frame,
        m.end_frame,
        t.id,
        t.frames,
        t.fps,
        m.part
    );
    crate::outln!(
        "  take: {} [{}], collection {}, performer {}",
        t.source_path,
        t.format,
        t.collection,
        t.performer.as_deref().unwrap_or("-")
    );
    crate::outln!(
        "  body map {}, {:.4} m per file unit, own leg {:.3} m",
        t.body_map,
        t.metres_per_unit,
        t.own_leg_m
    );
    Ok(())
}
