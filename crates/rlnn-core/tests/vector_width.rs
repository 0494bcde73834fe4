//! The batched passes' AVX2 copies and their baseline copies (what a CPU without AVX2 runs) give
//! the same bits: runs with the wide copies forbidden equal those with them allowed.
//!
//! One test in a binary of its own: `allow_wide_vectors` is process-wide.

use rlnn_core::experiment::{Overrides, Trainer, ValidConfig, model_bytes};
use rlnn_core::nn::{allow_wide_vectors, cpu_has_wide_vectors};

/// Each run's metrics and model bytes, trained alone.
fn alone(config: &ValidConfig) -> (Vec<rlnn_core::experiment::EpochMetrics>, Vec<u8>) {
    let map = config.load_map().unwrap();
    let mut trainer = Trainer::new(config, &map).unwrap();
    for _ in 0..config.epochs {
        trainer.run_epoch().unwrap();
    }
    let state = trainer.state();
    (state.metrics.clone(), model_bytes(&state.learner))
}

#[test]
fn runs_on_the_baseline_copies_are_bit_identical_to_those_on_the_avx2_copies() {
    let configs: Vec<ValidConfig> = (0..3)
        .map(|seed| {
            Overrides {
                epochs: Some(6),
                steps_per_epoch: Some(500),
                seed: Some(seed),
                ..Overrides::default()
            }
            .resolve(None)
            .unwrap()
        })
        .collect();
    let runs = |allowed: bool| {
        allow_wide_vectors(allowed);
        configs.iter().map(alone).collect::<Vec<_>>()
    };
    let wide = runs(true);
    let baseline = runs(false);
    allow_wide_vectors(true);
    if !cpu_has_wide_vectors() {
        eprintln!("this CPU has no AVX2 and FMA: both runs took the baseline copies");
    }
    for (seed, (wide, baseline)) in wide.iter().zip(&baseline).enumerate() {
        assert_eq!(
            wide.0, baseline.0,
            "seed {seed}: metrics differ between the vector widths"
        );
        assert!(
            wide.1 == baseline.1,
            "seed {seed}: the model differs between the vector widths"
        );
    }
}
