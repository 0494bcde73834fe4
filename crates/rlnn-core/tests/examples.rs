//! The examples in `examples/` run (briefly) and do what they say: cargo builds them for
//! `cargo test`, and this runs their code.

#[path = "../examples/train.rs"]
#[allow(dead_code)] // its `main`
mod train;

#[path = "../examples/custom_agent.rs"]
#[allow(dead_code)] // its `main`
mod custom_agent;

#[test]
fn the_training_example_trains_the_epochs_it_is_given() {
    let metrics = train::train(2).unwrap();
    let epochs: Vec<usize> = metrics.iter().map(|m| m.epoch).collect();
    assert_eq!(epochs, [1, 2]);
    assert!(metrics.iter().all(|m| m.steps == 500), "{metrics:?}");
}

#[test]
fn the_reactive_controller_avoids_most_collisions() {
    let (reward, collisions) = custom_agent::drive(2_000).unwrap();
    assert!(reward.is_finite());
    assert!(collisions < 20, "{collisions} collisions in 2,000 steps");
}
