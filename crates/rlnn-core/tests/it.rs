//! Every integration test of this crate in one binary: one link of the crate and its
//! dependencies instead of one per file (a fresh build of the workspace's tests took 370 s
//! with a binary per file, 244 s so).
//! Each file stays a module of its own; run one with `cargo test --test it -- NAME::`.
//! (`vector_width` keeps a binary of its own: the switch it flips is process-wide.)

mod common;

mod actions;
mod agent_determinism;
mod agent_learning;
mod boltzmann;
mod checkpoint_compat;
mod compare;
mod config_keys;
mod curriculum;
mod divergence;
mod env_steps;
mod epoch_maps;
mod eval_episodes;
mod examples;
mod experiment;
mod fuzz_inputs;
mod fuzz_regressions;
mod goal_task;
mod golden_runs;
mod grid_maps;
mod kinematics;
mod last_action;
mod lidar;
mod maps;
mod mlp_gradients;
mod movers;
mod nav_grid;
mod nav_suite;
mod observation;
mod policy_card;
mod properties;
mod q_update;
mod rendering;
mod rendering_goals;
mod replay;
mod rewards;
mod robust_rlnn;
mod sensing;
mod size_caps;
mod swarm;
mod swarm_goals;
mod swarm_training;
mod sweep;
mod tabular;
