//! How a swept parameter takes its values: a grid axis or a distribution to draw from.

use rand::Rng;
use rand_pcg::Pcg64;
use serde_json::Value;

/// How a swept parameter takes its values.
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// One axis of the grid: every value, in order.
    Grid(Vec<Value>),
    /// Drawn uniformly from `[low, high)`; rounded to the nearest integer for integer keys.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
        /// The key takes integers.
        integer: bool,
    },
    /// Drawn so that its logarithm is uniform in `[ln low, ln high)`; rounded for integer keys.
    LogUniform {
        /// Lower bound, > 0.
        low: f64,
        /// Upper bound.
        high: f64,
        /// The key takes integers.
        integer: bool,
    },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

impl Axis {
    pub(super) fn is_distribution(&self) -> bool {
        !matches!(self, Axis::Grid(_))
    }

    /// The name of the distribution in specs (`"list"` for a grid axis).
    pub fn kind(&self) -> &'static str {
        match self {
            Axis::Grid(_) => "list",
            Axis::Uniform { .. } => "uniform",
            Axis::LogUniform { .. } => "log_uniform",
            Axis::Choice(_) => "choice",
        }
    }

    pub(super) fn draw(&self, rng: &mut Pcg64) -> Value {
        let number = |x: f64, integer: bool| {
            if integer {
                Value::from(x.round() as i64)
            } else {
                Value::from(x)
            }
        };
        match self {
            Axis::Grid(values) => values[0].clone(),
            Axis::Uniform { low, high, integer } => {
                number(low + (high - low) * rng.random::<f64>(), *integer)
            }
            Axis::LogUniform { low, high, integer } => {
                let (a, b) = (low.ln(), high.ln());
                number((a + (b - a) * rng.random::<f64>()).exp(), *integer)
            }
            Axis::Choice(values) => values[rng.random_range(0..values.len())].clone(),
        }
    }
}

pub(super) const DISTRIBUTIONS: &[&str] = &["uniform", "log_uniform", "choice"];

pub(super) fn is_distribution(table: &serde_json::Map<String, Value>) -> bool {
    table.keys().all(|k| DISTRIBUTIONS.contains(&k.as_str()))
}
