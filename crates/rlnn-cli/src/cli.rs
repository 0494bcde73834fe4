//! The command line, as clap derive types. Nothing here does work.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::PathBuf;

use clap::{Arg, ArgMatches, Args, FromArgMatches, Parser, Subcommand};
use rlnn_core::experiment::{Algo, Learners, OptionKind, SWEEP_OPTIONS};
use rlnn_core::world::{MapGenerator, Pose2};

/// Reinforcement-learning neural network for mobile-robot obstacle avoidance.
#[derive(Debug, Parser)]
#[command(name = "rlnn", version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the built-in maps, or with --suite nav the navigation suite's rooms.
    Maps {
        /// List this suite's rooms (name, kind, tier, split, score) instead.
        #[arg(long, value_enum, value_name = "SUITE")]
        suite: Option<MapSuite>,
    },
    /// Check or generate map files.
    #[command(subcommand)]
    Map(MapCommand),
    /// Measure speed.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Train a learner (or resume a run with --resume DIR).
    Train(TrainArgs),
    /// Evaluate a trained model greedily.
    Eval(EvalArgs),
    /// Export a trained Q-network for other runtimes (ONNX).
    Export(ExportArgs),
    /// Write a GIF or MP4 of a trained model driving greedily, or of a recorded trajectory.
    Render(RenderArgs),
    /// Train both learners on the same map and seeds, in parallel.
    Compare(CompareArgs),
    /// Print the default config as TOML, every key commented.
    Config,
    /// Run a sweep: every trial of a spec (parameters, seeds, maps, algorithms), resumable.
    Sweep(SweepArgs),
}

/// A suite of maps `rlnn maps --suite` lists.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MapSuite {
    /// The navigation suite, rooms `nav-000` to `nav-059` (docs/maps.md).
    Nav,
}

