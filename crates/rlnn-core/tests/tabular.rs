//! The tabular baseline: discretisation of readings into bins, and eq. 1 exactly.

use rlnn_core::Real;
use rlnn_core::agent::{Agent, TabularAgent, TabularConfig, Transition};

fn agent(bins: usize, inputs: usize) -> TabularAgent {
    let cfg = TabularConfig {
        bins,
        learning_rate: 0.5,
        gamma: 0.9,
        ..Default::default()
    };
    TabularAgent::new(cfg, inputs, 3, 1).unwrap()
}

#[test]
fn readings_fall_into_equal_width_bins_by_default() {
    let a = agent(3, 1);
    assert_eq!(a.bin_edges(), &[1.0 / 3.0, 2.0 / 3.0]);
    for (x, bin) in [
        (0.0, 0),
        (0.33, 0),
        (1.0 / 3.0, 1),
        (0.34, 1),
        (0.66, 1),
        (0.67, 2),
        (1.0, 2),
        (-0.5, 0),
        (7.0, 2),
    ] {
        assert_eq!(a.bin_of(x), bin, "reading {x}");
    }
    assert_eq!(a.bin_of(Real::NAN), 0);
}

#[test]
fn explicit_edges_and_state_index_are_mixed_radix_with_reading_0_most_significant() {
    let cfg = TabularConfig {
        bins: 4,
        bin_edges: Some(vec![0.1, 0.2, 0.9]),
        ..Default::default()
    };
    let a = TabularAgent::new(cfg, 3, 5, 0).unwrap();
    assert_eq!(a.table_shape(), (64, 5));
    assert_eq!(a.q_table().len(), 320);
    assert_eq!([0.05, 0.15, 0.5, 0.95].map(|x| a.bin_of(x)), [0, 1, 2, 3]);
    assert_eq!(a.state_index(&[0.0, 0.0, 0.0]), 0);
    assert_eq!(a.state_index(&[0.0, 0.0, 1.0]), 3);
    assert_eq!(a.state_index(&[0.15, 0.5, 0.95]), 16 + 2 * 4 + 3);
    assert_eq!(a.state_index(&[1.0, 1.0, 1.0]), 63);
}

#[test]
fn bootstrap_update_matches_eq_1() {
    let mut a = agent(2, 2);
    // States: [0,0] -> 0, [0,1] -> 1, [1,0] -> 2, [1,1] -> 3; 3 actions.
    let mut table = vec![0.0; 12];
    table[3 + 1] = 0.4; // Q(s=1, a=1)
    table[6] = -0.2; // Q(s=2, a=0)
    table[6 + 1] = 0.5; // Q(s=2, a=1): max of the next state
    table[6 + 2] = 0.1;
    a.set_q_table(table.clone()).unwrap();

    let (x, y) = ([0.2, 0.8], [0.9, 0.1]);
    let loss = a.learn(Transition::new(&x, 1, 0.02, &y, false));
    // Q <- 0.4 + 0.5 * (0.02 + 0.9 * 0.5 - 0.4) = 0.4 + 0.5 * 0.07 = 0.435
    let td: Real = 0.02 + 0.9 * 0.5 - 0.4;
    assert!((a.q_table()[4] - 0.435).abs() < 1e-6, "{}", a.q_table()[4]);
    assert!((loss - 0.5 * td * td).abs() < 1e-7);
    // "The state-action value estimates for other states and actions remain unchanged."
    for (i, (&before, &after)) in table.iter().zip(a.q_table()).enumerate() {
        if i != 4 {
            assert_eq!(before, after, "entry {i} changed");
        }
    }
    assert_eq!(a.updates(), 1);
}

#[test]
fn terminal_update_targets_the_reward() {
    let mut a = agent(2, 2);
    let mut table = vec![0.0; 12];
    table[6 + 1] = 0.5;
    a.set_q_table(table).unwrap();
    a.learn(Transition::new(&[0.0, 0.0], 2, -1.0, &[0.9, 0.1], true));
    assert_eq!(a.q_table()[2], -0.5, "0 + 0.5 * (-1 - 0)");

    let cfg = TabularConfig {
        bins: 2,
        learning_rate: 0.5,
        terminal_on_collision: false,
        gamma: 0.9,
        ..Default::default()
    };
    let mut b = TabularAgent::new(cfg, 2, 3, 1).unwrap();
    let mut table = vec![0.0; 12];
    table[6 + 1] = 0.5;
    b.set_q_table(table).unwrap();
    b.learn(Transition::new(&[0.0, 0.0], 2, -1.0, &[0.9, 0.1], true));
    assert!(
        (b.q_table()[2] - 0.5 * (-1.0 + 0.9 * 0.5)).abs() < 1e-6,
        "bootstraps when collisions are not terminal"
    );
}

