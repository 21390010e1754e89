//! Command-line arguments. Every option's doc states its default.

use buyofu::ingest::datasets::Dataset;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// buyofu: a motion-capture database that you search with words.
#[derive(Debug, Parser)]
#[command(name = "buyofu", version, about)]
pub struct Cli {
    /// Database file [default: ./buyofu.db, or $BUYOFU_DB].
    #[arg(long, global = true, env = "BUYOFU_DB", default_value = "buyofu.db")]
    pub db: PathBuf,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Import BVH or ASF/AMC takes, or 6-DOF sensor files with --format sensors (files or folders, recursive) in one transaction.
    Import(ImportArgs),
    /// List collections and what they hold.
    List(ListArgs),
    /// Show one basic motion, its take and its words.
    Show(ShowArgs),
    /// Write synthetic performers' BVH takes and their labels.
    Synth(SynthArgs),
    /// Synthesise data, import it into buyofu-demo.db and show what it holds.
    Demo(DemoArgs),
    /// Reproduce the paper's experiments on a data folder (Markdown on stdout).
    Eval(EvalArgs),
    /// Print the estimated joint centres of an imported sensor take (JSON, metres).
    Joints(crate::cmd_sensors::JointsArgs),
    /// Attach virtual 6-DOF sensors to a BVH or AMC take and write a sensor file.
    SensorsSim(crate::cmd_sensors::SensorsSimArgs),
}

/// `buyofu eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Protocol.
    #[arg(long, value_enum)]
    pub dataset: buyofu::eval::Protocol,
    /// Data folder laid out like ../shared/data/... (the dataset's folder or its parent)
    /// [default: required, except for synthetic, which synthesises its own].
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Parts to evaluate (repeatable) [default: all six].
    #[arg(long)]
    pub part: Vec<buyofu::features::Part>,
    /// Write the JSON report here [default: none].
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Minimum training count of each query pair [default: 5; 1 for mocap6].
    #[arg(long)]
    pub min_pair_count: Option<usize>,
    /// Baseline variance threshold: a number or a percentile like p50 [default: p50].
    #[arg(long, default_value = "p50")]
    pub threshold: String,
    /// Only baseline, paper and default (no ablation rows) [default: off].
    #[arg(long)]
    pub quick: bool,
    /// Seed for synthetic data and concatenation order [default: 1].
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Candidates protocols: Gaussian sigma of the segmenter, frames at 30 fps [default: 2].
    #[arg(long, default_value_t = 2.0)]
    pub sigma: f64,
    /// Candidates protocols: boundary merge distance t_min, frames at 30 fps [default: 5].
    #[arg(long, default_value_t = 5.0)]
    pub t_min: f64,
    /// Candidates protocols: follow only the part's focus joint, not also wrists and ankles [default: off].
    #[arg(long)]
    pub single_focus: bool,
}

/// `buyofu import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// Collection to add to [default: default].
    #[arg(long, default_value = "default")]
    pub collection: String,
    /// Dataset conventions for names, performers, skeletons and segments [default: none].
    #[arg(long, value_enum)]
    pub dataset: Option<Dataset>,
    /// Labels file(s): take, start_frame, end_frame (0-based, inclusive), part, name [default: none].
    #[arg(long)]
    pub labels: Vec<PathBuf>,
    /// ASF skeleton for AMC files [default: the dataset's, else a lone .asf beside the AMC].
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// Performer of every imported take [default: the dataset's, else none].
    #[arg(long)]
    pub performer: Option<String>,
    /// Body-map TOML file placing the body points in an unknown skeleton [default: built-in maps].
    #[arg(long)]
    pub body_map: Option<PathBuf>,
    /// Length unit of BVH files: m, cm, mm or inch [default: detected from the leg length].
    #[arg(long)]
    pub units: Option<String>,
    /// Accept a frame count that differs from the header (use the frames present) [default: off].
    #[arg(long)]
    pub lenient: bool,
    /// Frame rate of AMC files, which do not state one [default: 120].
    #[arg(long, default_value_t = 120.0)]
    pub amc_fps: f64,
    /// Print a JSON summary instead of text [default: off].
    #[arg(long)]
    pub json: bool,
    /// Input format: skeletal (.bvh, .amc) or sensors (.tsv, .sensors 6-DOF sensor files) [default: skeletal].
    #[arg(long, value_enum, default_value = "skeletal")]
    pub format: buyofu::ingest::InputFormat,
    /// Sensor-map TOML (`[sensors] their_name = "r_forearm"`) for --format sensors [default: none].
    #[arg(long)]
    pub sensor_map: Option<PathBuf>,
    /// Files or folders.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

/// `buyofu list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Only this collection [default: all].
    #[arg(long)]
    pub collection: Option<String>,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// Basic motion id.
    pub motion_id: i64,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Random seed [default: 1].
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of performers [default: 4].
    #[arg(long, default_value_t = 4)]
    pub performers: usize,
    /// Labelled takes per performer [default: 6].
    #[arg(long, default_value_t = 6)]
    pub takes: usize,
}

/// `buyofu demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Working folder for the synthetic takes and the database [default: ./buyofu-demo].
    #[arg(long, default_value = "buyofu-demo")]
    pub dir: PathBuf,
    /// Random seed [default: 1].
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}
