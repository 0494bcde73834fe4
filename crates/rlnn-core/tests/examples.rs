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
fn the_reactive_controller_drives_mostly_forward_and_rarely_collides() {
    let (reward, collisions, forward) = custom_agent::drive(2_000).unwrap();
    // Random actions collide dozens of times in 2,000 steps on the paper map; turning in place
    // all the time would never collide, hence the forward share.
    assert!(collisions <= 5, "{collisions} collisions in 2,000 steps");
    assert!(
        forward > 1_000,
        "only {forward} of 2,000 steps moved forward"
    );
    assert!(reward > 0.0, "reward {reward}");
}
