//! The network's forward pass, back-propagation and optimiser steps, checked against an
//! independent f64 reference: forward values, loss, and every parameter's gradient by central
//! finite differences.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rlnn_core::Real;
use rlnn_core::nn::{
    Mlp, MlpGradients, MlpShape, MlpWorkspace, Optimizer, OptimizerConfig, OptimizerKind, sigmoid,
};

/// Row-major f64 copy of the parameters: w1 [h, i], b1 [h], w2 [o, h], b2 [o].
#[derive(Clone)]
struct Params {
    shape: MlpShape,
    tensors: [Vec<f64>; 4],
}

impl Params {
    fn of(net: &Mlp) -> Self {
        let rm = net.to_row_major();
        let f = |v: &[Real]| v.iter().map(|&x| x as f64).collect::<Vec<_>>();
        Params {
            shape: rm.shape,
            tensors: [f(&rm.w1), f(&rm.b1), f(&rm.w2), f(&rm.b2)],
        }
    }

    fn forward(&self, x: &[Real]) -> Vec<f64> {
        let MlpShape {
            inputs,
            hidden,
            outputs,
        } = self.shape;
        let [w1, b1, w2, b2] = &self.tensors;
        let h: Vec<f64> = (0..hidden)
            .map(|j| {
                let z = b1[j]
                    + (0..inputs)
                        .map(|k| w1[j * inputs + k] * x[k] as f64)
                        .sum::<f64>();
                1.0 / (1.0 + (-z).exp())
            })
            .collect();
        (0..outputs)
            .map(|a| b2[a] + (0..hidden).map(|j| w2[a * hidden + j] * h[j]).sum::<f64>())
            .collect()
    }

    /// mean_b 0.5 (Q(x_b, a_b) - t_b)^2, the loss `Mlp::backprop` differentiates.
    fn loss(&self, xs: &[Real], actions: &[usize], targets: &[Real]) -> f64 {
        let n = actions.len();
        let inputs = self.shape.inputs;
        (0..n)
            .map(|b| {
                let q = self.forward(&xs[b * inputs..(b + 1) * inputs]);
                let e = q[actions[b]] - targets[b] as f64;
                0.5 * e * e
            })
            .sum::<f64>()
            / n as f64
    }
}

/// Analytic gradient of tensor `t` at row-major index `k`.
fn analytic(grads: &MlpGradients, shape: MlpShape, t: usize, k: usize) -> f64 {
    (match t {
        0 => grads.w1[(k / shape.inputs, k % shape.inputs)],
        1 => grads.b1[k],
        2 => grads.w2[(k / shape.hidden, k % shape.hidden)],
        _ => grads.b2[k],
    }) as f64
}

struct Case {
    net: Mlp,
    xs: Vec<Real>,
    actions: Vec<usize>,
    targets: Vec<Real>,
}

fn case(shape: MlpShape, n: usize, seed: u64) -> Case {
    let mut rng = Pcg64::seed_from_u64(seed);
    let net = Mlp::new(shape, &mut rng).unwrap();
    let xs = (0..n * shape.inputs)
        .map(|_| rng.random_range(0.0..1.0))
        .collect();
    // Every action appears, some several times.
    let actions = (0..n)
        .map(|b| {
            if b < shape.outputs {
                b
            } else {
                rng.random_range(0..shape.outputs)
            }
        })
        .collect();
    let targets = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    Case {
        net,
        xs,
        actions,
        targets,
    }
}

