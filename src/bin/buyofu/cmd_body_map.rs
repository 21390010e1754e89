//! `body-map`: a ready-to-edit body-map TOML for a BVH file.

use anyhow::Context;
use buyofu::formats::{ReadOptions, read_bvh};
use buyofu::skeleton::body_map::BodyMap;
use clap::Args;
use std::path::PathBuf;

/// `buyofu body-map`.
#[derive(Debug, Args)]
pub struct BodyMapArgs {
    /// The BVH file.
    pub file: PathBuf,
    /// Accept a frame count that differs from the header [default: off].
    #[arg(long)]
    pub lenient: bool,
}

pub fn run(a: BodyMapArgs) -> anyhow::Result<()> {
    let opts = ReadOptions {
        lenient: a.lenient,
        ..Default::default()
    };
    let take = read_bvh(&a.file, &opts).with_context(|| format!("reading {}", a.file.display()))?;
    print!(
        "{}",
        BodyMap::guess_toml(&take, &a.file.display().to_string())
    );
    Ok(())
}
