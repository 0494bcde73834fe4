//! The back-propagation network that stores Q (section 3.1) and the optimisers that train it.

mod loss;
mod mlp;
mod optim;

pub use loss::TdLoss;
pub use mlp::{
    Mlp, MlpBatch, MlpGradients, MlpRowMajor, MlpShape, MlpWorkspace, allow_wide_vectors,
    cpu_has_wide_vectors, sigmoid,
};
pub use optim::{Optimizer, OptimizerConfig, OptimizerKind, none_as_zero, zero_as_none};
