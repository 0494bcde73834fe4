//! Every integration test of this crate in one binary: one link of the crate and its
//! dependencies instead of one per file (a fresh build of the workspace's tests took 370 s
//! with a binary per file, 244 s so).
//! Each file stays a module of its own; run one with `cargo test --test it -- NAME::`.

mod common;

mod cli;
mod compare;
mod fuzz_args;
mod grid_yaml;
mod kill_resume;
mod learner_keys;
mod multi_goal;
mod nav_suite;
mod output_folder;
mod outputs;
mod render;
mod run_pins;
mod size_caps;
mod sweep;
