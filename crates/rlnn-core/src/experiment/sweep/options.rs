//! The options every sweep backend takes, defined once: `rlnn sweep` builds its flags from this
//! table, and `python -m rlnn sweep` its argparse (exported by the bindings). Ray's own options
//! are the Python side's (`rlnn/_ray.py`): the core only knows that a spec may run there.

/// How an option takes its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionKind {
    /// Any text (a folder).
    Text,
    /// A whole number, at least 1.
    Count,
}

/// One option of the sweep backends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BackendOption {
    /// The flag without its dashes (`max-trials`); the Python keyword has `_` for `-`.
    pub flag: &'static str,
    /// What it does, for `--help`.
    pub help: &'static str,
    /// The value it takes.
    pub kind: OptionKind,
    /// The name of its value in usage lines.
    pub value_name: &'static str,
}

impl BackendOption {
    /// The option's name as a Python keyword argument of `rlnn.sweep` (`max_trials`).
    pub fn keyword(&self) -> String {
        self.flag.replace('-', "_")
    }
}

/// Every option of the sweep backends, in the order `--help` lists them.
pub const SWEEP_OPTIONS: &[BackendOption] = &[
    BackendOption {
        flag: "workers",
        help: "Trials run at once [default: one per core].",
        kind: OptionKind::Count,
        value_name: "N",
    },
    BackendOption {
        flag: "tensorboard",
        help: "Write each trial's epochs to TensorBoard event files in DIR/<trial name>/, so TensorBoard shows the trials side by side.",
        kind: OptionKind::Text,
        value_name: "DIR",
    },
    BackendOption {
        flag: "max-trials",
        help: "Run at most N of the unfinished trials, then stop (a rerun continues).",
        kind: OptionKind::Count,
        value_name: "N",
    },
];
