//! A minimal training loop: build a config, train the RLNN learner a few epochs on the paper map,
//! print each epoch's metrics.
//!
//! `cargo run --release -p rlnn-core --example train [EPOCHS]` (default 5 epochs of 500 steps).

use rlnn_core::experiment::{EpochMetrics, ExperimentConfig, Trainer, ValidConfig};

fn main() -> rlnn_core::Result<()> {
    let epochs = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    train(epochs)?;
    Ok(())
}

/// Train `epochs` epochs, printing and returning each epoch's metrics.
pub fn train(epochs: usize) -> rlnn_core::Result<Vec<EpochMetrics>> {
    // The paper's settings, with a shorter run; training takes a validated config.
    let config = ValidConfig::new(ExperimentConfig {
        epochs,
        steps_per_epoch: 500,
        seed: 1,
        ..ExperimentConfig::default()
    })?;
    let map = config.load_map()?;
    let mut trainer = Trainer::new(&config, &map)?;
    let mut all = Vec::new();
    println!("epoch  collisions  reward   forward  coverage");
    while !trainer.is_done() {
        let (m, _seconds) = trainer.run_epoch()?;
        println!(
            "{:>5}  {:>10}  {:>7.1}  {:>7.2}  {:>8.2}",
            m.epoch, m.collisions, m.reward, m.forward_share, m.coverage
        );
        all.push(m.clone());
    }
    Ok(all)
}
