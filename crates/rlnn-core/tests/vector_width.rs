//! The batched passes' AVX2 copies and their baseline copies (what a CPU without AVX2 runs) give
//! the same bits: a run with the wide copies forbidden equals one with them allowed, and so does
//! a lane group (the lane kernel has its own AVX2 and baseline copies), lane by lane.
//!
//! One test in a binary of its own: `allow_wide_vectors` is process-wide.

use rlnn_core::experiment::{
    LaneRun, Observer, Overrides, RunOptions, Silent, Trainer, ValidConfig, drive_lanes,
    model_bytes, start_run,
};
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

/// Each run's metrics and model bytes, trained as one lane group.
fn in_lanes(configs: &[ValidConfig]) -> Vec<(Vec<rlnn_core::experiment::EpochMetrics>, Vec<u8>)> {
    let mut observers: Vec<Silent> = configs.iter().map(|_| Silent).collect();
    let runs = configs
        .iter()
        .zip(&mut observers)
        .map(|(config, observer)| LaneRun {
            trainer: start_run(config, &RunOptions::default()).unwrap(),
            dir: None,
            observer: observer as &mut dyn Observer,
        })
        .collect();
    drive_lanes(runs)
        .unwrap()
        .into_iter()
        .map(|output| {
            let output = output.unwrap();
            (output.metrics, model_bytes(&output.learner))
        })
        .collect()
}

#[test]
fn runs_and_lane_groups_on_the_baseline_copies_are_bit_identical_to_those_on_the_avx2_copies() {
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
    let wide = |allowed: bool| {
        allow_wide_vectors(allowed);
        (alone(&configs[0]), in_lanes(&configs))
    };
    let (wide_alone, wide_lanes) = wide(true);
    let (baseline_alone, baseline_lanes) = wide(false);
    allow_wide_vectors(true);
    if !cpu_has_wide_vectors() {
        eprintln!("this CPU has no AVX2 and FMA: both runs took the baseline copies");
    }
    assert_eq!(
        wide_alone.0, baseline_alone.0,
        "metrics differ between the vector widths"
    );
    assert_eq!(
        wide_alone.1, baseline_alone.1,
        "the model differs between the vector widths"
    );
    for (k, (wide, baseline)) in wide_lanes.iter().zip(&baseline_lanes).enumerate() {
        assert!(
            wide == baseline,
            "lane {k} differs between the vector widths"
        );
    }
    // And the group's lane 0 is the run alone, on either width.
    assert!(
        wide_lanes[0] == wide_alone,
        "lane 0 differs from its run alone"
    );
}
