//! Command-line arguments. Every option's doc states its default.

use crate::choices::{DatasetArg, InputFormatArg, MethodArg, ProtocolArg};
use buyofu::features::Part;
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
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

/// Parses the command line. Every option's doc already states its default, so
/// clap's own `[default: ..]` is hidden (it printed each default twice).
pub fn parse() -> Result<Cli, clap::Error> {
    // `--db` is global (so it can stand anywhere); `demo` writes (and first
    // deletes) its own database under `--dir`, so it refuses a `--db` rather
    // than ignore it or delete the user's database, and its help does not offer
    // one: it has a hidden `--db` of its own, which the global one does not
    // replace. (Commands that read no database at all accept it, so that
    // scripts can pass one `--db` to every command.)
    let cmd = hide_defaults(Cli::command()).mut_subcommand("demo", |c| {
        c.arg(
            clap::Arg::new("db")
                .long("db")
                .hide(true)
                .value_parser(clap::value_parser!(PathBuf)),
        )
    });
    let m = cmd.try_get_matches()?;
    let given =
        |m: &clap::ArgMatches| m.value_source("db") == Some(clap::parser::ValueSource::CommandLine);
    if let Some(("demo", sub)) = m.subcommand()
        && (given(&m) || given(sub))
    {
        let sub = "demo";
        return Err(Cli::command().error(
            clap::error::ErrorKind::ArgumentConflict,
            format!("`buyofu {sub}` writes its database under --dir: drop --db"),
        ));
    }
    Cli::from_arg_matches(&m)
}

fn hide_defaults(c: clap::Command) -> clap::Command {
    c.mut_args(|a| a.hide_default_value(true))
        .mut_subcommands(hide_defaults)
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
    /// Learn every part's CLAFIC word-pair subspaces from the labelled motions and index all motions.
    Train(TrainArgs),
    /// Search basic motions with words, e.g. `buyofu search "left arm middle block"`.
    Search(SearchArgs),
    /// Find candidate basic motions in long takes and index them (source `auto`).
    Segment(SegmentArgs),
    /// Write a basic motion (a search hit) as a BVH clip.
    Export(ExportArgs),
    /// Remove a take or a whole collection, with its motions, candidates and dictionary rows (one transaction).
    Remove(RemoveArgs),
    /// Check the database: SQLite integrity, every take with its frames and motions, dictionaries matching the models.
    Check(CheckArgs),
    /// Reproduce the paper's experiments on a data folder (Markdown on stdout).
    Eval(EvalArgs),
    /// Print the joint centres of an imported sensor take (JSON, metres), with the
    /// sensor offsets its import used (its session's calibration).
    Joints(crate::cmd_sensors::JointsArgs),
    /// Attach virtual 6-DOF sensors to a BVH or AMC take and write a sensor file.
    SensorsSim(crate::cmd_sensors::SensorsSimArgs),
    /// The trained vocabulary: words with counts, word pairs, user synonyms.
    Words(crate::cmd_words::WordsArgs),
    /// Basic motions with their ids, names and frames (ids for `show` and `export`).
    Motions(crate::cmd_words::MotionsArgs),
    /// User synonyms stored in the database (`buyofu synonyms set FILE.toml`).
    Synonyms(crate::cmd_words::SynonymsArgs),
    /// Name a span of a take (`label TAKE START END NAME`) or delete a label (`label --remove MOTION`); one transaction.
    Label(crate::cmd_label::LabelArgs),
    /// Labels as a file: `labels export FILE.tsv` writes them in the `import --labels` format.
    Labels(crate::cmd_label::LabelsArgs),
    /// The trained names that fit a span of a take best (`suggest TAKE START END`), to confirm as its label.
    Suggest(crate::cmd_label::SuggestArgs),
    /// Print a ready-to-edit body-map TOML for a BVH file (the mapper's guesses, unplaced points marked).
    BodyMap(crate::cmd_body_map::BodyMapArgs),
    /// Serve a web page to search, watch and download motions, over an HTTP API (read-only, loopback by default).
    Serve(crate::cmd_serve::ServeArgs),
}