fn check_gradients(shape: MlpShape, n: usize, seed: u64) {
    let c = case(shape, n, seed);
    let mut ws = MlpWorkspace::default();
    let mut grads = MlpGradients::default();
    let loss = c
        .net
        .backprop(&c.xs, &c.actions, &c.targets, &mut ws, &mut grads);

    let reference = Params::of(&c.net);
    let ref_loss = reference.loss(&c.xs, &c.actions, &c.targets);
    assert!(
        (loss as f64 - ref_loss).abs() <= 1e-5 * ref_loss.max(1e-3),
        "loss {loss} vs reference {ref_loss}"
    );

    // Central differences in f64 are accurate to ~1e-9 here; the analytic gradients are f32
    // (about 1e-7 relative per operation, accumulated over a few dozen terms), so a wrong
    // formula shows up as O(1) relative error while a correct one stays far below 1e-3.
    let step = 1e-5;
    let names = ["w1", "b1", "w2", "b2"];
    let mut largest = [0.0f64; 4];
    for t in 0..4 {
        for k in 0..reference.tensors[t].len() {
            let mut plus = reference.clone();
            plus.tensors[t][k] += step;
            let mut minus = reference.clone();
            minus.tensors[t][k] -= step;
            let numeric = (plus.loss(&c.xs, &c.actions, &c.targets)
                - minus.loss(&c.xs, &c.actions, &c.targets))
                / (2.0 * step);
            let got = analytic(&grads, shape, t, k);
            let err = (got - numeric).abs();
            assert!(
                err <= 1e-3 * numeric.abs() + 1e-6,
                "{shape:?} batch {n}: d loss / d {}[{k}] = {got}, finite difference {numeric}",
                names[t]
            );
            largest[t] = largest[t].max(numeric.abs());
        }
        // The check is only meaningful if the gradient is not (nearly) zero everywhere.
        assert!(
            largest[t] > 1e-4,
            "{shape:?}: gradient of {} is all ~0, check is vacuous",
            names[t]
        );
    }
}

#[test]
fn gradients_match_finite_differences_small_net() {
    check_gradients(
        MlpShape {
            inputs: 3,
            hidden: 4,
            outputs: 2,
        },
        5,
        1,
    );
}

#[test]
fn gradients_match_finite_differences_paper_net_batch_32() {
    // The paper's 8-16-5 at batch 32: large enough that nalgebra multiplies through
    // matrixmultiply with the strided transposed views.
    check_gradients(MlpShape::default(), 32, 2);
}

/// Batches of at most 5 take nalgebra's small-matrix path instead of matrixmultiply; with a
/// strided left operand that path reads and writes out of bounds (dimforge/nalgebra#1616),
/// which the first layout of `Mlp::forward_into` hit. Test builds keep debug assertions, whose
/// unchecked-index checks catch it.
#[test]
fn gradients_match_finite_differences_small_batches() {
    for n in 1..=6 {
        check_gradients(MlpShape::default(), n, 3 + n as u64);
    }
}

#[test]
fn sigmoid_matches_f64_to_a_few_ulp_and_saturates() {
    let mut worst: f64 = 0.0;
    for i in -200_000..=200_000 {
        let z = i as Real * 1e-4; // [-20, 20]
        let want = 1.0 / (1.0 + (-(z as f64)).exp());
        worst = worst.max((sigmoid(z) as f64 - want).abs() / want);
    }
    assert!(worst < 5e-7, "worst relative error {worst}");
    assert_eq!(sigmoid(0.0), 0.5);
    assert_eq!(sigmoid(1000.0), 1.0);
    assert!(sigmoid(-1000.0) >= 0.0 && sigmoid(-1000.0) < 1e-37);
    assert!(sigmoid(Real::NAN).is_nan(), "divergence must stay visible");
    assert_eq!(sigmoid(Real::INFINITY), 1.0);
    assert_eq!(sigmoid(Real::NEG_INFINITY), sigmoid(-1000.0));
}

#[test]
fn forward_matches_reference_and_batched_forward() {
    let shape = MlpShape {
        inputs: 8,
        hidden: 16,
        outputs: 5,
    };
    let c = case(shape, 40, 4);
    let reference = Params::of(&c.net);
    let mut ws = MlpWorkspace::new(shape, 8);
    let batch = c.net.forward_batch(&c.xs, &mut ws).clone_owned();
    assert_eq!(batch.shape(), (40, 5));
    let mut q = [0.0; 5];
    for b in 0..40 {
        let x = &c.xs[b * 8..(b + 1) * 8];
        c.net.forward(x, &mut q);
        let want = reference.forward(x);
        for a in 0..5 {
            assert!(
                (q[a] as f64 - want[a]).abs() < 1e-5,
                "single forward [{b}, {a}]: {} vs {}",
                q[a],
                want[a]
            );
            assert!(
                (batch[(b, a)] - q[a]).abs() < 1e-5,
                "batched vs single forward [{b}, {a}]"
            );
        }
    }
    // The workspace grew once to 40 and is reused at smaller sizes.
    assert_eq!(ws.capacity(), 40);
    assert_eq!(c.net.forward_batch(&c.xs[..16], &mut ws).shape(), (2, 5));
    assert_eq!(ws.capacity(), 40);
}

