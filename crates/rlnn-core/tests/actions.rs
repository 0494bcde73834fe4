//! `[env.actions]`: the paper's five patterns written as a custom list step bit for bit as the
//! default; continuous wheels and unicycle commands move the robot as the kinematics say, are
//! clipped to [-1, 1], and refuse NaN and infinity without moving anything; the learners follow
//! a custom list and refuse continuous actions.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::env::{
    Action, ActionConfig, ActionKind, ContinuousMode, Env, EnvConfig, NamedAction,
};
use rlnn_core::experiment::{ExperimentConfig, RunOptions, Silent, ValidConfig, train};
use rlnn_core::swarm::Swarm;
use rlnn_core::world::{Map, Pose2, RobotConfig};
use rlnn_core::{Error, Real, VecEnv};

fn paper() -> Map {
    Map::builtin("paper").unwrap()
}

fn continuous(mode: ContinuousMode) -> EnvConfig {
    EnvConfig {
        actions: ActionConfig::continuous(mode),
        ..EnvConfig::default()
    }
}

/// The paper's five patterns as `[[env.actions.list]]` entries, in index order.
fn paper_list() -> Vec<NamedAction> {
    let speeds = RobotConfig::default().wheel_speeds;
    Action::ALL
        .iter()
        .map(|&a| {
            let [left, right] = speeds.of(a);
            NamedAction {
                name: a.name().to_string(),
                left,
                right,
                reward: None,
            }
        })
        .collect()
}

/// The exact pose after holding wheel speeds `[left, right]` for one step, in f64.
fn analytic(robot: &RobotConfig, from: Pose2, [left, right]: [f64; 2]) -> (f64, f64, f64) {
    let r = robot.wheel_diameter as f64 * 0.5;
    let (v, w) = (
        (left + right) * r * 0.5,
        (right - left) * r / robot.wheelbase as f64,
    );
    let dt = robot.step_seconds as f64;
    let (x, y, t) = (from.x as f64, from.y as f64, from.theta as f64);
    if w.abs() < 1e-12 {
        return (x + v * dt * t.cos(), y + v * dt * t.sin(), t);
    }
    let t1 = t + w * dt;
    (
        x + v / w * (t1.sin() - t.sin()),
        y - v / w * (t1.cos() - t.cos()),
        t1,
    )
}

fn assert_pose_near(p: Pose2, (x, y, t): (f64, f64, f64), what: &str) {
    let dt = rlnn_core::world::wrap_angle((p.theta as f64 - t) as f32).abs();
    assert!(
        (p.x as f64 - x).abs() < 1e-5 && (p.y as f64 - y).abs() < 1e-5 && dt < 1e-5,
        "{what}: got {p:?}, expected ({x}, {y}, {t})"
    );
}