#[test]
fn acting_reads_the_row_and_is_deterministic() {
    let mut a = agent(2, 1);
    a.set_q_table(vec![0.0, 1.0, 0.5, 0.3, 0.2, 0.9]).unwrap();
    assert_eq!(a.greedy_action(&[0.1]), 1);
    assert_eq!(a.greedy_action(&[0.7]), 2);
    let mut q = [0.0; 3];
    a.q_values(&[0.7], &mut q);
    assert_eq!(q, [0.3, 0.2, 0.9]);
    assert_eq!(a.act(&[0.1], 0.0), 1);
    let mut b = a.clone();
    let picks_a: Vec<usize> = (0..50).map(|_| a.act(&[0.1], 1.0)).collect();
    let picks_b: Vec<usize> = (0..50).map(|_| b.act(&[0.1], 1.0)).collect();
    assert_eq!(picks_a, picks_b);
    assert!(picks_a.iter().any(|&p| p != 1), "T = 1 explores");
}

#[test]
fn config_errors_name_their_key() {
    let d = TabularConfig::default();
    let cases = [
        (
            TabularConfig {
                bins: 1,
                ..d.clone()
            },
            "tabular.bins",
        ),
        (
            TabularConfig {
                learning_rate: 0.0,
                ..d.clone()
            },
            "tabular.learning_rate",
        ),
        (
            TabularConfig {
                gamma: 1.0,
                ..d.clone()
            },
            "tabular.gamma",
        ),
        (
            TabularConfig {
                bin_edges: Some(vec![0.5]),
                ..d.clone()
            },
            "tabular.bin_edges",
        ),
        (
            TabularConfig {
                bin_edges: Some(vec![0.6, 0.4]),
                ..d.clone()
            },
            "tabular.bin_edges",
        ),
        (
            TabularConfig {
                bin_edges: Some(vec![0.0, 0.5]),
                ..d.clone()
            },
            "tabular.bin_edges",
        ),
    ];
    for (cfg, key) in cases {
        let err = TabularAgent::new(cfg, 8, 5, 0).unwrap_err();
        assert!(err.to_string().contains(key), "expected {key} in: {err}");
    }
    // 3^8 = 6561 states is fine; 9^8 > 2^24 is not.
    assert_eq!(
        TabularAgent::new(d.clone(), 8, 5, 0).unwrap().table_shape(),
        (6561, 5)
    );
    let err = TabularAgent::new(
        TabularConfig {
            bins: 9,
            ..d.clone()
        },
        8,
        5,
        0,
    )
    .unwrap_err();
    assert!(err.to_string().contains("tabular.bins"), "{err}");
    assert!(
        TabularAgent::new(
            TabularConfig {
                bins: 8,
                ..d.clone()
            },
            8,
            5,
            0
        )
        .is_ok(),
        "8^8 = 2^24 is the limit"
    );
    // Read from another table, errors name that table.
    let err = TabularConfig {
        gamma: 0.0,
        ..d.clone()
    }
    .validate("elsewhere")
    .unwrap_err();
    assert!(err.to_string().contains("elsewhere.gamma"), "{err}");
    let err = TabularConfig { bins: 9, ..d }
        .num_states(8, "elsewhere")
        .unwrap_err();
    assert!(err.to_string().contains("elsewhere.bins"), "{err}");
}

#[test]
fn serde_round_trip_keeps_table_and_rng() {
    let mut a = agent(3, 2);
    for i in 0..20 {
        let x = [(i % 3) as Real / 3.0, 0.5];
        let act = a.act(&x, 0.5);
        a.learn(Transition::new(&x, act, 0.02, &[0.1, 0.9], i % 7 == 0));
    }
    let json = serde_json::to_string(&a).unwrap();
    let mut b: TabularAgent = serde_json::from_str(&json).unwrap();
    assert_eq!(a, b);
    for _ in 0..20 {
        assert_eq!(a.act(&[0.5, 0.5], 1.0), b.act(&[0.5, 0.5], 1.0));
    }
    let mut bad: serde_json::Value = serde_json::from_str(&json).unwrap();
    bad["q"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<TabularAgent>(bad).is_err());
}

#[test]
fn an_update_to_a_non_finite_value_marks_the_table_not_finite_until_a_finite_table_replaces_it() {
    let mut a = agent(3, 2);
    a.learn(Transition::new(&[0.1, 0.9], 1, 0.02, &[0.2, 0.8], false));
    assert!(a.is_finite());
    a.learn(Transition::new(
        &[0.1, 0.9],
        2,
        Real::INFINITY,
        &[0.2, 0.8],
        true,
    ));
    assert!(
        !a.is_finite(),
        "an infinite reward makes its entry infinite"
    );
    a.learn(Transition::new(&[0.5, 0.5], 0, 0.02, &[0.2, 0.8], false));
    assert!(
        !a.is_finite(),
        "later finite updates elsewhere do not clear it"
    );
    a.set_q_table(vec![0.0; 9 * 3]).unwrap();
    assert!(a.is_finite());
}
