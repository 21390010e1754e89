//! `train`, `search`, `segment` and `export`.

use crate::UsageError;
use crate::args::{
    ClassesArg, ExportArgs, KernelArg, Preset, RuleArg, ScalingArg, SearchArgs, SegmentArgs,
    SourceArg, TrainArgs,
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
        if s == ScalingArg::Raw && a.kernel.is_none() {
            config.kernel = None;
        }
    }
    match a.kernel {
        Some(KernelArg::Linear) => config.kernel = None,
        Some(KernelArg::Rbf) => {
            if config.clafic.scaling == Scaling::Raw {
                return Err(UsageError(
                    "--kernel rbf needs unit-length scaling (not --scaling raw, nor the paper preset's raw x)".into(),
                )
                .into());
            }
            config.kernel = Some(config.kernel.unwrap_or_default());
        }
        None => {}
    }
    if let Some(n) = a.landmarks {
        let Some(k) = config.kernel.as_mut() else {
            return Err(UsageError(
                "--landmarks sets the RBF map's landmarks: not with --kernel linear, --scaling raw or the paper preset".into(),
            )
            .into());
        };
        k.max_landmarks = n as usize;
    }
    let parts = crate::args::parts_or(&a.part, &Part::ALL);
    let opts = TrainOptions {
        from: a.from.clone(),
        config,
        features,
        parts,
    };
    let pb = output::progress(opts.parts.len() as u64, "training parts");
    let s = engine::train_with_progress(&mut store, &opts, &|d, _| pb.set_position(d as u64))?;
    pb.finish_and_clear();
    if a.json {
        return output::json(&s);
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
    let mut fusion = match &a.fusion {
        Some(f) => f
            .parse::<buyofu::rank::Fusion>()
            .map_err(|e| UsageError(format!("--fusion: {e}")))?,
        None => buyofu::rank::Fusion::default(),
    };
    if let Some(p) = a.duration_prior {
        fusion.duration_prior = p as f32;
    }
    let opts = SearchOptions {
        part: a.part,
        top: a.top,
        collections: a.collections.clone(),
        source,
        explain: a.explain,
        rank: buyofu::rank::RankParams {
            method: a.method.into(),
            query: buyofu::rank::QueryOverrides {
                mode: a.classes.map(|c| match c {
                    ClassesArg::Pairs => ClassMode::Pairs,
                    ClassesArg::Words => ClassMode::Words,
                    ClassesArg::Directed => ClassMode::DirectedPairs,
                }),
                weighting: a
                    .no_weighting
                    .then_some(buyofu::index::model::Weighting::None),
                zt_norm: a.no_zt_norm.then_some(false),
            },
            suppress: if a.suppress >= 1.0 {
                None
            } else {
                Some(a.suppress)
            },
            fusion,
            baseline: buyofu::index::baseline::BaselineParams {
                threshold,
                ..Default::default()
            },
            ..Default::default()
        },
    };
    if a.like.is_none() && (a.skeleton.is_some() || a.frames.is_some()) {
        return Err(UsageError(
            "--skeleton and --frames go with --like FILE, not with words".into(),
        )
        .into());
    }
    let out = match (&a.like, &a.query) {
        (Some(like), _) => {
            let example = match like.trim().parse::<i64>() {
                Ok(id) => {
                    if a.skeleton.is_some() || a.frames.is_some() {
                        return Err(UsageError(
                            "--skeleton and --frames go with --like FILE, not a motion id".into(),
                        )
                        .into());
                    }
                    engine::LikeExample::Motion(id)
                }
                Err(_) => engine::LikeExample::File {
                    path: like.into(),
                    skeleton: a.skeleton.clone(),
                    frames: a.frames,
                },
            };
            engine::search_like(&store, &example, &opts)?
        }
        (None, Some(q)) if q.trim().is_empty() => {
            return Err(UsageError(
                "the query is empty: give words (`buyofu words` lists them) or --like".into(),
            )
            .into());
        }
        (None, Some(q)) => engine::search(&store, q, &opts)?,
        (None, None) => return Err(UsageError("give a query text or --like".into()).into()),
    };
    if a.json {
        return output::json(&out);
    }
    crate::outln!("{}", what_happened(&out, a.part));
    if out.hits.is_empty() {
        let has_auto = !store
            .motions(&buyofu::store::MotionFilter {
                collections: a.collections.clone(),
                source: Some(MotionSource::Auto),
                take: None,
            })?
            .is_empty();
        if source == Some(MotionSource::Auto) && !has_auto {
            crate::outln!(
                "no auto candidates yet: run `buyofu segment` to cut long takes into candidates"
            );
        } else if out.classes.is_empty() {
            crate::outln!("no hits: no query word is known (`buyofu words` lists them)");
        } else {
            crate::outln!("no hits among the selected motions");
        }
        return Ok(());
    }
    // Word queries show the match strength (0-100, comparable across
    // queries); query by example and a library without the references, the score.
    let strength = out.like.is_none() && out.hits.iter().all(|h| h.strength.is_some());
    crate::outln!(
        "{:>3} {:>7}  {:<28} {:<10} {:<22} {:>16} {:>7}",
        "#",
        "motion",
        "name",
        "collection",
        "take",
        "frames (s)",
        if strength { "match" } else { "score" }
    );
    for h in &out.hits {
        let shown = match h.strength.filter(|_| strength) {
            Some(m) => format!("{m:.0}"),
            None => output::score(h.score),
        };
        crate::outln!(
            "{:>3} {:>7}  {:<28} {:<10} {:<22} {:>16} {:>7}",
            h.rank,
            h.motion,
            output::fit(&h.label, 28),
            output::fit(&h.collection, 10),
            output::fit_middle(&h.take_stem, 22),
            format!("{}-{} ({:.1})", h.start_frame, h.end_frame, h.seconds),
            shown
        );
        if let Some(c) = &h.candidate {
            crate::outln!(
                "{:>11}  candidate {} inside: frames {}-{}",
                "",
                c.motion,
                c.start_frame,
                c.end_frame
            );
        }
        if a.verbose {
            crate::outln!(
                "     motion {}, take {}: {} [performer {}]",
                h.motion,
                h.take,
                h.take_path,
                h.performer.as_deref().unwrap_or("-")
            );
        }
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

/// One line: the classes used (pairs, or single words where no pair is trained),
/// the changes made to the query, unknown words with suggestions.
fn what_happened(out: &engine::SearchOutput, part: Part) -> String {
    if out.like.is_some() {
        return format!(
            "{} (part {part}): most alike first, the example left out",
            out.query
        );
    }
    let mut s = format!("`{}` (part {part}): ", out.query);
    let pairs: Vec<String> = out
        .classes
        .iter()
        .filter(|c| c.kind != "word")
        .map(|c| c.words.join("+"))
        .collect();
    let singles: Vec<String> = out
        .classes
        .iter()
        .filter(|c| c.kind == "word")
        .map(|c| c.words.join(""))
        .collect();
    let mut parts = Vec::new();
    if !pairs.is_empty() {
        parts.push(format!("pairs {}", pairs.join(", ")));
    }
    if !singles.is_empty() {
        let why = if out.words.len() > 1 && pairs.is_empty() {
            " (no trained pair)"
        } else if out.words.len() > 1 {
            " (in no trained pair)"
        } else {
            ""
        };
        parts.push(format!("single words {}{why}", singles.join(", ")));
    }
    if parts.is_empty() {
        parts.push("no known words".into());
    }
    s.push_str(&parts.join("; "));
    if !out.corrections.is_empty() {
        let c: Vec<String> = out
            .corrections
            .iter()
            .map(|c| format!("{} -> {}", c.from, c.to))
            .collect();
        s.push_str(&format!("; read {}", c.join(", ")));
    }
    for w in &out.unknown_words {
        let none = Vec::new();
        s.push_str("; ");
        s.push_str(&buyofu::words::describe_unknown(
            w,
            out.related.get(w).unwrap_or(&none),
            out.suggestions.get(w).unwrap_or(&none),
        ));
    }
    if out.matched_names_total > 1 {
        let shown: Vec<String> = out
            .matched_names
            .iter()
            .take(4)
            .map(|m| format!("{} ({}, {})", m.name, m.count, m.collections.join("+")))
            .collect();
        let more = out.matched_names_total - shown.len();
        s.push_str(&format!(
            "; names matched: {}{}",
            shown.join(", "),
            if more > 0 {
                format!(" and {more} more (--json lists 10)")
            } else {
                String::new()
            }
        ));
    }
    if let (Some(n), 0) = (&out.names, out.matched_names_total) {
        s.push_str(&format!("; {} own names first", n.own));
    }
    if out.score_scale == "per-source" {
        s.push_str("; scores standardised per source");
    }
    s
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
    let parts = crate::args::parts_or(&a.part, &[Part::Whole]);
    let opts = SegmentOptions {
        collections: a.collections.clone(),
        parts,
        params,
    };
    let n = store.takes(&opts.collections)?.len();
    let pb = output::progress(n as u64, "segmenting takes");
    let s = engine::segment_with_progress(&mut store, &opts, &|d, _| pb.set_position(d as u64))?;
    pb.finish_and_clear();
    if a.json {
        return output::json(&s);
    }
    crate::outln!(
        "segmented {} takes into {} candidates in {:.0} ms{}",
        s.takes,
        s.candidates,
        s.took_ms,
        if a.verbose {
            ""
        } else {
            " (--verbose: per take)"
        }
    );
    for t in s.per_take.iter().filter(|_| a.verbose) {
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
