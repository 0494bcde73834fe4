//! The replay ring buffer: wrapping, minibatches that always hold the newest transition,
//! determinism for a seed.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::agent::{ReplayBatch, ReplayBuffer, Transition};

fn obs(i: usize) -> [Real; 2] {
    [i as Real, -(i as Real)]
}

fn filled(capacity: usize, pushes: usize) -> ReplayBuffer {
    let mut buffer = ReplayBuffer::new(2, capacity).unwrap();
    for i in 0..pushes {
        buffer.push(Transition::new(
            &obs(i),
            i % 5,
            i as Real * 0.1,
            &obs(i + 1),
            i % 4 == 3,
        ));
    }
    buffer
}

#[test]
fn ring_wraps_and_keeps_the_newest_capacity_transitions() {
    let buffer = filled(3, 5);
    assert_eq!((buffer.len(), buffer.capacity()), (3, 3));
    // Pushes 3 and 4 overwrote slots 0 and 1; slot 2 still holds push 2.
    let stored: Vec<Real> = (0..3).map(|i| buffer.get(i).obs[0]).collect();
    assert_eq!(stored, [3.0, 4.0, 2.0]);
    assert_eq!(buffer.newest_index(), Some(1));
    let t = buffer.get(1);
    assert_eq!((t.action, t.reward, t.terminal), (4, 0.4, false));
    assert_eq!(t.next_obs, &obs(5));
    assert!(buffer.get(0).terminal, "push 3 was terminal");
    assert_eq!(ReplayBuffer::new(2, 3).unwrap().newest_index(), None);
}

#[test]
fn a_small_buffer_is_sampled_whole_newest_first() {
    let buffer = filled(100, 4);
    let mut idx = Vec::new();
    buffer.sample_indices(32, &mut Pcg64::seed_from_u64(0), &mut idx);
    assert_eq!(idx, [3, 0, 1, 2]);
    let wrapped = filled(4, 6);
    wrapped.sample_indices(4, &mut Pcg64::seed_from_u64(0), &mut idx);
    assert_eq!(idx, [1, 0, 2, 3]);
}

#[test]
fn every_batch_holds_the_newest_and_draws_the_rest_from_the_others() {
    let mut buffer = filled(50, 50);
    let mut rng = Pcg64::seed_from_u64(1);
    let mut idx = Vec::new();
    let mut seen = vec![0usize; 50];
    for step in 0..2000 {
        buffer.push(Transition::new(&obs(1000 + step), 0, 0.0, &obs(0), false));
        let newest = buffer.newest_index().unwrap();
        buffer.sample_indices(8, &mut rng, &mut idx);
        assert_eq!(idx.len(), 8);
        assert_eq!(idx[0], newest);
        assert!(idx[1..].iter().all(|&i| i < 50 && i != newest), "{idx:?}");
        for &i in &idx[1..] {
            seen[i] += 1;
        }
    }
    // 14,000 uniform draws over 49 other slots each time: about 286 per slot.
    assert!(
        seen.iter().all(|&c| c > 180),
        "some slot is rarely replayed: {seen:?}"
    );
}

#[test]
fn sampling_is_deterministic_for_a_seed() {
    let buffer = filled(1000, 700);
    let draw = |seed| {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut idx = Vec::new();
        (0..10)
            .map(|_| {
                buffer.sample_indices(32, &mut rng, &mut idx);
                idx.clone()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(5), draw(5));
    assert_ne!(draw(5), draw(6));
}

#[test]
fn gathered_batches_are_column_major_copies_of_the_transitions() {
    let buffer = filled(10, 25);
    let mut batch = ReplayBatch::default();
    buffer.sample_into(4, &mut Pcg64::seed_from_u64(3), &mut batch);
    assert_eq!(batch.len(), 4);
    for (b, &i) in batch.indices.iter().enumerate() {
        let t = buffer.get(i);
        assert_eq!(&batch.obs[2 * b..2 * b + 2], t.obs);
        assert_eq!(&batch.next_obs[2 * b..2 * b + 2], t.next_obs);
        assert_eq!(
            (batch.actions[b], batch.rewards[b], batch.terminals[b]),
            (t.action, t.reward, t.terminal)
        );
    }
    assert_eq!(batch.obs[0], 24.0, "newest first");
}

#[test]
fn serde_round_trip_and_corrupt_state_is_rejected() {
    let buffer = filled(5, 7);
    let json = serde_json::to_string(&buffer).unwrap();
    let back: ReplayBuffer = serde_json::from_str(&json).unwrap();
    assert_eq!(back, buffer);
    let mut bad: serde_json::Value = serde_json::from_str(&json).unwrap();
    bad["rewards"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<ReplayBuffer>(bad).is_err());
    assert!(ReplayBuffer::new(2, 0).is_err());
    assert!(ReplayBuffer::new(0, 5).is_err());
}

#[test]
fn serialised_form_is_one_array_per_field_in_slot_order() {
    // Checkpoints written before rows were interleaved must still read, so the file layout
    // stays one array per field, whatever the in-memory layout.
    let buffer = filled(3, 5);
    let json: serde_json::Value = serde_json::to_value(&buffer).unwrap();
    let keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    let mut expected = vec![
        "obs_dim",
        "capacity",
        "next",
        "obs",
        "next_obs",
        "actions",
        "rewards",
        "terminals",
    ];
    expected.sort_unstable();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, expected);
    assert_eq!(json["next"], 2);
    assert_eq!(
        json["obs"],
        serde_json::json!([3.0, -3.0, 4.0, -4.0, 2.0, -2.0])
    );
    assert_eq!(
        json["next_obs"],
        serde_json::json!([4.0, -4.0, 5.0, -5.0, 3.0, -3.0])
    );
    assert_eq!(json["actions"], serde_json::json!([3, 4, 2]));
    assert_eq!(json["terminals"], serde_json::json!([true, false, false]));
    let back: ReplayBuffer = serde_json::from_value(json).unwrap();
    assert_eq!(back, buffer);
    // The ring goes on from the same slot after the round trip.
    let (mut a, mut b) = (buffer, back);
    a.push(Transition::new(&obs(9), 1, 0.5, &obs(10), false));
    b.push(Transition::new(&obs(9), 1, 0.5, &obs(10), false));
    assert_eq!(a, b);
    assert_eq!(a.get(2).obs, &obs(9));
}
