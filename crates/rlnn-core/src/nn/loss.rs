//! The loss a back-propagation step minimises over the TD errors of a batch.

use crate::Real;

/// How a TD error `e = Q(x, a) - target` is penalised.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TdLoss {
    /// `e^2 / 2`: the squared error the paper's back-propagation minimises (section 3.1).
    #[default]
    Squared,
    /// Huber's loss (as in Mnih et al. 2015's error clipping): `e^2 / 2` within `delta` of the
    /// target, linear beyond, so one large error (a collision's -1) moves the weights no more
    /// than an error of `delta` would.
    Huber {
        /// Where the loss turns linear, > 0.
        delta: Real,
    },
}

impl TdLoss {
    /// The loss of one error and its derivative with respect to `Q`.
    #[inline(always)]
    pub fn value_and_slope(self, e: Real) -> (Real, Real) {
        match self {
            TdLoss::Squared => (0.5 * e * e, e),
            TdLoss::Huber { delta } => {
                if e.abs() <= delta {
                    (0.5 * e * e, e)
                } else {
                    (delta * (e.abs() - 0.5 * delta), delta.copysign(e))
                }
            }
        }
    }
}
