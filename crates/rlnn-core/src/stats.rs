//! Interval statistics over seeds for `rlnn compare`'s report (Agarwal et al. 2021, "Deep RL at
//! the edge of the statistical precipice"): the interquartile mean, percentile-bootstrap
//! confidence intervals, and the probability of improvement.
//!
//! The Python side (`rlnn.stats`) computes the same quantities with `scipy.stats.bootstrap`;
//! the CLI has no Python, so this module does it natively with the same definitions (scipy's
//! `trim_mean(x, 0.25)`, percentiles with linear interpolation, ties counted half); a test
//! checks it against `rlnn.stats`'s values: the estimates exactly, the intervals within
//! resampling noise.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 10_000;
/// Confidence level of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// A point estimate and its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// The statistic of the sample itself.
    pub estimate: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
}

impl std::fmt::Display for Interval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.3} [{:.3}, {:.3}]",
            self.estimate, self.low, self.high
        )
    }
}

/// The mean (NaN for no values).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The interquartile mean: the mean after cutting `floor(n / 4)` values from each end of the
/// sorted sample, as `scipy.stats.trim_mean(x, 0.25)` does.
pub fn iqm(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    mean(&sorted[cut..sorted.len() - cut])
}

/// `P(X > Y) + P(X = Y) / 2` over every pair of a value of `x` and one of `y` (the Mann-Whitney
/// U statistic over `n m`).
pub fn improvement(x: &[f64], y: &[f64]) -> f64 {
    let wins: f64 = x
        .iter()
        .flat_map(|a| y.iter().map(move |b| (a, b)))
        .map(|(a, b)| match a.total_cmp(b) {
            std::cmp::Ordering::Greater => 1.0,
            std::cmp::Ordering::Equal => 0.5,
            std::cmp::Ordering::Less => 0.0,
        })
        .sum();
    wins / (x.len() * y.len()) as f64
}

/// The `q`-quantile of sorted `values`, linearly interpolated (numpy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let (below, above) = (position.floor() as usize, position.ceil() as usize);
    sorted[below] + (sorted[above] - sorted[below]) * (position - below as f64)
}

/// The interval of `statistic` over `resamples` draws: its central `CONFIDENCE` share.
fn percentile_interval(estimate: f64, mut draws: Vec<f64>) -> Interval {
    draws.sort_by(f64::total_cmp);
    let tail = (1.0 - CONFIDENCE) / 2.0;
    Interval {
        estimate,
        low: quantile(&draws, tail),
        high: quantile(&draws, 1.0 - tail),
    }
}

fn resample(values: &[f64], rng: &mut Pcg64, out: &mut Vec<f64>) {
    out.clear();
    out.extend((0..values.len()).map(|_| values[rng.random_range(0..values.len())]));
}

/// `statistic` of `values` with its percentile-bootstrap interval (`seed` fixes the draws).
/// `None` for fewer than two values.
pub fn bootstrap(values: &[f64], statistic: fn(&[f64]) -> f64, seed: u64) -> Option<Interval> {
    if values.len() < 2 {
        return None;
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut sample = Vec::with_capacity(values.len());
    let draws = (0..RESAMPLES)
        .map(|_| {
            resample(values, &mut rng, &mut sample);
            statistic(&sample)
        })
        .collect();
    Some(percentile_interval(statistic(values), draws))
}

/// The probability that a value of `x` beats one of `y` ([`improvement`]), with a bootstrap
/// interval that resamples `x` and `y` apart. `None` unless both have two values or more.
pub fn probability_of_improvement(x: &[f64], y: &[f64], seed: u64) -> Option<Interval> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let draws = (0..RESAMPLES)
        .map(|_| {
            resample(x, &mut rng, &mut xs);
            resample(y, &mut rng, &mut ys);
            improvement(&xs, &ys)
        })
        .collect();
    Some(percentile_interval(improvement(x, y), draws))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iqm_cuts_a_quarter_from_each_end() {
        assert_eq!(iqm(&[100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -50.0]), 3.5);
        // Five values: floor(5 / 4) = 1 cut from each end, as scipy's trim_mean.
        assert_eq!(iqm(&[9.0, 1.0, 2.0, 3.0, -9.0]), 2.0);
    }

    /// Reference values from `rlnn.stats` (scipy.stats.bootstrap, 100,000 resamples) on the
    /// same runs: the estimates agree exactly, the interval ends within resampling noise.
    #[test]
    fn the_intervals_agree_with_scipys() {
        let x = [0.0, 0.1, 0.0, 2.0, 0.0, 0.3, 0.0, 0.0, 1.5, 0.0, 0.02, 0.4];
        let y = [0.0, 0.5, 0.2, 0.0, 1.0, 0.3, 0.0, 0.7, 0.0, 0.1];
        let close = |i: Interval, (e, lo, hi): (f64, f64, f64), tol: f64| {
            assert!((i.estimate - e).abs() < 1e-3, "{i} vs {e}");
            assert!(
                (i.low - lo).abs() < tol && (i.high - hi).abs() < tol,
                "{i} vs [{lo}, {hi}]"
            );
        };
        close(bootstrap(&x, mean, 1).unwrap(), (0.360, 0.050, 0.768), 0.04);
        close(bootstrap(&x, iqm, 1).unwrap(), (0.070, 0.000, 0.587), 0.06);
        let neg = |v: &[f64]| v.iter().map(|a| -a).collect::<Vec<_>>();
        close(
            probability_of_improvement(&neg(&x), &neg(&y), 1).unwrap(),
            (0.550, 0.317, 0.783),
            0.04,
        );
    }

    #[test]
    fn improvement_counts_ties_half() {
        assert_eq!(improvement(&[2.0, 1.0], &[1.0, 0.0]), 0.875);
    }

    #[test]
    fn quantiles_interpolate_linearly() {
        assert_eq!(quantile(&[0.0, 10.0], 0.25), 2.5);
        assert_eq!(quantile(&[1.0, 2.0, 3.0], 0.5), 2.0);
    }

    #[test]
    fn intervals_are_seeded_hold_their_estimate_and_vanish_for_one_value() {
        let x = [0.0, 0.1, 0.0, 2.0, 0.0, 0.3, 0.0, 0.0, 1.5, 0.0];
        let a = bootstrap(&x, mean, 7).unwrap();
        assert_eq!(Some(a), bootstrap(&x, mean, 7));
        assert!(a.low <= a.estimate && a.estimate <= a.high && a.low < a.high);
        assert!(bootstrap(&[1.0], mean, 0).is_none());
        let same = bootstrap(&[0.0; 8], iqm, 0).unwrap();
        assert_eq!((same.low, same.high), (0.0, 0.0));
    }
}
