//! The options of a sweep's backends, defined once: `rlnn sweep` builds its flags from this
//! table and forwards every given one to the Ray backend's `python -m rlnn sweep`, whose
//! argparse is built from the same table (exported by the bindings).

/// How an option takes its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionKind {
    /// Any text (an address, a metric's name).
    Text,
    /// One of these words.
    Choice(&'static [&'static str]),
    /// A whole number, at least 1.
    Count,
}

/// One option of a sweep's backends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BackendOption {
    /// The flag without its dashes (`report-every`); the Python keyword has `_` for `-`.
    pub flag: &'static str,
    /// What it does, for `--help`.
    pub help: &'static str,
    /// The value it takes.
    pub kind: OptionKind,
    /// The name of its value in usage lines.
    pub value_name: &'static str,
    /// Only the Ray backend uses it (the local backend refuses it).
    pub ray_only: bool,
    /// It means nothing without this other option (by flag).
    pub requires: Option<&'static str>,
}

impl BackendOption {
    /// The option's name as a Python keyword argument of `rlnn.sweep` (`report_every`).
    pub fn keyword(&self) -> String {
        self.flag.replace('-', "_")
    }
}

/// Every backend option, in the order `rlnn sweep` forwards them.
pub const SWEEP_OPTIONS: &[BackendOption] = &[
    BackendOption {
        flag: "address",
        help: "Ray cluster address (e.g. ray://head:10001 or head:6379) [default: a Ray instance on this machine]. Ray backend only.",
        kind: OptionKind::Text,
        value_name: "ADDRESS",
        ray_only: true,
        requires: None,
    },
    BackendOption {
        flag: "scheduler",
        help: "Ray Tune scheduler that stops bad trials early (asha: asynchronous successive halving). Ray backend only.",
        kind: OptionKind::Choice(&["asha"]),
        value_name: "SCHEDULER",
        ray_only: true,
        requires: None,
    },
    BackendOption {
        flag: "metric",
        help: "What the scheduler optimises: a metrics.csv column [default: reward]. Ray backend only.",
        kind: OptionKind::Text,
        value_name: "METRIC",
        ray_only: true,
        requires: Some("scheduler"),
    },
    BackendOption {
        flag: "mode",
        help: "Whether the scheduler maximises or minimises the metric [default: max]. Ray backend only.",
        kind: OptionKind::Choice(&["max", "min"]),
        value_name: "MODE",
        ray_only: true,
        requires: Some("scheduler"),
    },
    BackendOption {
        flag: "storage",
        help: "Where Ray Tune keeps each trial's checkpoints, which carry its folder back to --out: a path every node can write, or a pyarrow URI (s3://bucket/path, gs://...), so a cluster needs no shared disk [default: OUT/_tune]. Ray backend only.",
        kind: OptionKind::Text,
        value_name: "URI",
        ray_only: true,
        requires: None,
    },
    BackendOption {
        flag: "report-every",
        help: "Report to Ray Tune every K epochs [default: 1 with a scheduler, else about 50 per trial]. Ray backend only.",
        kind: OptionKind::Count,
        value_name: "K",
        ray_only: true,
        requires: None,
    },
    BackendOption {
        flag: "workers",
        help: "Trials run at once [default: one per core].",
        kind: OptionKind::Count,
        value_name: "N",
        ray_only: false,
        requires: None,
    },
    BackendOption {
        flag: "tensorboard",
        help: "Write each trial's epochs to TensorBoard event files in DIR/<trial name>/, so TensorBoard shows the trials side by side.",
        kind: OptionKind::Text,
        value_name: "DIR",
        ray_only: false,
        requires: None,
    },
    BackendOption {
        flag: "max-trials",
        help: "Run at most N of the unfinished trials, then stop (a rerun continues).",
        kind: OptionKind::Count,
        value_name: "N",
        ray_only: false,
        requires: None,
    },
];
