//! The lane kernel gives, in every lane, the bits of the single network's own update: targets
//! from `Mlp::forward_batch`, `Mlp::backprop_with`, then `Optimizer::step`. Over the shapes and
//! batch sizes where nalgebra sums its products differently (dimensions at most 5 or above,
//! batches past matrixmultiply's 256-deep blocks), with and without clipping, both losses.

use nalgebra::SimdPartialOrd;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::nn::{
    LANE_WIDTH, LaneBatch, LaneParams, LaneUpdate, LaneWork, Lanes, Mlp, MlpBatch, MlpGradients,
    MlpShape, MlpWorkspace, Optimizer, OptimizerConfig, TdLoss, lane_sgd_update,
    packed_products_fuse,
};

struct Sample {
    obs: Vec<Real>,
    next_obs: Vec<Real>,
    actions: Vec<usize>,
    rewards: Vec<Real>,
    terminals: Vec<bool>,
}

fn sample(shape: MlpShape, n: usize, rng: &mut Pcg64) -> Sample {
    let mut values = |len: usize| (0..len).map(|_| rng.random::<Real>()).collect::<Vec<_>>();
    let obs = values(n * shape.inputs);
    let next_obs = values(n * shape.inputs);
    Sample {
        obs,
        next_obs,
        actions: (0..n).map(|_| rng.random_range(0..shape.outputs)).collect(),
        rewards: (0..n)
            .map(|_| [0.02, -0.01, -1.0][rng.random_range(0..3)])
            .collect(),
        terminals: (0..n).map(|_| rng.random_bool(0.2)).collect(),
    }
}

struct Rule {
    loss: TdLoss,
    gamma: Real,
    max_grad_norm: Option<Real>,
}

/// RlnnAgent::learn's arithmetic after its batch is drawn, on one network.
fn single_update(
    net: &mut Mlp,
    target: Option<&Mlp>,
    s: &Sample,
    rule: &Rule,
    opt: &mut Optimizer,
) -> Real {
    let mut ws = MlpWorkspace::default();
    let q_next = target.unwrap_or(net).forward_batch(&s.next_obs, &mut ws);
    let targets: Vec<Real> = (0..s.actions.len())
        .map(|b| {
            let mut max = q_next[(b, 0)];
            for a in 1..q_next.ncols() {
                max = max.simd_max(q_next[(b, a)]);
            }
            if s.terminals[b] {
                s.rewards[b]
            } else {
                s.rewards[b] + rule.gamma * max
            }
        })
        .collect();
    let mut grads = MlpGradients::default();
    let batch = MlpBatch {
        loss: rule.loss,
        x: &s.obs,
        actions: &s.actions,
        targets: &targets,
    };
    let loss = net.backprop_with(batch, &mut ws, &mut grads);
    opt.step(net, &mut grads);
    loss
}

fn check(shape: MlpShape, n: usize, rule: Rule, with_target: bool, lanes: usize) {
    let mut rng = Pcg64::seed_from_u64((shape.hidden * 1000 + n) as u64);
    let nets: Vec<Mlp> = (0..lanes)
        .map(|_| Mlp::new(shape, &mut rng).unwrap())
        .collect();
    let targets: Vec<Mlp> = (0..lanes)
        .map(|_| Mlp::new(shape, &mut rng).unwrap())
        .collect();
    let samples: Vec<Sample> = (0..lanes).map(|_| sample(shape, n, &mut rng)).collect();
    let config = OptimizerConfig {
        learning_rate: 0.05,
        max_grad_norm: rule.max_grad_norm,
        lr_half_life: None,
        ..OptimizerConfig::default()
    };

    let mut lane_net = LaneParams::zeros(shape);
    let mut lane_target = LaneParams::zeros(shape);
    let mut batch = LaneBatch::default();
    batch.reset(n, shape.inputs);
    for l in 0..lanes {
        lane_net.load(l, &nets[l]);
        lane_target.load(l, &targets[l]);
        let s = &samples[l];
        batch.load(l, &s.obs, &s.next_obs, &s.actions, &s.rewards, &s.terminals);
    }
    let update = LaneUpdate {
        loss: rule.loss,
        gamma: rule.gamma,
        terminal_on_collision: true,
        max_grad_norm: rule.max_grad_norm,
        learning_rate: config.learning_rate,
        fused: packed_products_fuse(),
    };
    let mut work = LaneWork::new(shape);
    let lane_loss: Lanes = lane_sgd_update(
        &mut lane_net,
        with_target.then_some(&lane_target),
        &batch,
        &update,
        &mut work,
    );

    for l in 0..lanes {
        let mut net = nets[l].clone();
        let mut opt = Optimizer::new(config.clone()).unwrap();
        let target = with_target.then_some(&targets[l]);
        let loss = single_update(&mut net, target, &samples[l], &rule, &mut opt);
        let mut from_lane = nets[l].clone();
        lane_net.store(l, &mut from_lane);
        let what = format!("shape {shape:?}, batch {n}, lane {l}");
        assert_eq!(
            loss.to_bits(),
            lane_loss[l].to_bits(),
            "loss differs: {what}"
        );
        let bits = |m: &Mlp| {
            let p = m.to_row_major();
            [p.w1, p.b1, p.w2, p.b2]
                .concat()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&net), bits(&from_lane), "parameters differ: {what}");
    }
}

