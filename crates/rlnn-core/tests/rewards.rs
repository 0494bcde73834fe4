//! Eq. 5 per action: the class keys (`forward`, `rotation`) and the per-action keys that set one
//! action apart, as the two readings of "+0.02 for forward action" need.

use rlnn_core::env::{Action, Env, EnvConfig, RewardConfig};
use rlnn_core::experiment::ExperimentConfig;
use rlnn_core::world::Map;

fn rewards_of(reward: RewardConfig) -> Vec<f32> {
    let config = EnvConfig {
        reward,
        ..EnvConfig::default()
    };
    let mut env = Env::new(&Map::builtin("paper").unwrap(), &config).unwrap();
    Action::ALL
        .iter()
        .map(|&a| {
            let (_, out) = env.step(a).unwrap();
            assert!(!out.collided);
            out.reward
        })
        .collect()
}

#[test]
fn per_action_keys_override_their_class_and_leave_the_others() {
    let only_forward = RewardConfig {
        right_forward: Some(-0.01),
        left_forward: Some(-0.01),
        ..RewardConfig::default()
    };
    assert_eq!(rewards_of(only_forward), [0.02, -0.01, -0.01, -0.01, -0.01]);
    let one_rotation = RewardConfig {
        left_rotation: Some(-0.5),
        ..RewardConfig::default()
    };
    assert_eq!(rewards_of(one_rotation), [0.02, 0.02, 0.02, -0.01, -0.5]);
}

#[test]
fn the_per_action_keys_parse_and_are_checked_by_name() {
    let config = ExperimentConfig::from_toml_str(
        "[env.reward]\nright_forward = 0.0\nleft_forward = 0.0\n",
        "test",
    )
    .unwrap();
    assert_eq!(config.env.reward.of(Action::RightForward), 0.0);
    assert_eq!(config.env.reward.of(Action::Forward), 0.02);
    // Absent keys stay absent in the resolved config, which still parses back.
    let text = ExperimentConfig::default().to_toml_string();
    let value: toml::Value = toml::from_str(&text).unwrap();
    let keys: Vec<&String> = value["env"]["reward"].as_table().unwrap().keys().collect();
    assert_eq!(keys, ["collision", "forward", "rotation"]);
    assert_eq!(
        ExperimentConfig::from_toml_str(&text, "test")
            .unwrap()
            .into_inner(),
        ExperimentConfig::default()
    );
    let err = ExperimentConfig::from_toml_str("[env.reward]\nleft_rotation = nan\n", "test")
        .unwrap_err()
        .to_string();
    assert!(err.contains("env.reward.left_rotation"), "{err}");
}