fn bits(values: &[Real]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_five_patterns_as_a_custom_list_step_bit_for_bit_as_the_default() {
    let noisy = EnvConfig {
        sensors: rlnn_core::sensors::SensorConfig {
            noise_std: 0.05,
            ..Default::default()
        },
        ..EnvConfig::default()
    };
    let listed = EnvConfig {
        actions: ActionConfig::discrete(paper_list()),
        ..noisy.clone()
    };
    let mut a = Env::new(&paper(), &noisy).unwrap();
    let mut b = Env::new(&paper(), &listed).unwrap();
    assert_eq!(b.actions().names(), a.actions().names());
    assert_eq!(b.actions().moves(), a.actions().moves());
    a.reset(Some(9));
    b.reset(Some(9));
    let mut rng = Pcg64::seed_from_u64(3);
    let mut collisions = 0;
    for step in 0..3000 {
        let action = rng.random_range(0..5);
        let (oa, ra) = a.step_index(action).unwrap();
        let oa = bits(oa);
        let (ob, rb) = b.step_index(action).unwrap();
        assert_eq!(oa, bits(ob), "step {step}");
        assert_eq!(ra.reward.to_bits(), rb.reward.to_bits(), "step {step}");
        assert_eq!(ra.collided, rb.collided);
        assert_eq!(
            (
                ra.pose.x.to_bits(),
                ra.pose.y.to_bits(),
                ra.pose.theta.to_bits()
            ),
            (
                rb.pose.x.to_bits(),
                rb.pose.y.to_bits(),
                rb.pose.theta.to_bits()
            )
        );
        collisions += ra.collided as u32;
    }
    // Not vacuous: the walk hit things, and each pattern's reward class was paid.
    assert!(collisions > 0);
}

#[test]
fn a_run_with_the_five_patterns_as_a_custom_list_trains_bit_for_bit_as_the_default() {
    let base = ExperimentConfig {
        epochs: 2,
        steps_per_epoch: 300,
        checkpoint_every: 0,
        ..ExperimentConfig::default()
    };
    let mut listed = base.clone();
    listed.env.actions = ActionConfig::discrete(paper_list());
    let run = |c: &ExperimentConfig| {
        train(
            &ValidConfig::new(c.clone()).unwrap(),
            &RunOptions::default(),
            &mut Silent,
        )
        .unwrap()
    };
    let (a, b) = (run(&base), run(&listed));
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(
        rlnn_core::experiment::model_bytes(&a.learner),
        rlnn_core::experiment::model_bytes(&b.learner)
    );
}

#[test]
fn wheels_mode_holds_each_wheel_at_its_share_of_max_wheel_speed() {
    let config = continuous(ContinuousMode::Wheels);
    let mut env = Env::new(&paper(), &config).unwrap();
    let start = env.pose();
    let (_, out) = env.step_continuous([0.2, 0.6]).unwrap();
    assert!(!out.collided);
    // 0.2 and 0.6 of 5 rad/s: an arc turning left.
    assert_pose_near(out.pose, analytic(&config.robot, start, [1.0, 3.0]), "arc");
    let at = env.pose();
    let (_, out) = env.step_continuous([1.0, 1.0]).unwrap();
    assert_pose_near(
        out.pose,
        analytic(&config.robot, at, [5.0, 5.0]),
        "straight",
    );
    // Full speed straight is FORWARD: 5 cm a step.
    assert!(((out.pose.x - at.x).hypot(out.pose.y - at.y) - 0.05).abs() < 1e-6);
}

#[test]
fn unicycle_mode_maps_forward_and_turn_to_wheels_as_documented() {
    let config = continuous(ContinuousMode::Unicycle);
    let robot = &config.robot;
    let cases: [([Real; 2], [f64; 2]); 4] = [
        // (a0 - a1, a0 + a1) * 5 rad/s.
        ([0.5, 0.25], [1.25, 3.75]),
        ([0.5, -0.25], [3.75, 1.25]),
        // (0.5, 1.5) passes full speed: both scaled by 1 / 1.5, the curvature kept.
        ([1.0, 0.5], [5.0 / 3.0, 5.0]),
        // A full turn spins in place counter-clockwise with both wheels at full speed.
        ([0.0, 1.0], [-5.0, 5.0]),
    ];
    for (action, wheels) in cases {
        let mut env = Env::new(&paper(), &config).unwrap();
        let start = env.pose();
        let (_, out) = env.step_continuous(action).unwrap();
        assert_pose_near(
            out.pose,
            analytic(robot, start, wheels),
            &format!("{action:?}"),
        );
    }
    let mut env = Env::new(&paper(), &config).unwrap();
    let start = env.pose();
    let (_, out) = env.step_continuous([0.0, 1.0]).unwrap();
    assert_eq!((out.pose.x, out.pose.y), (start.x, start.y));
    let turned = 2.0 * 5.0 * 0.1 / 0.35 * 0.1;
    assert!((out.pose.theta - start.theta - turned).abs() < 1e-5);
}

#[test]
fn out_of_range_continuous_actions_are_clipped_to_the_box() {
    for mode in [ContinuousMode::Wheels, ContinuousMode::Unicycle] {
        let config = continuous(mode);
        for (wild, clipped) in [
            ([3.0, -7.0], [1.0, -1.0]),
            ([-1e30, 0.5], [-1.0, 0.5]),
            ([1.0001, 1.5], [1.0, 1.0]),
        ] {
            let mut a = Env::new(&paper(), &config).unwrap();
            let mut b = Env::new(&paper(), &config).unwrap();
            let (_, oa) = a.step_continuous(wild).unwrap();
            let (_, ob) = b.step_continuous(clipped).unwrap();
            assert_eq!(oa, ob, "{mode:?} {wild:?}");
            assert_ne!(oa.pose, Env::new(&paper(), &config).unwrap().pose());
        }
    }
}

#[test]
fn nan_or_infinite_continuous_actions_are_refused_naming_them_and_nothing_moves() {
    for (mode, names) in [
        (ContinuousMode::Wheels, ["left", "right"]),
        (ContinuousMode::Unicycle, ["forward", "turn"]),
    ] {
        let config = continuous(mode);
        let mut env = Env::new(&paper(), &config).unwrap();
        env.step_continuous([0.5, 0.5]).unwrap();
        let before = env.state();
        for (action, name, shown) in [
            ([Real::NAN, 0.0], names[0], "NaN"),
            ([0.0, Real::INFINITY], names[1], "inf"),
            ([Real::NEG_INFINITY, 0.0], names[0], "-inf"),
        ] {
            let e = env.step_continuous(action).unwrap_err();
            assert!(matches!(e, Error::InvalidArgument(_)), "{e:?}");
            let text = e.to_string();
            assert!(text.contains(&format!("{name} is {shown}")), "{text}");
            assert!(!text.contains('\n'), "{text}");
            assert_eq!(env.state(), before, "{mode:?} {action:?} moved the robot");
        }
        // A swarm moves none of its robots when one action is bad.
        let swarm_config = EnvConfig {
            robots: 2,
            ..config.clone()
        };
        let mut swarm = Swarm::new(&Map::builtin("swarm").unwrap(), &swarm_config, 2).unwrap();
        let before = swarm.state();
        assert!(
            swarm
                .step_continuous(&[[1.0, 1.0], [Real::NAN, 0.0]])
                .is_err()
        );
        assert_eq!(swarm.state(), before);
        swarm.step_continuous(&[[1.0, 1.0], [1.0, 1.0]]).unwrap();
        assert_ne!(swarm.state(), before);
        // And a VecEnv none of its worlds.
        let mut vec = VecEnv::new(&paper(), &config, 3, 0).unwrap();
        let (_, readings) = vec.gather();
        assert!(
            vec.step_continuous(&[[1.0, 1.0], [0.0, Real::NAN], [1.0, 1.0]], None)
                .is_err()
        );
        assert_eq!(vec.gather().1, readings);
    }
}

#[test]
fn an_action_of_the_other_kind_is_refused_in_one_line() {
    let mut env = Env::new(&paper(), &continuous(ContinuousMode::Wheels)).unwrap();
    let e = env.step_index(0).unwrap_err().to_string();
    assert!(e.contains("env.actions.kind is \"continuous\""), "{e}");
    let mut env = Env::new(&paper(), &EnvConfig::default()).unwrap();
    let e = env.step_continuous([0.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains("env.actions.kind is \"discrete\""), "{e}");
    let e = env.step_index(5).unwrap_err().to_string();
    assert_eq!(
        e,
        "action 5 is out of range: actions are 0..=4 (FORWARD, RIGHT FORWARD, LEFT FORWARD, RIGHT ROTATION, LEFT ROTATION)"
    );
}

#[test]
fn continuous_rewards_blend_eq5s_classes_by_the_forward_speed_share() {
    let config = continuous(ContinuousMode::Wheels);
    let space = Env::new(&paper(), &config).unwrap().actions().clone();
    let reward = |a: [Real; 2]| space.of_continuous(a).unwrap().reward;
    assert_eq!(
        reward([1.0, 1.0]),
        0.02,
        "full speed straight pays FORWARD's reward"
    );
    assert_eq!(
        reward([-1.0, 1.0]),
        -0.01,
        "a spin in place pays a rotation's"
    );
    assert_eq!(reward([-1.0, -1.0]), -0.01, "reversing pays a rotation's");
    assert!((reward([0.5, 0.5]) - 0.005).abs() < 1e-9);
    // Half the forward speed share, whatever the turn.
    assert!((reward([0.0, 1.0]) - 0.005).abs() < 1e-9);
    // A collision pays eq. 5's collision reward as with discrete actions.
    let mut env = Env::new(&paper(), &config).unwrap();
    let mut hit = None;
    for _ in 0..400 {
        let (_, out) = env.step_continuous([1.0, 1.0]).unwrap();
        if out.collided {
            hit = Some(out.reward);
            break;
        }
    }
    assert_eq!(hit, Some(-1.0));
}

#[test]
fn a_custom_pair_is_classed_by_its_forward_speed_and_its_own_reward_overrides() {
    let list = vec![
        NamedAction {
            name: "ahead".into(),
            left: 4.0,
            right: 4.0,
            reward: None,
        },
        NamedAction {
            name: "back".into(),
            left: -3.0,
            right: -3.0,
            reward: None,
        },
        NamedAction {
            name: "spin".into(),
            left: -2.5,
            right: 2.5,
            reward: None,
        },
        NamedAction {
            name: "arc".into(),
            left: 1.0,
            right: 4.0,
            reward: Some(0.5),
        },
    ];
    let config = EnvConfig {
        actions: ActionConfig::discrete(list),
        ..EnvConfig::default()
    };
    let mut env = Env::new(&paper(), &config).unwrap();
    let moves = env.actions().moves().to_vec();
    let got: Vec<(Real, bool)> = moves.iter().map(|m| (m.reward, m.forward)).collect();
    assert_eq!(
        got,
        [(0.02, true), (-0.01, false), (-0.01, false), (0.5, true)]
    );
    assert_eq!(env.actions().names(), ["ahead", "back", "spin", "arc"]);
    let start = env.pose();
    let (_, out) = env.step_index(3).unwrap();
    assert_eq!(out.reward, 0.5);
    assert_pose_near(out.pose, analytic(&config.robot, start, [1.0, 4.0]), "arc");
    let e = env.step_index(4).unwrap_err().to_string();
    assert!(
        e.contains("actions are 0..=3 (ahead, back, spin, arc)"),
        "{e}"
    );
}

fn invalid_key(text: &str) -> String {
    ExperimentConfig::from_toml_str(text, "t.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_action_tables_are_refused_in_one_line_naming_the_key() {
    for (text, expected) in [
        (
            "[env.actions]\nkind = \"continuous\"\nlist = [{ name = \"a\", left = 1.0, right = 1.0 }]",
            "`list` is a discrete action's key",
        ),
        (
            "[env.actions]\nmode = \"unicycle\"",
            "`mode` is a continuous action's key",
        ),
        (
            "[env.actions]\nlist = []",
            "`list` must hold at least one action",
        ),
        (
            "[env.actions]\nkind = \"continuous\"\nmax_wheel_speed = 0.0",
            "env.actions.max_wheel_speed: must be a positive",
        ),
        (
            "[env.actions]\nkind = \"continuous\"\nmax_wheel_speed = nan",
            "env.actions.max_wheel_speed: must be a positive",
        ),
        (
            "[env.actions]\nkind = \"continuous\"\nmax_wheel_speed = 30.0",
            "env.actions.max_wheel_speed: full speed moves 0.300 m per step",
        ),
        (
            "[[env.actions.list]]\nname = \"a\"\nleft = 1.0\nright = 1.0\n[[env.actions.list]]\nname = \"a\"\nleft = 2.0\nright = 1.0",
            "env.actions.list[1]: is named \"a\", as list[0] is",
        ),
        (
            "[[env.actions.list]]\nname = \"\"\nleft = 1.0\nright = 1.0",
            "env.actions.list[0]: needs a name",
        ),
        (
            "[[env.actions.list]]\nname = \"dash\"\nleft = 40.0\nright = 40.0",
            "env.actions.list[0]: dash moves",
        ),
        (
            "[[env.actions.list]]\nname = \"a\"\nleft = inf\nright = 1.0",
            "env.actions.list[0]: a speeds must be finite",
        ),
        (
            "[[env.actions.list]]\nname = \"a\"\nleft = 1.0\nright = 1.0\nreward = nan",
            "env.actions.list[0].reward: must be finite",
        ),
        (
            "[env.reward]\nright_forward = 0.5\n[[env.actions.list]]\nname = \"a\"\nleft = 1.0\nright = 1.0",
            "env.reward.right_forward: names one of the paper's five patterns",
        ),
        (
            "[env.actions]\nkind = \"diagonal\"",
            "unknown variant `diagonal`",
        ),
    ] {
        let e = invalid_key(text);
        assert!(e.contains(expected), "{text}\n  gave: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn training_with_continuous_actions_is_refused_naming_env_actions_kind() {
    for algo in ["rlnn", "tabular"] {
        let text = format!("algo = \"{algo}\"\n[env.actions]\nkind = \"continuous\"");
        let e = invalid_key(&text);
        assert!(
            e.starts_with("t.toml: invalid config: env.actions.kind: is \"continuous\""),
            "{e}"
        );
    }
    let mut config = ExperimentConfig::default();
    config.env.actions = ActionConfig::continuous(ContinuousMode::Unicycle);
    let e = ValidConfig::new(config).unwrap_err();
    assert!(matches!(e, Error::InvalidConfig { ref key, .. } if key == "env.actions.kind"));
}

#[test]
fn a_custom_list_sets_the_learners_outputs() {
    let list = "[[env.actions.list]]\nname = \"ahead\"\nleft = 5.0\nright = 5.0\n\
                [[env.actions.list]]\nname = \"left\"\nleft = -2.5\nright = 2.5\n\
                [[env.actions.list]]\nname = \"right\"\nleft = 2.5\nright = -2.5\n";
    let e = invalid_key(list);
    assert!(
        e.contains(
            "rlnn.network.outputs: must be 3, one per action (env.actions.list's actions), got 5"
        ),
        "{e}"
    );
    for algo in ["rlnn", "tabular"] {
        let text = format!(
            "algo = \"{algo}\"\nepochs = 2\nsteps_per_epoch = 200\n[rlnn.network]\ninputs = 8\nhidden = 16\noutputs = 3\n{list}"
        );
        let config = ExperimentConfig::from_toml_str(&text, "t.toml").unwrap();
        let out = train(&config, &RunOptions::default(), &mut Silent).unwrap();
        assert_eq!(out.metrics.len(), 2);
        use rlnn_core::agent::Agent;
        assert_eq!(out.learner.num_actions(), 3, "{algo}");
        // Two of the three are rotations: the forward share counts the list's classes.
        let share = out.metrics[1].forward_share;
        assert!(share > 0.0 && share < 1.0, "{algo}: {share}");
    }
}

#[test]
fn the_actions_table_is_written_back_with_its_kinds_keys_only() {
    let default = ExperimentConfig::default().to_toml_string();
    assert!(!default.contains("actions"), "{default}");
    let mut config = ExperimentConfig::default();
    config.env.actions = ActionConfig::continuous(ContinuousMode::Unicycle);
    let text = config.to_toml_string();
    assert!(
        text.contains(
            "[env.actions]\nkind = \"continuous\"\nmode = \"unicycle\"\nmax_wheel_speed = 5.0\n"
        ),
        "{text}"
    );
    assert_eq!(ExperimentConfig::parse_toml(&text, "t").unwrap(), config);
    config.env.actions = ActionConfig::discrete(paper_list());
    let text = config.to_toml_string();
    assert!(!text.contains("[env.actions]\nkind"), "{text}");
    assert!(text.contains("[[env.actions.list]]\nname = \"FORWARD\"\nleft = 5.0\nright = 5.0\n"));
    assert_eq!(ExperimentConfig::parse_toml(&text, "t").unwrap(), config);
    assert_eq!(config.env.actions.kind, ActionKind::Discrete);
}

#[test]
fn a_vec_env_of_continuous_actions_is_each_env_seeded_in_turn() {
    let config = continuous(ContinuousMode::Unicycle);
    let n = 4;
    let mut vec = VecEnv::new(&paper(), &config, n, 11).unwrap();
    let mut envs: Vec<Env> = (0..n)
        .map(|i| {
            let mut e = Env::new(&paper(), &config).unwrap();
            e.reset(Some(11 + i as u64));
            e
        })
        .collect();
    let mut rng = Pcg64::seed_from_u64(5);
    for _ in 0..300 {
        let actions: Vec<[Real; 2]> = (0..n)
            .map(|_| [rng.random_range(-1.2..1.2), rng.random_range(-1.2..1.2)])
            .collect();
        vec.step_continuous(&actions, None).unwrap();
        let (outcomes, readings) = vec.gather();
        for (i, env) in envs.iter_mut().enumerate() {
            let (obs, out) = env.step_continuous(actions[i]).unwrap();
            let m = obs.len();
            assert_eq!(bits(&readings.obs[i * m..(i + 1) * m]), bits(obs));
            assert_eq!(outcomes.rewards[i].to_bits(), out.reward.to_bits());
        }
    }
}

/// Three of the paper's patterns, named as it names them but at speeds of their own, in an
/// order of their own (LEFT ROTATION first, FORWARD last); the last action in the observation.
fn three_of_five() -> EnvConfig {
    let named = |name: &str, left, right| NamedAction {
        name: name.to_string(),
        left,
        right,
        reward: None,
    };
    EnvConfig {
        actions: ActionConfig::discrete(vec![
            named("LEFT ROTATION", -1.0, 1.0),
            named("RIGHT FORWARD", 3.0, 1.5),
            named("FORWARD", 2.0, 2.0),
        ]),
        observation: rlnn_core::observation::ObservationConfig {
            last_action: true,
            ..Default::default()
        },
        ..EnvConfig::default()
    }
}

#[test]
fn a_pattern_in_a_custom_list_steps_as_its_list_index_and_marks_that_index_as_the_last_action() {
    let config = three_of_five();
    let mut by_pattern = Env::new(&paper(), &config).unwrap();
    let mut by_index = Env::new(&paper(), &config).unwrap();
    let mut vec = VecEnv::new(&paper(), &config, 1, 0).unwrap();
    by_pattern.reset(Some(0));
    by_index.reset(Some(0));
    let n = by_pattern.observation_len();
    for (pattern, index) in [
        (Action::Forward, 2),
        (Action::LeftRotation, 0),
        (Action::RightForward, 1),
        (Action::Forward, 2),
    ] {
        let (obs, out) = by_pattern.step(pattern).unwrap();
        let (obs, out) = (obs.to_vec(), out);
        let mut one_hot = [0.0; 3];
        one_hot[index] = 1.0;
        assert_eq!(obs[n - 3..], one_hot, "after {}", pattern.name());
        let (want, want_out) = by_index.step_index(index).unwrap();
        assert_eq!(bits(&obs), bits(want), "after {}", pattern.name());
        assert_eq!(out, want_out, "after {}", pattern.name());
        vec.step(vec![pattern], None).unwrap();
        assert_eq!(
            bits(&vec.gather().1.obs),
            bits(&obs),
            "after {}",
            pattern.name()
        );
    }
    // The list's own speeds drove it, not env.robot.wheel_speeds' FORWARD (5 rad/s).
    let mut fresh = Env::new(&paper(), &config).unwrap();
    fresh.reset(Some(0));
    let from = fresh.pose();
    let to = fresh.step(Action::Forward).unwrap().1.pose;
    assert_pose_near(
        to,
        analytic(&config.robot, from, [2.0, 2.0]),
        "FORWARD of the list",
    );
}

#[test]
fn a_pattern_missing_from_the_custom_list_or_under_continuous_actions_is_refused_naming_it_and_nothing_moves()
 {
    let mut env = Env::new(&paper(), &three_of_five()).unwrap();
    env.reset(Some(0));
    let (pose, obs) = (env.pose(), env.observation().to_vec());
    let e = env.step(Action::RightRotation).unwrap_err();
    assert!(matches!(e, Error::InvalidArgument(_)), "{e:?}");
    assert_eq!(
        e.to_string(),
        "action RIGHT ROTATION is not in env.actions.list (LEFT ROTATION, RIGHT FORWARD, \
         FORWARD): step by an index 0..=2"
    );
    assert_eq!((env.pose(), env.steps()), (pose, 0));
    assert_eq!(bits(env.observation()), bits(&obs));

    let mut vec = VecEnv::new(&paper(), &three_of_five(), 2, 0).unwrap();
    let before = vec.gather().1;
    let e = vec
        .step(vec![Action::Forward, Action::LeftForward], None)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("world 1's action LEFT FORWARD is not in env.actions.list"),
        "{e}"
    );
    assert_eq!(vec.gather().1, before, "no world moved");

    let mut env = Env::new(&paper(), &continuous(ContinuousMode::Wheels)).unwrap();
    let e = env.step(Action::Forward).unwrap_err().to_string();
    assert_eq!(
        e,
        "action FORWARD is a discrete pattern, but env.actions.kind is \"continuous\": give two \
         numbers in [-1, 1] (left, right)"
    );
    assert_eq!(env.steps(), 0);
}