impl Command {
    /// Whether the command was asked for JSON (errors are then JSON on stderr).
    pub fn wants_json(&self) -> bool {
        match self {
            Command::Import(a) => a.json,
            Command::List(a) => a.json,
            Command::Show(a) => a.json,
            Command::Train(a) => a.json,
            Command::Search(a) => a.json,
            Command::Segment(a) => a.json,
            Command::Export(a) => a.json,
            Command::Remove(a) => a.json,
            Command::Check(a) => a.json,
            Command::Eval(a) => a.json.is_some(),
            Command::Joints(a) => a.json,
            Command::Words(a) => a.json,
            Command::Motions(a) => a.json,
            Command::Serve(a) => a.json,
            Command::Label(a) => a.json,
            Command::Labels(_) => false,
            Command::Suggest(a) => a.json,
            Command::Synth(_)
            | Command::Demo(_)
            | Command::SensorsSim(_)
            | Command::Synonyms(_)
            | Command::BodyMap(_) => false,
        }
    }
}

/// Parses a number within `range` (a value outside it is a usage error, exit 2).
fn in_range<T>(s: &str, range: std::ops::RangeInclusive<T>, what: &str) -> Result<T, String>
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display + Copy,
{
    let v: T = s
        .trim()
        .parse()
        .map_err(|_| format!("expected {what}, got `{s}`"))?;
    if range.contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "expected {what} between {} and {}, got {s}",
            range.start(),
            range.end()
        ))
    }
}

/// `--frames A..B`: two frame numbers, the first at most the second.
pub fn parse_frame_range(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("expected frames as A..B (e.g. 0..120), got `{s}`"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("expected frames as A..B with whole numbers, got `{s}`"))
    };
    let (a, b) = (num(a)?, num(b)?);
    if a > b {
        return Err(format!("expected A..B with A at most B, got `{s}`"));
    }
    Ok((a, b))
}

/// `--top`: 1 to 100,000 hits.
pub fn parse_top(s: &str) -> Result<usize, String> {
    in_range(s, 1..=100_000, "a number of hits")
}

/// `--amc-fps`: 0.1 to 10,000 Hz.
pub fn parse_fps(s: &str) -> Result<f64, String> {
    in_range(s, 0.1..=10_000.0, "a frame rate in Hz")
}

/// `--kappa`: a cumulative contribution in (0, 1].
pub fn parse_kappa(s: &str) -> Result<f64, String> {
    let v = in_range(s, 0.0..=1.0, "a cumulative contribution")?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("expected a cumulative contribution above 0, got 0".into())
    }
}

/// The `--part` values given, else `default`.
pub fn parts_or(given: &[Part], default: &[Part]) -> Vec<Part> {
    if given.is_empty() { default } else { given }.to_vec()
}

/// `--points`: 2 to 100 resampled points.
pub fn parse_points(s: &str) -> Result<usize, String> {
    in_range(s, 2..=100, "a number of resampled points")
}

/// `--suppress`: an agreement threshold in 0..=1.
pub fn parse_unit(s: &str) -> Result<f64, String> {
    in_range(s, 0.0..=1.0, "a number")
}

/// `--duration-prior`: a strength 0 to 100.
pub fn parse_prior(s: &str) -> Result<f64, String> {
    in_range(s, 0.0..=100.0, "a prior strength")
}

/// `--sigma`: 0 to 100 frames.
pub fn parse_sigma(s: &str) -> Result<f64, String> {
    in_range(s, 0.0..=100.0, "a smoothing sigma in frames")
}

/// `--t-min`: 0 to 10,000 frames.
pub fn parse_t_min(s: &str) -> Result<f64, String> {
    in_range(s, 0.0..=10_000.0, "a merge distance in frames")
}

/// `--f-min`, `--f-max`: 1 to 100,000 frames.
pub fn parse_frames(s: &str) -> Result<f64, String> {
    in_range(s, 1.0..=100_000.0, "a candidate length in frames")
}

/// Which motions a search ranks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceArg {
    /// Labelled basic motions and unlabelled imported takes.
    Manual,
    /// Candidates found by `segment`.
    Auto,
    /// Both.
    All,
}