#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// Validate a map and print a summary.
    Check {
        /// A built-in map name, a suite room (`nav-003`), a path to a .toml map, or a ROS
        /// map_server .yaml beside its image.
        map: String,
    },
    /// Write a randomly generated map.
    Gen {
        /// Seed of the generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Number of obstacles.
        #[arg(long, default_value_t = MapGenerator::default().obstacles)]
        obstacles: usize,
        /// Arena width in metres.
        #[arg(long, default_value_t = MapGenerator::default().width)]
        width: f32,
        /// Arena height in metres.
        #[arg(long, default_value_t = MapGenerator::default().height)]
        height: f32,
        /// Smallest gap between obstacles in metres.
        #[arg(long, default_value_t = MapGenerator::default().min_gap)]
        min_gap: f32,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Step the env with random actions and report steps per second.
    Env {
        /// An experiment config (TOML) whose `[env]` settings and map are stepped (e.g. one ray
        /// per sensor: `[env.sensors] beam_rays = 1`); without one, the defaults of `rlnn config`.
        #[arg(long)]
        config: Option<PathBuf>,
        /// A built-in map name, a path to a .toml map or a map_server .yaml [default: the
        /// config's map, `paper` without a config].
        #[arg(long)]
        map: Option<String>,
        /// The robot's start pose `x,y[,theta]` (metres, radians) in place of the map's [default:
        /// the map's; a .yaml's most open cell].
        #[arg(long, value_name = "X,Y,THETA", value_parser = start_pose, allow_hyphen_values = true)]
        start: Option<Pose2>,
        /// Steps to time (env steps in all, over every world).
        #[arg(long, default_value_t = 2_000_000)]
        steps: u64,
        /// Worlds stepped together as one `VecEnv` (1: a single `Env`, stepped in a loop).
        #[arg(long, default_value_t = 1)]
        worlds: usize,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Settings shared by train and compare.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Config file (TOML); missing keys take the defaults of `rlnn config`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A built-in map name, a path to a .toml map, or a ROS map_server .yaml beside its image
    /// (overrides the config's).
    #[arg(long)]
    pub map: Option<String>,
    /// The robot's start pose `x,y[,theta]` (metres, radians) in place of the map's (overrides
    /// the config's `start`) [default: the map's; a .yaml's most open cell].
    #[arg(long, value_name = "X,Y,THETA", value_parser = start_pose, allow_hyphen_values = true)]
    pub start: Option<Pose2>,
    /// Epochs (overrides the config's; paper: 500).
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Steps per epoch (overrides the config's; paper: 1000).
    #[arg(long)]
    pub steps_per_epoch: Option<usize>,
    /// Checkpoint every K epochs (overrides the config's).
    #[arg(long)]
    pub checkpoint_every: Option<usize>,
    /// Robots in one world, each at its own `[[starts]]` pose of the map (overrides env.robots;
    /// e.g. `--map swarm`, which has 8), or any number under a goal task with task.start.sample.
    #[arg(long)]
    pub robots: Option<usize>,
    /// With several robots: one learner fed by all (shared) or one per robot (overrides the
    /// config's learners).
    #[arg(long, value_enum)]
    pub learners: Option<Learners>,
    /// Replace an earlier run in the output folder.
    #[arg(long)]
    pub overwrite: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Learner (overrides the config's).
    #[arg(long, value_enum)]
    pub algo: Option<Algo>,
    /// Seed (overrides the config's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run folder [default: runs/<map>__<algo>__<seed>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write each epoch's collisions, reward, coverage, TD loss and temperature as
    /// TensorBoard scalars (tags rlnn/...) to an event file in DIR. The run folder keeps DIR:
    /// a --resume writes there too, unless given another.
    #[arg(long, value_name = "DIR")]
    pub tensorboard: Option<PathBuf>,
    /// Continue the run in DIR from its last checkpoint. A resume keeps the run's config, its
    /// map (the files it trained on, from any working folder; refused if they changed since)
    /// and its --tensorboard folder (give --tensorboard to change it); it takes no settings.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "map", "epochs", "steps_per_epoch", "checkpoint_every", "robots", "learners", "algo", "seed", "out", "start"])]
    pub resume: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A run folder or a model file (model.safetensors).
    #[arg(long, value_name = "RUN")]
    pub model: PathBuf,
    /// Write the Q-network as ONNX (opset 13): input `obs` [batch, inputs] float32 (inputs:
    /// the observation's length), output `q` [batch, actions]; and, for a run, its policy
    /// card as FILE.json (inputs, actions, sensors).
    #[arg(long, value_name = "FILE")]
    pub onnx: PathBuf,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A run folder (config.toml and model.safetensors).
    #[arg(long, value_name = "DIR")]
    pub model: PathBuf,
    /// Map to evaluate on [default: the run's].
    #[arg(long)]
    pub map: Option<String>,
    /// The robot's start pose `x,y[,theta]` (metres, radians) [default: the run's start on its
    /// own map, else the map's].
    #[arg(long, value_name = "X,Y,THETA", value_parser = start_pose, allow_hyphen_values = true)]
    pub start: Option<Pose2>,
    /// Steps.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Under a goal task, run this many whole episodes instead of a number of steps, the env
    /// reset with seed `--seed + k` for episode k (its start, goal and noise), and report
    /// success, SPL, collisions, timeouts and steps to the goal.
    #[arg(long, conflicts_with = "steps", value_name = "N")]
    pub episodes: Option<usize>,
    /// Seed of the env (sensor noise); with `--episodes`, the first episode's.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print JSON (with `--episodes`: the summary and each episode).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A run folder (config.toml and model.safetensors; trajectories.csv with --trajectory).
    #[arg(long, value_name = "DIR")]
    pub model: PathBuf,
    /// Output file: .gif, or .mp4 (through an ffmpeg on PATH).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Draw the run's recorded trajectory (trajectories.csv) instead of driving the model.
    #[arg(long)]
    pub trajectory: bool,
    /// The epoch whose trajectory to draw [default: the last recorded].
    #[arg(long, requires = "trajectory")]
    pub epoch: Option<usize>,
    /// Map to drive on [default: the run's].
    #[arg(long)]
    pub map: Option<String>,
    /// The robot's start pose `x,y[,theta]` (metres, radians) [default: the run's start on its
    /// own map, else the map's].
    #[arg(long, value_name = "X,Y,THETA", value_parser = start_pose, allow_hyphen_values = true)]
    pub start: Option<Pose2>,
    /// Steps driven (or at most replayed).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub steps: u64,
    /// Seed of the env (sensor noise, moving obstacles).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A frame every this many steps.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// Frame width in pixels (the height follows the arena).
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    /// Frames per second.
    #[arg(long, default_value_t = 15.0)]
    pub fps: f64,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Number of seeds (0..K).
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Output folder.
    #[arg(long, default_value = "runs/compare")]
    pub out: PathBuf,
    /// Removed (every run trains alone); still accepted, with a note.
    #[arg(long, value_name = "N", hide = true)]
    pub lanes: Option<u64>,
}

/// Where a sweep's trials run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// This machine, one trial per thread (rayon); no Python needed.
    Local,
    /// Ray Tune, on this machine or a cluster: hands the sweep, every argument as given, to
    /// `python -m rlnn sweep`, which takes Ray's own options (`python -m rlnn sweep --help`).
    Ray,
}

/// The arguments after `sweep` of an `rlnn sweep ... --backend ray ...` command line, which
/// go to Python as they are (Ray's options are Python's, unknown to clap); `None` for any other
/// command line.
pub fn ray_sweep(argv: &[OsString]) -> Option<&[OsString]> {
    let rest = argv.get(2..).filter(|_| argv[1] == "sweep")?;
    let mut words = rest.iter().take_while(|w| *w != "--");
    while let Some(word) = words.next() {
        if word == "--backend=ray" || (word == "--backend" && words.next()? == "ray") {
            return Some(rest);
        }
    }
    None
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep spec (TOML): base config, swept params, seeds, maps, algos, samples.
    pub spec: PathBuf,
    /// Sweep folder: one run folder per trial, and sweep.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Where trials run.
    #[arg(long, value_enum, default_value_t = Backend::Local)]
    pub backend: Backend,
    /// The backends' options (--workers, --tensorboard, --max-trials), built from the core's
    /// table of them, which `python -m rlnn sweep` takes too.
    #[command(flatten)]
    pub options: BackendArgs,
    /// Removed (every trial trains alone); still accepted, with a note.
    #[arg(long, value_name = "N", hide = true)]
    pub lanes: Option<u64>,
    /// Print the trials and run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The options of `SWEEP_OPTIONS` that were given, by flag (`report-every`), as typed: clap
/// checks each value's kind, the command its range.
#[derive(Debug, Default)]
pub struct BackendArgs {
    pub given: BTreeMap<&'static str, String>,
}

impl BackendArgs {
    /// A count option's value (clap has checked it is a whole number).
    pub fn count(&self, flag: &str) -> Option<usize> {
        self.given
            .get(flag)
            .map(|v| v.parse().expect("clap checked the number"))
    }
}

/// `x,y` or `x,y,theta` as a pose (theta 0 when left out); the map checks where it lies.
fn start_pose(text: &str) -> Result<Pose2, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let values: Option<Vec<f32>> = parts.iter().map(|p| p.parse().ok()).collect();
    match values.as_deref() {
        Some(&[x, y]) => Ok(Pose2::new(x, y, 0.0)),
        Some(&[x, y, theta]) => Ok(Pose2::new(x, y, theta)),
        _ => Err(format!(
            "must be `x,y` or `x,y,theta` in metres and radians, got `{text}`"
        )),
    }
}

fn whole_number(text: &str) -> Result<String, String> {
    text.parse::<usize>()
        .map(|_| text.to_string())
        .map_err(|_| format!("must be a whole number, got `{text}`"))
}

impl Args for BackendArgs {
    fn augment_args(command: clap::Command) -> clap::Command {
        SWEEP_OPTIONS.iter().fold(command, |command, option| {
            let arg = Arg::new(option.flag)
                .long(option.flag)
                .help(option.help)
                .value_name(option.value_name);
            let arg = match option.kind {
                OptionKind::Text => arg,
                OptionKind::Count => arg.value_parser(whole_number),
            };
            command.arg(arg)
        })
    }

    fn augment_args_for_update(command: clap::Command) -> clap::Command {
        Self::augment_args(command)
    }
}

impl FromArgMatches for BackendArgs {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        let given = SWEEP_OPTIONS
            .iter()
            .filter_map(|o| {
                let value = matches.get_one::<String>(o.flag)?;
                Some((o.flag, value.clone()))
            })
            .collect();
        Ok(BackendArgs { given })
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}