const PAPER: MlpShape = MlpShape {
    inputs: 8,
    hidden: 16,
    outputs: 5,
};

#[test]
fn the_paper_update_is_bit_identical_in_every_lane() {
    for n in [1, 5, 6, 32] {
        let rule = Rule {
            loss: TdLoss::Squared,
            gamma: 0.95,
            max_grad_norm: Some(0.5),
        };
        check(PAPER, n, rule, true, LANE_WIDTH);
    }
}

#[test]
fn without_target_or_clipping_and_with_huber_too() {
    check(
        PAPER,
        32,
        Rule {
            loss: TdLoss::Squared,
            gamma: 0.9,
            max_grad_norm: None,
        },
        false,
        LANE_WIDTH,
    );
    check(
        PAPER,
        32,
        Rule {
            loss: TdLoss::Huber { delta: 0.25 },
            gamma: 0.95,
            max_grad_norm: Some(0.1),
        },
        true,
        3,
    );
}

#[test]
fn shapes_on_both_sides_of_nalgebras_small_products_and_long_batches() {
    let rule = || Rule {
        loss: TdLoss::Squared,
        gamma: 0.95,
        max_grad_norm: Some(0.5),
    };
    for (inputs, hidden, outputs) in [(3, 4, 2), (8, 16, 7), (6, 5, 6), (12, 33, 9)] {
        let shape = MlpShape {
            inputs,
            hidden,
            outputs,
        };
        for n in [1, 7, 32] {
            check(shape, n, rule(), true, LANE_WIDTH);
        }
    }
    // Past matrixmultiply's depth block of 256, the products sum in two blocks.
    check(PAPER, 300, rule(), true, 2);
}

#[test]
fn forward_one_gives_the_bits_of_mlp_forward() {
    let mut rng = Pcg64::seed_from_u64(7);
    for shape in [
        PAPER,
        MlpShape {
            inputs: 3,
            hidden: 9,
            outputs: 2,
        },
    ] {
        let nets: Vec<Mlp> = (0..LANE_WIDTH)
            .map(|_| Mlp::new(shape, &mut rng).unwrap())
            .collect();
        let obs: Vec<Vec<Real>> = (0..LANE_WIDTH)
            .map(|_| (0..shape.inputs).map(|_| rng.random()).collect())
            .collect();
        let mut lanes = LaneParams::zeros(shape);
        let mut x = vec![[0.0; LANE_WIDTH]; shape.inputs];
        for l in 0..LANE_WIDTH {
            lanes.load(l, &nets[l]);
            for i in 0..shape.inputs {
                x[i][l] = obs[l][i];
            }
        }
        let mut q = vec![[0.0; LANE_WIDTH]; shape.outputs];
        lanes.forward_one(&x, &mut q);
        for l in 0..LANE_WIDTH {
            let mut want = vec![0.0; shape.outputs];
            nets[l].forward(&obs[l], &mut want);
            for a in 0..shape.outputs {
                assert_eq!(want[a].to_bits(), q[a][l].to_bits(), "lane {l} output {a}");
            }
        }
    }
}