/// `buyofu remove`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["take", "collection"])))]
pub struct RemoveArgs {
    /// Remove this take (its id, as `list`/`show`/`search --json` give it).
    #[arg(long)]
    pub take: Option<i64>,
    /// Remove every take of this collection, and the collection.
    #[arg(long)]
    pub collection: Option<String>,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Protocol.
    #[arg(long, value_enum)]
    pub dataset: ProtocolArg,
    /// Data folder laid out like ../shared/data/... (the dataset's folder or its parent)
    /// [default: required, except for synthetic, which synthesises its own].
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Parts to evaluate (repeatable): whole, head, right-arm, left-arm, chest, legs [default: all six].
    #[arg(long)]
    pub part: Vec<buyofu::features::Part>,
    /// Query-by-example protocols: DTW on at most this many queries per fold,
    /// evenly strided, 1 to 100000 [default: all].
    #[arg(long, value_parser = parse_top)]
    pub dtw_queries: Option<usize>,
    /// Write the JSON report here (never over a database or a special file) [default: none].
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Replace an existing `--json` file [default: off].
    #[arg(long)]
    pub force: bool,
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
    /// Candidates protocols: also train on candidates covering at least this share of a
    /// labelled unit; above 1 turns it off [default: 0.9].
    #[arg(long, default_value_t = 0.9)]
    pub inside_min_frac: f64,
    /// Candidates protocols: the default method's fused ranking, reported as part `fused`:
    /// `PART:WEIGHT,...[,duration=S]` over the whole body's candidates, or `off`
    /// [default: whole:1,legs:0.5,duration=0.4].
    #[arg(long, default_value = "whole:1,legs:0.5,duration=0.4")]
    pub fusion: String,
    /// Clip protocols: rank labelled motions by eq 11 alone, without the sub-query
    /// ranking against rival names that `search` ships (for comparing with the
    /// method as specified, e.g. the numpy reference) [default: off].
    #[arg(long)]
    pub no_rivals: bool,
}

/// `buyofu import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// Collection to add to [default: default].
    #[arg(long, default_value = "default", value_parser = clap::builder::NonEmptyStringValueParser::new())]
    pub collection: String,
    /// Dataset conventions for names, performers, skeletons and segments [default: none].
    #[arg(long, value_enum)]
    pub dataset: Option<DatasetArg>,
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
    /// Length unit of BVH files: m, dm, cm, mm, inch, cmu (1/0.45 inch) or foot
    /// [default: detected from the rest-pose leg, snapped to a unit within 10 %].
    #[arg(long)]
    pub units: Option<String>,
    /// The files' up axis: +y, -y, +z, -z, +x or -x, turned to +y
    /// [default: detected from the rest pose and the take].
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Import the readable files and list the others (with why) instead of failing [default: off].
    #[arg(long)]
    pub skip_bad: bool,
    /// Leave out files already in the collection and import the new ones (re-importing a
    /// folder after adding files to it) [default: off: such a file fails the import].
    #[arg(long)]
    pub skip_existing: bool,
    /// Name each take's whole-take motion from its file name, e.g. '{_}_{content}_{style}_{_}'
    /// (`{word}` kept, `{_}` dropped, the kept fields joined by spaces; docs/usage.md)
    /// [default: off: a take without labels is one unnamed motion].
    #[arg(long, value_name = "PATTERN", value_parser = buyofu::ingest::file_names::NamePattern::parse)]
    pub names_from_files: Option<buyofu::ingest::file_names::NamePattern>,
    /// Accept a frame count that differs from the header (use the frames present) [default: off].
    #[arg(long)]
    pub lenient: bool,
    /// Frame rate of AMC files, which do not state one, 0.1 to 10000 Hz [default: 120].
    #[arg(long, default_value = "120", value_parser = parse_fps)]
    pub amc_fps: f64,
    /// Import even when labels name takes that are not among the files (they are listed) [default: off: fail].
    #[arg(long)]
    pub allow_unmatched_labels: bool,
    /// Print a JSON summary instead of text [default: off].
    #[arg(long)]
    pub json: bool,
    /// Input format: skeletal (.bvh, .amc) or sensors (.tsv, .sensors 6-DOF sensor files) [default: skeletal].
    #[arg(long, value_enum, default_value = "skeletal")]
    pub format: InputFormatArg,
    /// Sensor-map TOML (`[sensors] their_name = "r_forearm"`) for --format sensors [default: none].
    #[arg(long)]
    pub sensor_map: Option<PathBuf>,
    #[command(flatten)]
    pub sensors: crate::cmd_sensors::SensorSessionArgs,
    /// Files or folders.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

/// `buyofu list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Only this collection (also spelled `--in`) [default: all].
    #[arg(long, visible_alias = "in")]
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

