//! `train`, `search`, `segment` and `export`.

use crate::UsageError;
use crate::args::{
    ClassesArg, ExportArgs, Preset, RuleArg, ScalingArg, SearchArgs, SegmentArgs, SourceArg,
    TrainArgs,
};
use crate::output;
use buyofu::engine::{self, SearchOptions, SegmentOptions, TrainOptions};
use buyofu::features::{FeatureParams, Part};
use buyofu::index::model::Config;
use buyofu::segment::SegmentParams;
use buyofu::store::{MotionSource, OpenMode, Store};
use buyofu::subspace::{DimRule, Scaling};
use buyofu::words::ClassMode;
use std::path::Path;

pub fn train(db: &Path, a: TrainArgs) -> anyhow::Result<()> {
    let mut store = Store::open_with(db, OpenMode::Existing)?;
    let (mut config, mut features) = match a.preset {
        Preset::Default => (Config::default_v(), FeatureParams::default()),
        Preset::Paper => (Config::paper(), FeatureParams::paper()),
    };
    features.points = a.points;
    if let Some(k) = a.kappa {
        config.clafic = config.clafic.kappa(k);
    }
    if let Some(r) = a.rule {
        config.clafic = config.clafic.rule(match r {
            RuleArg::SmallestAbove => DimRule::SmallestAbove,
            RuleArg::LargestBelow => DimRule::LargestBelow,
        });
    }
    if let Some(s) = a.scaling {
        config.clafic = config.clafic.scaling(match s {
            ScalingArg::Unit => Scaling::UnitLength,
            ScalingArg::Raw => Scaling::Raw,
        });
    }
    let parts = if a.part.is_empty() {
        Part::ALL.to_vec()
    } else {
        a.part.clone()
    };
    let opts = TrainOptions {
        from: a.from.clone(),
        config,
        features,
        parts,
    };
    let s = engine::train(&mut store, &opts)?;
    if a.json {
        return output::json(&serde_json::json!({
            "pairs": s.pairs, "words": s.words, "training_motions": s.training_motions,
            "indexed_motions": s.indexed_motions, "took_ms": s.took_ms,
        }));
    }
    crate::outln!(
        "trained {} parts on {} labelled motions: {} word pairs, {} words; indexed {} motions in {:.0} ms",
        opts.parts.len(),
        s.training_motions,
        s.pairs,
        s.words,
        s.indexed_motions,
        s.took_ms
    );
    Ok(())
}

pub fn search(db: &Path, a: SearchArgs) -> anyhow::Result<()> {
    let threshold = a
        .threshold
        .parse()
        .map_err(|e| UsageError(format!("--threshold: {e}")))?;
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    let source = match a.source {
        SourceArg::All => None,
        SourceArg::Manual => Some(MotionSource::Manual),
        SourceArg::Auto => Some(MotionSource::Auto),
    };
    let opts = SearchOptions {
        part: a.part,
        top: a.top,
        method: a.method,
        collections: a.collections.clone(),
        source,
        mode: a.classes.map(|c| match c {
            ClassesArg::Pairs => ClassMode::Pairs,
            ClassesArg::Words => ClassMode::Words,
            ClassesArg::Directed => ClassMode::DirectedPairs,
        }),
        weighting: if a.no_weighting { Some(false) } else { None },
        zt_norm: if a.no_zt_norm { Some(false) } else { None },
        suppress: if a.suppress >= 1.0 {
            None
        } else {
            Some(a.suppress)
        },
        explain: a.explain,
        duration_prior: a.duration_prior,
        baseline: buyofu::index::baseline::BaselineParams {
            threshold,
            ..Default::default()
        },
    };
    let out = engine::search(&store, &a.query, &opts)?;
    if a.json {
        return output::json(&out);
    }
    if !out.unknown_words.is_empty() {
        eprintln!("unknown words (ignored): {}", out.unknown_words.join(", "));
    }
    let pairs: Vec<String> = out.pairs.iter().map(|p| p.join("+")).collect();
    crate::outln!(
        "query `{}`: {} (part {}, {:.3} ms)",
        out.query,
        if pairs.is_empty() {
            "no known word pairs".into()
        } else {
            pairs.join(", ")
        },
        a.part,
        out.took_ms
    );
    for h in &out.hits {
        crate::outln!(
            "{:>3}. motion {:<6} score {:>8.4}  {} frames {}..={}  {}  [{}; {}]",
            h.rank,
            h.motion,
            h.score,
            h.take_path,
            h.start_frame,
            h.end_frame,
            h.name.as_deref().unwrap_or("(auto candidate)"),
            h.collection,
            h.performer.as_deref().unwrap_or("-")
        );
        if let Some(ex) = &h.explain {
            for e in ex {
                crate::outln!(
                    "       {:<24} weight {:.3} similarity {:.4}",
                    e.pair.join("+"),
                    e.weight,
                    e.similarity
                );
            }
        }
    }
    Ok(())
}

pub fn segment(db: &Path, a: SegmentArgs) -> anyhow::Result<()> {
    if a.f_max < a.f_min {
        return Err(UsageError(format!(
            "--f-max ({}) must be at least --f-min ({})",
            a.f_max, a.f_min
        ))
        .into());
    }
    let mut store = Store::open_with(db, OpenMode::Existing)?;
    let params = SegmentParams {
        sigma: a.sigma,
        t_min: a.t_min,
        f_min: a.f_min,
        f_max: a.f_max,
        ..Default::default()
    };
    let parts = if a.part.is_empty() {
        vec![Part::Whole]
    } else {
        a.part.clone()
    };
    let opts = SegmentOptions {
        collections: a.collections.clone(),
        parts,
        params,
    };
    let s = engine::segment(&mut store, &opts)?;
    if a.json {
        return output::json(&s);
    }
    crate::outln!(
        "segmented {} takes into {} candidates in {:.0} ms",
        s.takes,
        s.candidates,
        s.took_ms
    );
    for t in &s.per_take {
        crate::outln!(
            "  take {:<5} {:>6} candidates  {}",
            t.take,
            t.candidates,
            t.path
        );
    }
    Ok(())
}

pub fn export(db: &Path, a: ExportArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, OpenMode::ReadOnly)?;
    let opts = engine::export::ExportOptions {
        from_source: a.from_source,
        overwrite: a.force,
    };
    let s = engine::export::export_with(&store, a.motion_id, &a.out, &opts)?;
    if a.json {
        return output::json(&s);
    }
    crate::outln!(
        "wrote {} frames of motion {} to {} ({} skeleton)",
        s.frames,
        a.motion_id,
        s.file,
        s.skeleton
    );
    Ok(())
}
