//! Experiments: configuration and its overrides, seeding, the epoch runner, metrics,
//! trajectories, checkpoints, models, run folders, evaluation, parallel comparison and sweeps.

mod checkpoint;
mod compare;
mod config;
mod coverage;
mod csv_rows;
mod eval;
mod folder;
mod lanes;
mod learner;
mod metrics;
mod model;
mod onnx;
mod overrides;
mod run;
mod runner;
mod seeding;
mod sweep;
mod tensorboard;
mod trajectory;

pub use checkpoint::{load_checkpoint, payload_checksum, save_checkpoint, write_atomic};
pub use compare::{
    COMPARE_TABLE, compare, compare_summary, compare_table, compare_trials, run_name,
    write_compare_table,
};
pub use config::{
    Algo, ExperimentConfig, Learners, OPTIONAL_KEYS, TrajectoryConfig, ValidConfig, key_doc,
    key_docs,
};
pub use coverage::CoverageGrid;
pub use eval::{EvalResult, evaluate};
pub use folder::{SavedRun, load_learner, load_run, load_run_model};
pub use lanes::{check_lanes, fits_lanes, lane_key};
pub use learner::Learner;
pub use metrics::{
    EpochMetrics, EpochTiming, RobotEpochMetrics, metrics_csv, robot_collisions_per_epoch,
    robots_csv, swarm_metrics_csv, timing_csv,
};
pub use model::{METADATA_KEY, MODEL_FORMAT_VERSION, load_model, load_model_file, model_bytes};
pub use onnx::{ONNX_OPSET, network_onnx_bytes, onnx_bytes};
pub use overrides::Overrides;
pub use run::{
    LaneRun, RunOptions, RunOutput, Summary, WindowMeans, drive_lanes, files, reopen_run, resume,
    start_run, train,
};
pub use runner::{EpochReport, LaneSlot, Observer, RobotsState, Silent, Trainer, TrainerState};
pub use seeding::{
    AGENT_STREAM, ENV_STREAM, MAP_STREAM, ROBOT_AGENT_STREAM_BASE, random_map_of_epoch,
    robot_agent_seed, stream_seed,
};
pub use sweep::{
    Axis, BackendOption, MAX_TRIALS, OptionKind, SWEEP_OPTIONS, SilentSweep, SweepObserver,
    SweepOptions, SweepReport, SweepSpec, TABLE_METRICS, Trial, TrialRun, TrialStatus,
    finished_status, lane_groups, mark_trial, run_sweep, run_trial, run_trials, spec_keys,
    sweep_files, sweep_table, trial_events_dir, write_sweep_table,
};
pub use tensorboard::{EventWriter, TensorBoard};
pub use trajectory::{Trajectory, TrajectoryKind, TrajectoryPoint, trajectories_csv};