/// Configuration presets for training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// buyofu's measured best: velocity + arc-length features, unit-length x,
    /// smallest d with a(d) >= 0.95, pairs, -log P weights, ZT-norm.
    Default,
    /// The paper as written: raw x, largest d with a(d) <= 0.9, pairs, -log P weights.
    Paper,
}

/// Subspace-size rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RuleArg {
    /// Smallest d with a(d) >= kappa.
    SmallestAbove,
    /// Largest d with a(d) <= kappa (the paper).
    LargestBelow,
}

/// Scalings of x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScalingArg {
    /// Unit-length x (classic CLAFIC).
    Unit,
    /// Raw x (the paper).
    Raw,
}

/// Subspace kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KernelArg {
    /// RBF-kernel CLAFIC through a Nystrom map (the default preset).
    Rbf,
    /// Linear CLAFIC on the features themselves (the paper).
    Linear,
}

/// `buyofu train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Train on the labelled motions of these collections (repeatable) [default: all].
    #[arg(long = "from")]
    pub from: Vec<String>,
    /// Configuration preset [default: default].
    #[arg(long, value_enum, default_value = "default")]
    pub preset: Preset,
    /// Cumulative contribution kappa, in (0, 1] [default: 0.95 for the default preset, 0.9 for paper].
    #[arg(long, value_parser = parse_kappa)]
    pub kappa: Option<f64>,
    /// Resampled points n per motion, 2 to 100 [default: 9].
    #[arg(long, default_value = "9", value_parser = parse_points)]
    pub points: usize,
    /// Subspace-size rule [default: the preset's].
    #[arg(long, value_enum)]
    pub rule: Option<RuleArg>,
    /// Scaling of x [default: the preset's]. `raw` implies `--kernel linear` (the RBF
    /// map scales its input to unit length).
    #[arg(long, value_enum)]
    pub scaling: Option<ScalingArg>,
    /// Subspaces: `rbf` (kernel CLAFIC) or `linear` [default: rbf for the default
    /// preset, linear for paper].
    #[arg(long, value_enum)]
    pub kernel: Option<KernelArg>,
    /// Most landmark rows of the RBF map, 2 or more: above it an even spread of the
    /// training rows stands for the rest (a cost guard: dictionary and candidate
    /// rows cost about `landmarks x dimensions` each) [default: 256].
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..))]
    pub landmarks: Option<u32>,
    /// Parts to train (repeatable): whole, head, right-arm, left-arm, chest, legs [default: all six].
    #[arg(long)]
    pub part: Vec<buyofu::features::Part>,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// Class kinds for a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ClassesArg {
    /// Word pairs (the paper).
    Pairs,
    /// Single words.
    Words,
    /// Direction-aware pairs (start/end side of the arrow); needs a model trained on them.
    Directed,
}

/// `buyofu search`.
#[derive(Debug, Args)]
#[command(after_help = "\
Query words are normalised like training names: case and separators folded, English \
inflections stemmed (kicks = kick), compounds joined or split against the vocabulary \
(bye bye = byebye), user synonyms applied (`buyofu synonyms`), and an unknown word with \
one close known word corrected (wlak = walk); every change is reported. Known words in \
no trained pair count through their single-word subspaces.

