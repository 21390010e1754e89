//! Evaluation data: standardised takes and the labelled clips cut from them.

use crate::features::{FeatureParams, Part, PartFrames};
use crate::ingest::{self, ImportOptions, IngestError, datasets::Dataset};
use crate::standardise::StandardisedTake;
use std::path::PathBuf;

/// A take in memory.
#[derive(Debug, Clone)]
pub struct EvalTake {
    /// File stem.
    pub stem: String,
    /// Performer (or group).
    pub performer: String,
    /// Standardised frames.
    pub frames: StandardisedTake,
}

/// A labelled clip (basic motion) of a take.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Index into [`EvalSet::takes`].
    pub take: usize,
    /// First frame.
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
    /// Its name.
    pub name: String,
}

impl Clip {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.end + 1 - self.start
    }
}

/// Takes and clips of one data folder.
#[derive(Debug, Clone, Default)]
pub struct EvalSet {
    /// The takes.
    pub takes: Vec<EvalTake>,
    /// The clips, in take order.
    pub clips: Vec<Clip>,
}

impl EvalSet {
    /// Loads a folder with a dataset adapter (the import path, without a store).
    pub fn load(paths: &[PathBuf], dataset: Option<Dataset>) -> Result<EvalSet, IngestError> {
        let opts = ImportOptions {
            dataset,
            features: FeatureParams {
                points: 2,
                velocity: false,
                ..FeatureParams::paper()
            },
            ..Default::default()
        };
        let prepared = ingest::prepare(paths, &opts, &|| {})?;
        let mut set = EvalSet::default();
        for t in prepared {
            let ti = set.takes.len();
            for m in &t.motions {
                if let Some(name) = &m.name {
                    set.clips.push(Clip {
                        take: ti,
                        start: m.start_frame,
                        end: m.end_frame,
                        name: name.clone(),
                    });
                }
            }
            set.takes.push(EvalTake {
                stem: t.stem,
                performer: t.performer.unwrap_or_default(),
                frames: t.frames,
            });
        }
        Ok(set)
    }

    /// Performer of a clip.
    pub fn performer(&self, c: &Clip) -> &str {
        &self.takes[c.take].performer
    }

    /// Row-major feature vectors of `clips` for one part and parameter set.
    pub fn features(
        &self,
        clips: &[Clip],
        part: Part,
        params: &FeatureParams,
    ) -> (Vec<f32>, usize) {
        let mut frames: Vec<Option<PartFrames>> = vec![None; self.takes.len()];
        let mut out = Vec::new();
        let mut dim = 0;
        for c in clips {
            let pf = frames[c.take]
                .get_or_insert_with(|| PartFrames::new(&self.takes[c.take].frames, part, params));
            dim = pf.dim();
            let at = out.len();
            out.resize(at + dim, 0.0);
            // Clips come from the dataset's own labels, already checked against the take.
            if pf.vector_into(c.start, c.end, &mut out[at..]).is_err() {
                out[at..].fill(0.0);
            }
        }
        (out, dim)
    }
}