#[test]
fn sgd_step_is_minus_learning_rate_times_gradient_and_lowers_the_loss() {
    let shape = MlpShape::default();
    let c = case(shape, 32, 5);
    let mut ws = MlpWorkspace::default();
    let mut grads = MlpGradients::default();
    let loss_before = c
        .net
        .backprop(&c.xs, &c.actions, &c.targets, &mut ws, &mut grads);

    let config = OptimizerConfig {
        max_grad_norm: None,
        learning_rate: 0.01,
        ..OptimizerConfig::default()
    };
    let mut opt = Optimizer::new(config).unwrap();
    let mut net = c.net.clone();
    opt.step(&mut net, &mut grads);
    let expect = |w: Real, g: Real| w - 0.01 * g;
    for (r, c2) in [(0, 0), (3, 7), (15, 2)] {
        assert_eq!(
            net.w1()[(r, c2)],
            expect(c.net.w1()[(r, c2)], grads.w1[(r, c2)])
        );
    }
    for a in 0..5 {
        assert_eq!(net.b2()[a], expect(c.net.b2()[a], grads.b2[a]));
        assert_eq!(
            net.w2()[(a, 9)],
            expect(c.net.w2()[(a, 9)], grads.w2[(a, 9)])
        );
    }
    assert_eq!(net.b1()[4], expect(c.net.b1()[4], grads.b1[4]));

    let loss_after = net.backprop(&c.xs, &c.actions, &c.targets, &mut ws, &mut grads);
    assert!(
        loss_after < loss_before,
        "loss {loss_before} -> {loss_after} after a small SGD step"
    );
}

/// A seeded network of the given sizes and an all-zero gradient of its shape, for optimizer
/// tests that set a few gradient entries by hand.
fn net_and_zero_gradients(
    inputs: usize,
    hidden: usize,
    outputs: usize,
    seed: u64,
) -> (Mlp, MlpGradients) {
    let shape = MlpShape {
        inputs,
        hidden,
        outputs,
    };
    let net = Mlp::new(shape, &mut Pcg64::seed_from_u64(seed)).unwrap();
    (net, MlpGradients::zeros(shape))
}

/// `net0` after `steps` steps of a fresh optimiser with `cfg`, each on a copy of `g`.
fn stepped(net0: &Mlp, g: &MlpGradients, cfg: OptimizerConfig, steps: usize) -> (Mlp, Optimizer) {
    let mut opt = Optimizer::new(cfg).unwrap();
    let mut net = net0.clone();
    for _ in 0..steps {
        opt.step(&mut net, &mut g.clone());
    }
    (net, opt)
}

#[test]
fn momentum_and_adam_follow_their_formulas() {
    let (net0, mut g) = net_and_zero_gradients(2, 3, 2, 6);
    g.b2[0] = 0.5;
    g.w1[(1, 0)] = -2.0;

    // Momentum: v1 = g, w1 = w0 - lr g; v2 = mu g + g, w2 = w1 - lr (1 + mu) g.
    let cfg = OptimizerConfig {
        kind: OptimizerKind::Momentum,
        learning_rate: 0.1,
        momentum: 0.5,
        max_grad_norm: None,
        ..OptimizerConfig::paper()
    };
    let (net, _) = stepped(&net0, &g, cfg, 2);
    let want = net0.b2()[0] - 0.1 * 0.5 - 0.1 * 1.5 * 0.5;
    assert!((net.b2()[0] - want).abs() < 1e-6);
    assert_eq!(net.b2()[1], net0.b2()[1]);

    // Adam: the first bias-corrected step is lr * g / (|g| + eps) = lr * sign(g).
    let cfg = OptimizerConfig {
        kind: OptimizerKind::Adam,
        learning_rate: 0.01,
        max_grad_norm: None,
        ..OptimizerConfig::paper()
    };
    let (net, opt) = stepped(&net0, &g, cfg, 1);
    assert!((net.b2()[0] - (net0.b2()[0] - 0.01)).abs() < 1e-6);
    assert!((net.w1()[(1, 0)] - (net0.w1()[(1, 0)] + 0.01)).abs() < 1e-6);
    assert_eq!(net.w1()[(0, 0)], net0.w1()[(0, 0)]);
    assert_eq!(opt.steps(), 1);
}