Score: eq 11, the -log P-weighted mean of the query classes' ZT-normed subspace \
similarities: roughly how many standard deviations better the query's classes fit the \
motion than the model's other classes do. Higher is better; compare scores within one \
query, not across queries. With --source all over labelled motions and candidates, \
scores are standardised within each source first.")]
pub struct SearchArgs {
    /// The words.
    #[arg(required_unless_present = "like", conflicts_with = "like")]
    pub query: Option<String>,
    /// Query by example instead of words: a stored motion id, or a .bvh/.amc clip
    /// file read in memory (not stored); the example is left out of its hits.
    #[arg(long, value_name = "MOTION_ID|FILE")]
    pub like: Option<String>,
    /// With `--like FILE.amc`: its ASF skeleton [default: a lone .asf beside it].
    #[arg(long, requires = "like")]
    pub skeleton: Option<PathBuf>,
    /// With `--like FILE`: the clip's frames `A..B`, 0-based, inclusive [default: all].
    #[arg(long, requires = "like", value_parser = parse_frame_range)]
    pub frames: Option<(usize, usize)>,
    /// Only motions of these collections (repeatable; also spelled `--collection`) [default: all].
    #[arg(long = "in", visible_alias = "collection")]
    pub collections: Vec<String>,
    /// Body part: whole, head, right-arm, left-arm, chest, legs [default: whole].
    #[arg(long, default_value = "whole")]
    pub part: buyofu::features::Part,
    /// Number of hits, 1 to 100000 (also spelled `--limit`) [default: 10].
    #[arg(long, visible_alias = "limit", default_value = "10", value_parser = parse_top)]
    pub top: usize,
    /// Ranking method [default: clafic].
    #[arg(long, value_enum, default_value = "clafic")]
    pub method: MethodArg,
    /// Which motions: manual (labelled and unnamed imported takes), auto (candidates
    /// of `segment`) or all; with all, scores are standardised within each source
    /// [default: all].
    #[arg(long, value_enum, default_value = "all")]
    pub source: SourceArg,
    /// Print full take paths and performers [default: off].
    #[arg(long)]
    pub verbose: bool,
    /// Class kind [default: the model's (pairs)].
    #[arg(long, value_enum)]
    pub classes: Option<ClassesArg>,
    /// Turn off the -log P weights [default: on].
    #[arg(long)]
    pub no_weighting: bool,
    /// Turn off ZT-norm [default: the model's].
    #[arg(long)]
    pub no_zt_norm: bool,
    /// Suppress auto candidates that overlap a better hit of the same take by more
    /// than this eq 15 agreement, 0 to 1; 1 turns it off [default: 0.5].
    #[arg(long, default_value = "0.5", value_parser = parse_unit)]
    pub suppress: f64,
    /// Baseline variance threshold: a number or a percentile like p50 [default: p50].
    #[arg(long, default_value = "p50")]
    pub threshold: String,
    /// Add each hit's per-pair weight and similarity [default: off].
    #[arg(long)]
    pub explain: bool,
    /// Candidates' log-duration prior strength: a candidate's score loses S x z^2/2 of
    /// its log duration against the query's training units, 0 to 100 [default: 0.4, as
    /// measured by `eval`'s fused rows].
    #[arg(long, value_parser = parse_prior)]
    pub duration_prior: Option<f64>,
    /// Candidates' ranking: `PART:WEIGHT,...` over the whole body's candidates
    /// [default: whole:1,legs:0.5, as measured by `eval`'s fused rows].
    #[arg(long)]
    pub fusion: Option<String>,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}

/// `buyofu segment`.
#[derive(Debug, Args)]
pub struct SegmentArgs {
    /// Segment the takes of these collections (repeatable; also spelled `--collection`) [default: all].
    #[arg(long = "in", visible_alias = "collection")]
    pub collections: Vec<String>,
    /// Parts whose focus joint cuts candidates (repeatable): whole, head, right-arm, left-arm, chest, legs [default: whole].
    #[arg(long)]
    pub part: Vec<buyofu::features::Part>,
    /// Gaussian smoothing sigma, frames at 30 fps, 0 to 100 [default: 2].
    #[arg(long, default_value = "2", value_parser = parse_sigma)]
    pub sigma: f64,
    /// Merge boundaries closer than this, frames at 30 fps, 0 to 10000 [default: 5].
    #[arg(long, default_value = "5", value_parser = parse_t_min)]
    pub t_min: f64,
    /// Shortest candidate, frames at 30 fps, 1 to 100000 [default: 18].
    #[arg(long, default_value = "18", value_parser = parse_frames)]
    pub f_min: f64,
    /// Longest candidate, frames at 30 fps, from --f-min to 100000 [default: 180].
    #[arg(long, default_value = "180", value_parser = parse_frames)]
    pub f_max: f64,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
    /// Print one line per take [default: off: a one-line summary].
    #[arg(long)]
    pub verbose: bool,
}

/// `buyofu export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Basic motion id (a search hit's `motion`).
    pub motion_id: i64,
    /// Output BVH file.
    pub out: PathBuf,
    /// Re-read the source file and keep its skeleton (also for AMC takes)
    /// [default: off: BVH takes keep their skeleton, others get the standard one].
    #[arg(long)]
    pub from_source: bool,
    /// Replace an existing output file; the database and stored takes' files are refused even so [default: off].
    #[arg(long)]
    pub force: bool,
    /// Print JSON [default: off].
    #[arg(long)]
    pub json: bool,
}
