//! No code: this crate exists for its Cargo.toml, which turns on the union of the features that
//! the workspace's builds ask of shared dependencies, so that they all share one build of each.
