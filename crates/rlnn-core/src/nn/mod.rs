//! The back-propagation network that stores Q (section 3.1) and the optimisers that train it.

mod lanes;
mod loss;
mod mlp;
mod optim;

pub use lanes::{
    LaneBatch, LaneParams, LaneUpdate, LaneWork, Lanes, WIDTH as LANE_WIDTH, lane_sgd_update,
    packed_products_fuse,
};
pub use loss::TdLoss;
pub use mlp::{
    Mlp, MlpBatch, MlpGradients, MlpRowMajor, MlpShape, MlpWorkspace, allow_wide_vectors,
    cpu_has_wide_vectors, sigmoid,
};
pub use optim::{Optimizer, OptimizerConfig, OptimizerKind, none_as_zero, zero_as_none};
