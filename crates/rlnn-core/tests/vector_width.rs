//! The batched passes' AVX2 copies and their baseline copies (what a CPU without AVX2 runs) give
//! the same bits: a run with the wide copies forbidden equals one with them allowed.
//!
//! One test in a binary of its own: `allow_wide_vectors` is process-wide.

use rlnn_core::experiment::{Overrides, Trainer, model_bytes};
use rlnn_core::nn::{allow_wide_vectors, cpu_has_wide_vectors};

#[test]
fn a_run_on_the_baseline_copies_is_bit_identical_to_one_on_the_avx2_copies() {
    let config = Overrides {
        epochs: Some(6),
        steps_per_epoch: Some(500),
        ..Overrides::default()
    }
    .resolve(None)
    .unwrap();
    let map = config.load_map().unwrap();
    let run = |wide: bool| {
        allow_wide_vectors(wide);
        let mut trainer = Trainer::new(&config, &map).unwrap();
        for _ in 0..config.epochs {
            trainer.run_epoch().unwrap();
        }
        let state = trainer.state();
        (state.metrics.clone(), model_bytes(&state.learner))
    };
    let wide = run(true);
    let baseline = run(false);
    allow_wide_vectors(true);
    if !cpu_has_wide_vectors() {
        eprintln!("this CPU has no AVX2 and FMA: both runs took the baseline copies");
    }
    assert_eq!(
        wide.0, baseline.0,
        "metrics differ between the vector widths"
    );
    assert_eq!(
        wide.1, baseline.1,
        "the model differs between the vector widths"
    );
}
