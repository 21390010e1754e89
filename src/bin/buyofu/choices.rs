//! The command line's spellings of the library's enums: clap derives live here,
//! in the binary, and each maps onto the library type it names.

use buyofu::eval::Protocol;
use buyofu::ingest::{InputFormat, datasets::Dataset};
use buyofu::rank::Method;

/// `--dataset` of `import`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DatasetArg {
    /// Bandai Namco Research Motiondataset (BVH).
    Bandai,
    /// HDM05 cut clips (ASF/AMC).
    Hdm05,
    /// CMU mocap6 long exercise takes (AMC, segments.tsv).
    Mocap6,
    /// buyofu's synthetic performers (`buyofu synth`).
    Synth,
}

impl From<DatasetArg> for Dataset {
    fn from(d: DatasetArg) -> Dataset {
        match d {
            DatasetArg::Bandai => Dataset::Bandai,
            DatasetArg::Hdm05 => Dataset::Hdm05,
            DatasetArg::Mocap6 => Dataset::Mocap6,
            DatasetArg::Synth => Dataset::Synth,
        }
    }
}

/// `--format` of `import`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputFormatArg {
    /// BVH and ASF/AMC files.
    Skeletal,
    /// buyofu 6-DOF sensor files (`.tsv`, `.sensors`).
    Sensors,
}

impl From<InputFormatArg> for InputFormat {
    fn from(f: InputFormatArg) -> InputFormat {
        match f {
            InputFormatArg::Skeletal => InputFormat::Skeletal,
            InputFormatArg::Sensors => InputFormat::Sensors,
        }
    }
}

/// `--method` of `search`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// CLAFIC word-pair subspaces (eq 11).
    Clafic,
    /// The authors' earlier method (mean and variance per word).
    Baseline,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Clafic => Method::Clafic,
            MethodArg::Baseline => Method::Baseline,
        }
    }
}

/// `--dataset` of `eval`: a protocol by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtocolArg {
    /// HDM05: 5 folds by actor; query = class words; relevant = same class.
    Hdm05,
    /// Bandai dataset-2: 3 folds by performer group; query = content words.
    BandaiPerformer,
    /// Bandai dataset-2: 3 folds by take number; query = content and style words.
    BandaiTake,
    /// Bandai dataset-2: query = the content words only; relevant = that content.
    BandaiContent,
    /// CMU mocap6: train on one subject's segments, search the other's candidates.
    Mocap6,
    /// Held-out HDM05 clips joined into long takes, then the candidates protocol.
    ConcatHdm05,
    /// Held-out Bandai clips joined into long takes, then the candidates protocol.
    ConcatBandai,
    /// buyofu's synthetic performers: folds by performer.
    Synthetic,
    /// Query by example on HDM05: a held-out performer's clips against the others'.
    Hdm05Qbe,
    /// Query by example on Bandai: one performer group's clips against the others'.
    BandaiQbe,
    /// Query by example on mocap6: a labelled segment against the other subject's candidates.
    Mocap6Qbe,
}

impl From<ProtocolArg> for Protocol {
    fn from(p: ProtocolArg) -> Protocol {
        match p {
            ProtocolArg::Hdm05 => Protocol::Hdm05,
            ProtocolArg::BandaiPerformer => Protocol::BandaiPerformer,
            ProtocolArg::BandaiTake => Protocol::BandaiTake,
            ProtocolArg::BandaiContent => Protocol::BandaiContent,
            ProtocolArg::Mocap6 => Protocol::Mocap6,
            ProtocolArg::ConcatHdm05 => Protocol::ConcatHdm05,
            ProtocolArg::ConcatBandai => Protocol::ConcatBandai,
            ProtocolArg::Synthetic => Protocol::Synthetic,
            ProtocolArg::Hdm05Qbe => Protocol::Hdm05Qbe,
            ProtocolArg::BandaiQbe => Protocol::BandaiQbe,
            ProtocolArg::Mocap6Qbe => Protocol::Mocap6Qbe,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn every_protocol_spelling_is_the_library_name() {
        for p in ProtocolArg::value_variants() {
            let name = p.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(Protocol::from(*p).name(), name);
        }
        assert_eq!(ProtocolArg::value_variants().len(), Protocol::ALL.len());
    }
}
