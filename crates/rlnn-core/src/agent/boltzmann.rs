//! Action selection: greedy (eq. 2) and Boltzmann exploration (eq. 3) with a temperature that
//! is "slowly decreased during learning" (section 3.2).

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{KeyDocs, Real, Result, refuse_if};

/// Temperatures at or below this select greedily (eq. 2, ties to the lowest index).
///
/// At `T <= 1e-6` eq. 3 already puts all mass on the best action unless another is within about
/// `1e-5` of it, closer than Q-values of order 1 are resolved by f32 training anyway; treating
/// such temperatures as exactly greedy also makes `T = 0` and negative `T` well defined.
pub const GREEDY_TEMPERATURE: Real = 1e-6;

/// Per-epoch multiplicative decay of the Boltzmann temperature to a floor (section 3.2):
/// `T(epoch) = max(floor, initial * decay^epoch)`.
///
/// Defaults, tuned on the paper map: Q-values differ by a few hundredths between actions (eq. 5's
/// rewards), so `T = 0.2` explores almost uniformly at first; `0.97` per epoch brings it below
/// 0.01 by epoch 100 and to the floor `0.001` (greedy in effect) by epoch 180 of 500. A cooler
/// start (0.05) let some seeds lock into driving straight into the first obstacle for tens of
/// epochs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct TemperatureSchedule {
    /// Temperature of the first epoch.
    ///
    /// Epoch 0 of the formula; greater than 0.
    pub initial: Real,
    /// Factor applied per epoch, in (0, 1].
    pub decay: Real,
    /// Lowest temperature; 0 ends greedy.
    ///
    /// In [0, initial]; greedy is eq. 2.
    pub floor: Real,
}

impl Default for TemperatureSchedule {
    fn default() -> Self {
        TemperatureSchedule {
            initial: 0.2,
            decay: 0.97,
            floor: 0.001,
        }
    }
}

impl TemperatureSchedule {
    /// Checks the values; errors name `<prefix>.<field>` (e.g. `exploration.decay`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let key = |field: &str| format!("{prefix}.{field}");
        refuse_if(
            !(self.initial.is_finite() && self.initial > 0.0),
            key("initial"),
            || format!("must be finite and > 0, got {}", self.initial),
        )?;
        refuse_if(
            !(self.decay > 0.0 && self.decay <= 1.0),
            key("decay"),
            || format!("must be in (0, 1], got {}", self.decay),
        )?;
        refuse_if(
            !(self.floor >= 0.0 && self.floor <= self.initial),
            key("floor"),
            || {
                format!(
                    "must be in [0, initial = {}], got {}",
                    self.initial, self.floor
                )
            },
        )?;
        Ok(())
    }

    /// The temperature of 0-based epoch `epoch_index`.
    pub fn at_epoch(&self, epoch_index: usize) -> Real {
        let exponent = epoch_index.min(i32::MAX as usize) as i32;
        (self.initial * self.decay.powi(exponent)).max(self.floor)
    }
}

/// The greedy action `argmax_b q[b]` (eq. 2); ties go to the lowest index, NaNs are never chosen
/// over a number. Returns 0 for an empty or all-NaN `q`.
pub fn greedy(q: &[Real]) -> usize {
    let mut best = 0;
    let mut best_value = Real::NEG_INFINITY;
    for (i, &v) in q.iter().enumerate() {
        if v > best_value {
            best = i;
            best_value = v;
        }
    }
    best
}

/// Boltzmann probabilities `P(a) = e^(q_a/T) / sum_b e^(q_b/T)` (eq. 3) into `out`.
///
/// Numerically stable: the maximum is subtracted before exponentiating, so huge Q-values do not
/// overflow. `T <= GREEDY_TEMPERATURE` (including 0, negative and NaN `T`), or Q-values that are
/// not all finite, give the greedy one-hot distribution. Never NaN.
///
/// # Panics
/// If `out.len() != q.len()`.
pub fn boltzmann_probabilities(q: &[Real], temperature: Real, out: &mut [Real]) {
    assert_eq!(
        out.len(),
        q.len(),
        "boltzmann_probabilities: {} slots for {} Q-values",
        out.len(),
        q.len()
    );
    if q.is_empty() {
        return;
    }
    let sum = if temperature > GREEDY_TEMPERATURE {
        exponentiate(q, temperature, out)
    } else {
        Real::NAN
    };
    if sum.is_finite() && sum > 0.0 {
        out.iter_mut().for_each(|p| *p /= sum);
    } else {
        out.fill(0.0);
        out[greedy(q)] = 1.0;
    }
}

/// Writes `e^((q_a - max q)/T)` into `out` and returns their sum (>= 1 for finite `q`).
fn exponentiate(q: &[Real], temperature: Real, out: &mut [Real]) -> Real {
    let max = q.iter().copied().fold(Real::NEG_INFINITY, Real::max);
    let mut sum = 0.0;
    for (p, &v) in out.iter_mut().zip(q) {
        *p = ((v - max) / temperature).exp();
        sum += *p;
    }
    sum
}

/// An action drawn from eq. 3's distribution at `temperature`, without allocating.
///
/// Always consumes exactly one `Real` draw from `rng`, greedy or not, so the random stream does
/// not depend on the temperature. Falls back to [`greedy`] where
/// [`boltzmann_probabilities`] does.
///
/// # Panics
/// If `q` is empty.
pub fn sample_boltzmann<R: Rng + ?Sized>(q: &[Real], temperature: Real, rng: &mut R) -> usize {
    assert!(!q.is_empty(), "sample_boltzmann: no actions");
    let u: Real = rng.random();
    if temperature.is_nan() || temperature <= GREEDY_TEMPERATURE {
        return greedy(q);
    }
    let max = q.iter().copied().fold(Real::NEG_INFINITY, Real::max);
    let weight = |v: Real| ((v - max) / temperature).exp();
    let sum: Real = q.iter().map(|&v| weight(v)).sum();
    if !(sum.is_finite() && sum > 0.0) {
        return greedy(q);
    }
    let threshold = u * sum;
    let mut cumulative = 0.0;
    let mut last_positive = 0;
    for (i, &v) in q.iter().enumerate() {
        let w = weight(v);
        if w > 0.0 {
            last_positive = i;
        }
        cumulative += w;
        if threshold < cumulative {
            return i;
        }
    }
    // Rounding left `threshold` at or past the last partial sum: the last action with mass.
    last_positive
}