#[test]
fn clipping_scales_the_gradient_to_the_maximum_norm() {
    let (net0, mut g) = net_and_zero_gradients(2, 2, 1, 7);
    g.b2[0] = 3.0;
    g.b1[1] = 4.0;
    let cfg = OptimizerConfig {
        learning_rate: 1.0,
        max_grad_norm: Some(1.0),
        ..OptimizerConfig::paper()
    };
    let mut net = net0.clone();
    Optimizer::new(cfg).unwrap().step(&mut net, &mut g);
    assert!((g.norm() - 1.0).abs() < 1e-6);
    assert!((net.b2()[0] - (net0.b2()[0] - 0.6)).abs() < 1e-6);
    assert!((net.b1()[1] - (net0.b1()[1] - 0.8)).abs() < 1e-6);
}

#[test]
fn parameters_round_trip_and_shapes_are_checked() {
    let shape = MlpShape::default();
    let net = Mlp::new(shape, &mut Pcg64::seed_from_u64(8)).unwrap();
    let rm = net.to_row_major();
    assert_eq!(
        rm.w1[1],
        net.w1()[(0, 1)],
        "row-major layout: w1[0][1] is the second value"
    );
    let back = Mlp::from_row_major(shape, &rm.w1, &rm.b1, &rm.w2, &rm.b2).unwrap();
    assert_eq!(back, net);
    let json = serde_json::to_string(&net).unwrap();
    assert_eq!(serde_json::from_str::<Mlp>(&json).unwrap(), net);

    assert!(Mlp::from_row_major(shape, &rm.w1[1..], &rm.b1, &rm.w2, &rm.b2).is_err());
    let mut bad_b1 = net.b1().clone();
    bad_b1[0] = Real::NAN;
    assert!(
        Mlp::from_parameters(net.w1().clone(), bad_b1, net.w2().clone(), net.b2().clone()).is_err()
    );
    let err = Mlp::from_parameters(
        net.w1().clone(),
        net.b2().clone(),
        net.w2().clone(),
        net.b2().clone(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("b1"), "{err}");
    let wrong_w2 = nalgebra::DMatrix::zeros(5, 15);
    assert!(
        Mlp::from_parameters(
            net.w1().clone(),
            net.b1().clone(),
            wrong_w2,
            net.b2().clone()
        )
        .is_err()
    );
}

#[test]
fn glorot_init_is_seeded_and_bounded() {
    let shape = MlpShape::default();
    let a = Mlp::new(shape, &mut Pcg64::seed_from_u64(9)).unwrap();
    let b = Mlp::new(shape, &mut Pcg64::seed_from_u64(9)).unwrap();
    let c = Mlp::new(shape, &mut Pcg64::seed_from_u64(10)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    let limit1 = (6.0 / 24.0 as Real).sqrt();
    let limit2 = (6.0 / 21.0 as Real).sqrt();
    assert!(a.w1().iter().all(|w| w.abs() <= limit1));
    assert!(a.w2().iter().all(|w| w.abs() <= limit2));
    assert!(a.b1().iter().chain(a.b2().iter()).all(|&b| b == 0.0));
    assert!(
        Mlp::new(
            MlpShape {
                inputs: 0,
                hidden: 1,
                outputs: 1
            },
            &mut Pcg64::seed_from_u64(0)
        )
        .is_err()
    );
}
