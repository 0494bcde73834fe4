//! Experiments: configuration and its overrides, the epoch runner, metrics,
//! trajectories, checkpoints, models, run folders, evaluation, parallel comparison and sweeps.

mod checkpoint;
mod compare;
mod config;
mod coverage;
mod csv_rows;
mod curriculum;
mod epoch_map;
mod eval;
mod eval_episodes;
pub mod files;
mod folder;
mod learner;
mod metrics;
mod model;
mod onnx;
mod overrides;
mod pins;
mod policy_card;
mod run;
mod runner;
mod sweep;
mod tensorboard;
mod trajectory;

pub use crate::seeding::{
    AGENT_STREAM, ENV_STREAM, MAP_STREAM, ROBOT_AGENT_STREAM_BASE, robot_agent_seed, stream_seed,
};
pub use checkpoint::{load_checkpoint, payload_checksum, save_checkpoint, write_atomic};
pub use compare::{
    COMPARE_TABLE, compare, compare_seeds, compare_summary, compare_table, compare_trials,
    run_name, write_compare_table,
};
pub use config::{
    Algo, ExperimentConfig, Learners, OPTIONAL_KEYS, OPTIONAL_TABLES, TrajectoryConfig,
    ValidConfig, key_doc, key_docs,
};
pub use coverage::CoverageGrid;
pub use curriculum::{CurriculumState, TierRooms};
pub use epoch_map::random_map_of_epoch;
pub use eval::{EvalResult, evaluate};
pub use eval_episodes::{EpisodeRecord, MAX_EVAL_EPISODES, evaluate_episodes, summarize_episodes};
pub use folder::{SavedRun, load_learner, load_run, load_run_model};
pub use learner::Learner;
pub use metrics::{
    EpochMetrics, EpochTiming, RobotEpochMetrics, metrics_csv, robot_collisions_per_epoch,
    robots_csv, run_metrics_csv, run_robots_csv, swarm_metrics_csv, timing_csv,
};
pub use model::{METADATA_KEY, MODEL_FORMAT_VERSION, load_model, load_model_file, model_bytes};
pub use onnx::{ONNX_OPSET, network_onnx_bytes, onnx_bytes};
pub use overrides::Overrides;
pub use pins::{PinnedFile, RunPins, run_map};
pub use policy_card::{
    ActionCard, EntryCard, NetworkCard, ObservationCard, OnnxExport, POLICY_CARD_VERSION,
    PolicyCard, Recipes, RobotCard, SensorsCard, card_path, export_onnx, run_dir_of_model,
    write_onnx_export,
};
pub use run::{
    RunOptions, RunOutput, Summary, WindowMeans, reopen_run, resume, resume_with, start_run, train,
};
pub use runner::{EpochReport, GoalRunState, Observer, RobotsState, Silent, Trainer, TrainerState};
pub use sweep::{
    Axis, BackendOption, LANES_KEY, LANES_REMOVED, MAX_SEEDS, MAX_TRIALS, OptionKind,
    SWEEP_COLUMNS, SWEEP_OPTIONS, SilentSweep, SweepObserver, SweepOptions, SweepReport, SweepSpec,
    TABLE_METRICS, TUNE_METRICS, Trial, TrialRun, TrialStatus, finished_status, mark_trial,
    run_sweep, run_trial, run_trials, spec_keys, sweep_files, sweep_table, trial_events_dir,
    write_sweep_table,
};
pub use tensorboard::{EventWriter, TensorBoard};
pub use trajectory::{
    Trajectory, TrajectoryGoal, TrajectoryKind, TrajectoryPoint, goal_trajectories_csv,
    trajectories_csv,
};
