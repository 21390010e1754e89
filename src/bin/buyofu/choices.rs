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

/// `--dataset` of `eval`: a protocol by its name ([`Protocol::TABLE`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProtocolArg(pub Protocol);

impl clap::ValueEnum for ProtocolArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [ProtocolArg; Protocol::ALL.len()] = {
            let mut all = [ProtocolArg(Protocol::Hdm05); Protocol::ALL.len()];
            let mut i = 0;
            while i < all.len() {
                all[i] = ProtocolArg(Protocol::ALL[i]);
                i += 1;
            }
            all
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.summary()))
    }
}

impl From<ProtocolArg> for Protocol {
    fn from(p: ProtocolArg) -> Protocol {
        p.0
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
