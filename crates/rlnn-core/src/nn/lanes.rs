//! Many networks of one shape trained in lockstep (issue 14): structure of arrays, one SIMD lane
//! per network, so that one vector instruction advances [`WIDTH`] agents.
//!
//! Every lane does exactly the arithmetic of [`Mlp`]'s own passes, in the same order, so lane k
//! of a group gives the bits of a single run of seed k (`tests/lanes.rs` checks it against
//! [`Mlp::backprop_with`] and the optimiser). The order is nalgebra's and matrixmultiply's:
//! - A product that nalgebra hands to matrixmultiply (all four of its dimensions above 5) sums
//!   from zero in blocks of [`PACKED_DEPTH`] terms, with fused multiply-adds when
//!   matrixmultiply picks its FMA kernel (`fused`, see [`packed_products_fuse`]).
//! - A smaller product (nalgebra's own loop) starts from its first term and adds one term at a
//!   time, unfused.
//! - A dot product (the hidden biases' gradient, gradient norms) keeps nalgebra's eight partial
//!   sums.
//!
//! These loops are hand-written, over plain arrays: nalgebra has no matrices of SIMD lanes whose
//! products keep its own summation order, which is what bit-identity needs.

use nalgebra::SimdPartialOrd;

use super::loss::TdLoss;
use super::mlp::{Mlp, MlpShape, sigmoid, wide_vectors};
use crate::Real;

/// Networks per chunk: one 256-bit vector of f32.
pub const WIDTH: usize = 8;

/// One value of every network of a chunk.
pub type Lanes = [Real; WIDTH];

/// matrixmultiply's depth block for f32 (`S_KC`): a longer sum restarts from zero every this
/// many terms, and the blocks' sums are added to the result in turn.
const PACKED_DEPTH: usize = 256;

/// Whether matrixmultiply's f32 products use fused multiply-adds on this CPU: its FMA kernel is
/// chosen on x86-64 CPUs with FMA and AVX2 (as here, at run time), and its NEON kernel fuses.
pub fn packed_products_fuse() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}

/// How one product's terms are summed (see the module docs).
#[derive(Clone, Copy, Debug)]
enum Sum {
    /// nalgebra's loop: the first term, then one term added at a time.
    Ordered,
    /// matrixmultiply: from zero, in blocks of [`PACKED_DEPTH`].
    Blocked { fused: bool },
}

/// The summation of nalgebra's `gemm` for an `nrows1 x ncols1` result of an `nrows2 x ncols2`
/// left operand: matrixmultiply when all four exceed 5 (nalgebra's `SMALL_DIM`).
fn product_sum([nrows1, ncols1, nrows2, ncols2]: [usize; 4], fused: bool) -> Sum {
    if nrows1 > 5 && ncols1 > 5 && nrows2 > 5 && ncols2 > 5 {
        Sum::Blocked { fused }
    } else {
        Sum::Ordered
    }
}

/// A network's sizes as the loops read them: [`PaperDims`] are known when compiled, so the
/// compiler unrolls the short loops over inputs, hidden units and actions whole and keeps their
/// sums in registers; [`AnyDims`] reads them at run time. Both do the same arithmetic.
trait Dims: Copy {
    fn shape(self) -> MlpShape;
}

/// The sizes of any shape, read at run time.
#[derive(Clone, Copy)]
struct AnyDims(MlpShape);

impl Dims for AnyDims {
    #[inline(always)]
    fn shape(self) -> MlpShape {
        self.0
    }
}

/// The paper's 8-16-5 (section 4.2, [`MlpShape::default`]), as constants.
#[derive(Clone, Copy)]
struct PaperDims;

const PAPER_SHAPE: MlpShape = MlpShape {
    inputs: 8,
    hidden: 16,
    outputs: 5,
};

impl Dims for PaperDims {
    #[inline(always)]
    fn shape(self) -> MlpShape {
        PAPER_SHAPE
    }
}

/// Runs `body` with the sizes of `shape`: constants for the paper's, run-time values otherwise.
macro_rules! with_dims {
    ($shape:expr, |$dims:ident| $body:expr) => {
        if $shape == PAPER_SHAPE {
            let $dims = PaperDims;
            $body
        } else {
            let $dims = AnyDims($shape);
            $body
        }
    };
}

#[inline(always)]
fn splat(x: Real) -> Lanes {
    [x; WIDTH]
}

#[inline(always)]
fn add(a: Lanes, b: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..WIDTH {
        r[l] = a[l] + b[l];
    }
    r
}

#[inline(always)]
fn sub(a: Lanes, b: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..WIDTH {
        r[l] = a[l] - b[l];
    }
    r
}

#[inline(always)]
fn mul(a: Lanes, b: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..WIDTH {
        r[l] = a[l] * b[l];
    }
    r
}

#[inline(always)]
fn mul_add(a: Lanes, b: Lanes, c: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..WIDTH {
        r[l] = a[l].mul_add(b[l], c[l]);
    }
    r
}

#[inline(always)]
fn select(mask: [bool; WIDTH], yes: Lanes, no: Lanes) -> Lanes {
    let mut r = no;
    for l in 0..WIDTH {
        if mask[l] {
            r[l] = yes[l];
        }
    }
    r
}

#[inline(always)]
fn sigmoids(z: Lanes) -> Lanes {
    let mut r = z;
    for v in &mut r {
        *v = sigmoid(*v);
    }
    r
}

/// `sum_k a_k * b_k` over `len >= 1` terms, summed as `sum` says; `term(k)` is called once for
/// each k, in order (callers may walk their rows with it).
#[inline(always)]
fn sum_products(sum: Sum, len: usize, mut term: impl FnMut(usize) -> (Lanes, Lanes)) -> Lanes {
    match sum {
        Sum::Ordered => {
            let (a, b) = term(0);
            let mut acc = mul(a, b);
            for k in 1..len {
                let (a, b) = term(k);
                acc = add(mul(a, b), acc);
            }
            acc
        }
        Sum::Blocked { fused } => {
            let mut total = splat(0.0);
            let mut start = 0;
            while start < len {
                let end = (start + PACKED_DEPTH).min(len);
                let mut acc = splat(0.0);
                for k in start..end {
                    let (a, b) = term(k);
                    acc = if fused {
                        mul_add(a, b, acc)
                    } else {
                        add(acc, mul(a, b))
                    };
                }
                total = add(acc, total);
                start = end;
            }
            total
        }
    }
}

/// `sum_k term(k)` as nalgebra's `dot` sums it: eight partial sums over whole groups of eight,
/// folded pairwise into the result, then the rest one at a time.
#[inline(always)]
fn dot_sum(len: usize, term: impl Fn(usize) -> Lanes) -> Lanes {
    let mut acc = [splat(0.0); 8];
    let mut i = 0;
    while len - i >= 8 {
        for (m, acc) in acc.iter_mut().enumerate() {
            *acc = add(*acc, term(i + m));
        }
        i += 8;
    }
    let mut res = splat(0.0);
    for m in 0..4 {
        res = add(res, add(acc[m], acc[m + 4]));
    }
    for k in i..len {
        res = add(res, term(k));
    }
    res
}

/// The parameters (or gradients) of [`WIDTH`] networks of one shape, lane-interleaved:
/// `w1[j * inputs + i]` is every network's `W1[j, i]`, `w2[a * hidden + j]` its `W2[a, j]`.
#[derive(Clone, Debug, PartialEq)]
pub struct LaneParams {
    shape: MlpShape,
    w1: Vec<Lanes>,
    b1: Vec<Lanes>,
    w2: Vec<Lanes>,
    b2: Vec<Lanes>,
}

impl LaneParams {
    /// All zeros.
    pub fn zeros(shape: MlpShape) -> Self {
        LaneParams {
            shape,
            w1: vec![splat(0.0); shape.hidden * shape.inputs],
            b1: vec![splat(0.0); shape.hidden],
            w2: vec![splat(0.0); shape.outputs * shape.hidden],
            b2: vec![splat(0.0); shape.outputs],
        }
    }

    /// Lane `lane` takes `net`'s parameters.
    ///
    /// # Panics
    /// If `net`'s shape is not this one's or `lane >= WIDTH`.
    pub fn load(&mut self, lane: usize, net: &Mlp) {
        assert_eq!(net.shape(), self.shape, "lane load: network shape differs");
        let MlpShape { inputs, hidden, .. } = self.shape;
        for j in 0..hidden {
            for i in 0..inputs {
                self.w1[j * inputs + i][lane] = net.w1[(j, i)];
            }
            self.b1[j][lane] = net.b1[j];
        }
        for a in 0..self.shape.outputs {
            for j in 0..hidden {
                self.w2[a * hidden + j][lane] = net.w2[(a, j)];
            }
            self.b2[a][lane] = net.b2[a];
        }
    }

    /// Lane `lane`'s parameters into `net`.
    ///
    /// # Panics
    /// If `net`'s shape is not this one's or `lane >= WIDTH`.
    pub fn store(&self, lane: usize, net: &mut Mlp) {
        assert_eq!(net.shape(), self.shape, "lane store: network shape differs");
        let MlpShape { inputs, hidden, .. } = self.shape;
        for j in 0..hidden {
            for i in 0..inputs {
                net.w1[(j, i)] = self.w1[j * inputs + i][lane];
            }
            net.b1[j] = self.b1[j][lane];
        }
        for a in 0..self.shape.outputs {
            for j in 0..hidden {
                net.w2[(a, j)] = self.w2[a * hidden + j][lane];
            }
            net.b2[a] = self.b2[a][lane];
        }
    }

    fn tensors_mut(&mut self) -> [&mut [Lanes]; 4] {
        [&mut self.w1, &mut self.b1, &mut self.w2, &mut self.b2]
    }

    fn tensors(&self) -> [&[Lanes]; 4] {
        [&self.w1, &self.b1, &self.w2, &self.b2]
    }

    /// Every lane's Q-values of its own observation, as [`Mlp::forward`] computes them:
    /// `x[i]` is input `i` of every lane, `q[a]` receives output `a`.
    #[allow(unsafe_code)] // AVX2 dispatch, see `wide_vectors`
    pub fn forward_one(&self, x: &[Lanes], q: &mut [Lanes]) {
        #[cfg(target_arch = "x86_64")]
        if wide_vectors() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.forward_one_avx2(x, q) };
        }
        self.forward_one_impl(x, q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_one_avx2(&self, x: &[Lanes], q: &mut [Lanes]) {
        self.forward_one_impl(x, q)
    }

    #[inline(always)]
    fn forward_one_impl(&self, x: &[Lanes], q: &mut [Lanes]) {
        with_dims!(self.shape, |dims| self.forward_one_sized(dims, x, q))
    }

    #[inline(always)]
    fn forward_one_sized(&self, dims: impl Dims, x: &[Lanes], q: &mut [Lanes]) {
        let MlpShape {
            inputs,
            hidden,
            outputs,
        } = dims.shape();
        let (x, q) = (&x[..inputs], &mut q[..outputs]);
        // Mlp::forward: q = b2, then each hidden unit's `h * W2[:, j]` added in turn; the
        // unit's input a dot product from zero (nalgebra's `tr_dot`).
        q.copy_from_slice(&self.b2);
        for j in 0..hidden {
            let w = &self.w1[j * inputs..(j + 1) * inputs];
            let mut z = splat(0.0);
            for (&w, &x) in w.iter().zip(x) {
                z = add(z, mul(w, x));
            }
            let h = sigmoids(add(z, self.b1[j]));
            for (a, q) in q.iter_mut().enumerate() {
                *q = add(mul(h, self.w2[a * hidden + j]), *q);
            }
        }
    }
}

/// One minibatch of every lane, lane-interleaved: `obs[b * inputs + i]` is input `i` of sample
/// `b` of every lane. Every lane has the same batch size.
#[derive(Clone, Debug, Default)]
pub struct LaneBatch {
    len: usize,
    inputs: usize,
    obs: Vec<Lanes>,
    next_obs: Vec<Lanes>,
    actions: Vec<[u32; WIDTH]>,
    rewards: Vec<Lanes>,
    terminals: Vec<[bool; WIDTH]>,
}

impl LaneBatch {
    /// Sizes the batch for `len` samples of `inputs` inputs, allocating only when that changes.
    /// Every lane in use is then loaded whole; what the others hold is computed on and not used.
    pub fn reset(&mut self, len: usize, inputs: usize) {
        if (len, inputs) == (self.len, self.inputs) {
            return;
        }
        self.len = len;
        self.inputs = inputs;
        for v in [&mut self.obs, &mut self.next_obs] {
            v.clear();
            v.resize(len * inputs, splat(0.0));
        }
        self.actions.clear();
        self.actions.resize(len, [0; WIDTH]);
        self.rewards.clear();
        self.rewards.resize(len, splat(0.0));
        self.terminals.clear();
        self.terminals.resize(len, [false; WIDTH]);
    }

    /// Sample `b` of lane `lane`: its observation, next observation, and its action, reward and
    /// terminal flag.
    ///
    /// # Panics
    /// If `b` is not below the batch's length or the observations' lengths are not its inputs.
    pub fn set(
        &mut self,
        lane: usize,
        b: usize,
        obs: &[Real],
        next_obs: &[Real],
        (action, reward, terminal): (usize, Real, bool),
    ) {
        let rows = b * self.inputs..(b + 1) * self.inputs;
        assert!(
            b < self.len && obs.len() == self.inputs && next_obs.len() == self.inputs,
            "lane batch: sample {b} or its lengths out of the batch's"
        );
        for ((x, y), (&o, &p)) in self.obs[rows.clone()]
            .iter_mut()
            .zip(&mut self.next_obs[rows])
            .zip(obs.iter().zip(next_obs))
        {
            x[lane] = o;
            y[lane] = p;
        }
        self.actions[b][lane] = action as u32;
        self.rewards[b][lane] = reward;
        self.terminals[b][lane] = terminal;
    }

    /// Lane `lane` takes one sample set: observations column-major `inputs x len` as in a
    /// `ReplayBatch`.
    ///
    /// # Panics
    /// If the lengths are not those of [`LaneBatch::reset`].
    pub fn load(
        &mut self,
        lane: usize,
        obs: &[Real],
        next_obs: &[Real],
        actions: &[usize],
        rewards: &[Real],
        terminals: &[bool],
    ) {
        let n = self.len * self.inputs;
        assert!(
            obs.len() == n && next_obs.len() == n && actions.len() == self.len,
            "lane batch: lengths differ from the batch's"
        );
        for (k, (&o, &p)) in obs.iter().zip(next_obs).enumerate() {
            self.obs[k][lane] = o;
            self.next_obs[k][lane] = p;
        }
        for b in 0..self.len {
            self.actions[b][lane] = actions[b] as u32;
            self.rewards[b][lane] = rewards[b];
            self.terminals[b][lane] = terminals[b];
        }
    }
}

/// The settings of one update, the same for every lane.
#[derive(Clone, Copy, Debug)]
pub struct LaneUpdate {
    /// The loss over the TD errors.
    pub loss: TdLoss,
    /// Discount of eq. 4.
    pub gamma: Real,
    /// A terminal transition's target is its reward alone.
    pub terminal_on_collision: bool,
    /// Gradient-norm clipping, if any.
    pub max_grad_norm: Option<Real>,
    /// This step's SGD step size.
    pub learning_rate: Real,
    /// matrixmultiply's products fuse ([`packed_products_fuse`]).
    pub fused: bool,
}

/// Buffers of [`lane_sgd_update`]; scratch only.
#[derive(Clone, Debug)]
pub struct LaneWork {
    h: Vec<Lanes>,
    q: Vec<Lanes>,
    d_out: Vec<Lanes>,
    d_h: Vec<Lanes>,
    targets: Vec<Lanes>,
    grads: LaneParams,
}

impl LaneWork {
    /// Buffers for `shape` (they grow to the batch on first use).
    pub fn new(shape: MlpShape) -> Self {
        LaneWork {
            h: Vec::new(),
            q: Vec::new(),
            d_out: Vec::new(),
            d_h: Vec::new(),
            targets: Vec::new(),
            grads: LaneParams::zeros(shape),
        }
    }
}

/// One Q-learning step of every lane of `net`, as `RlnnAgent::learn` makes it after its batch is
/// drawn: eq. 4's targets from `bootstrap` (`None`: `net` itself), the back-propagation of
/// [`Mlp::backprop_with`], then clipped SGD as [`super::Optimizer::step`] applies it. Returns
/// each lane's loss before the step.
#[allow(unsafe_code)] // AVX2 dispatch, see `wide_vectors`
pub fn lane_sgd_update(
    net: &mut LaneParams,
    bootstrap: Option<&LaneParams>,
    batch: &LaneBatch,
    rule: &LaneUpdate,
    work: &mut LaneWork,
) -> Lanes {
    assert!(batch.len > 0, "lane update: empty batch");
    assert_eq!(batch.inputs, net.shape.inputs, "lane update: inputs differ");
    let args = UpdateArgs {
        net,
        bootstrap,
        batch,
        rule,
        work,
    };
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { update_avx2(args) };
    }
    update_impl(args)
}

/// The arguments of [`lane_sgd_update`], passed on as one.
struct UpdateArgs<'a> {
    net: &'a mut LaneParams,
    bootstrap: Option<&'a LaneParams>,
    batch: &'a LaneBatch,
    rule: &'a LaneUpdate,
    work: &'a mut LaneWork,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn update_avx2(args: UpdateArgs<'_>) -> Lanes {
    update_impl(args)
}

#[inline(always)]
fn update_impl(args: UpdateArgs<'_>) -> Lanes {
    with_dims!(args.net.shape, |dims| update_sized(args, dims))
}

#[inline(always)]
fn update_sized(args: UpdateArgs<'_>, dims: impl Dims) -> Lanes {
    let UpdateArgs {
        net,
        bootstrap,
        batch,
        rule,
        work,
    } = args;
    let n = batch.len;
    let MlpShape {
        inputs,
        hidden,
        outputs,
    } = dims.shape();
    for (v, len) in [
        (&mut work.h, n * hidden),
        (&mut work.q, n * outputs),
        (&mut work.d_out, n * outputs),
        (&mut work.d_h, n * hidden),
        (&mut work.targets, n),
    ] {
        v.resize(len, splat(0.0));
    }

    // Eq. 4's targets (RlnnAgent::compute_targets): the max over the next Q-values, action by
    // action.
    forward_batch(
        dims,
        bootstrap.unwrap_or(net),
        &batch.next_obs,
        n,
        rule.fused,
        &mut work.h,
        &mut work.q,
    );
    let gamma = splat(rule.gamma);
    for b in 0..n {
        let q = &work.q[b * outputs..(b + 1) * outputs];
        let mut max = q[0];
        for q in &q[1..] {
            for l in 0..WIDTH {
                max[l] = max[l].simd_max(q[l]);
            }
        }
        let r = batch.rewards[b];
        let ends = batch.terminals[b].map(|t| t && rule.terminal_on_collision);
        work.targets[b] = select(ends, r, add(r, mul(gamma, max)));
    }

    // The forward pass of the batch, then Mlp::backprop_impl's output error.
    forward_batch(
        dims,
        net,
        &batch.obs,
        n,
        rule.fused,
        &mut work.h,
        &mut work.q,
    );
    let LaneWork {
        h,
        q,
        d_out,
        d_h,
        targets,
        grads,
    } = work;
    let inv_n = 1.0 / n as Real;
    let mut loss = splat(0.0);
    d_out.fill(splat(0.0));
    grads.b2.fill(splat(0.0));
    grads.w2.fill(splat(0.0));
    for b in 0..n {
        let actions = batch.actions[b];
        let mut d = splat(0.0);
        for l in 0..WIDTH {
            let e = q[b * outputs + actions[l] as usize][l] - targets[b][l];
            let (value, slope) = rule.loss.value_and_slope(e);
            loss[l] += value;
            d[l] = slope * inv_n;
        }
        let h_b = &h[b * hidden..(b + 1) * hidden];
        for a in 0..outputs {
            // The error in the lanes whose action is `a`, +0 in the others. The sums start at
            // +0 and so are never -0, and a hidden value is finite while the weights are: adding
            // +0 (times it) leaves a sum as it is, so whole vectors add where a select per
            // element did not vectorise (13% of an update's instructions).
            let taken = actions.map(|x| x as usize == a);
            let d_a = select(taken, d, splat(0.0));
            d_out[b * outputs + a] = d_a;
            grads.b2[a] = add(grads.b2[a], d_a);
            for (g, &h) in grads.w2[a * hidden..(a + 1) * hidden].iter_mut().zip(h_b) {
                *g = add(*g, mul(d_a, h));
            }
        }
    }

    // Hidden error D_h = (D_out W2) .* h (1 - h); db1 its column sums (a dot with ones).
    let d_h_sum = product_sum([n, hidden, n, outputs], rule.fused);
    for b in 0..n {
        let d_out_b = &d_out[b * outputs..(b + 1) * outputs];
        for j in 0..hidden {
            let v = sum_products(d_h_sum, outputs, |a| (d_out_b[a], net.w2[a * hidden + j]));
            let h = h[b * hidden + j];
            d_h[b * hidden + j] = mul(v, mul(h, sub(splat(1.0), h)));
        }
    }
    for j in 0..hidden {
        grads.b1[j] = dot_sum(n, |b| d_h[b * hidden + j]);
    }

    // dW1^T = X D_h.
    let w1_sum = product_sum([inputs, hidden, inputs, n], rule.fused);
    let (obs, d_h) = (&batch.obs[..n * inputs], &d_h[..n * hidden]);
    for (j, g_j) in grads.w1.chunks_exact_mut(inputs).enumerate().take(hidden) {
        for (i, g) in g_j.iter_mut().enumerate() {
            let mut rows = obs.chunks_exact(inputs).zip(d_h.chunks_exact(hidden));
            *g = sum_products(w1_sum, n, |_| {
                let (x_b, d_b) = rows.next().expect("n rows");
                (x_b[i], d_b[j])
            });
        }
    }
    let loss = mul(loss, splat(inv_n));

    // Optimizer::step, SGD: clip each lane's gradient to the norm, then step.
    if let Some(max) = rule.max_grad_norm {
        let norm = gradient_norm(dims, grads);
        let mut clipped = [false; WIDTH];
        let mut factor = splat(1.0);
        for l in 0..WIDTH {
            clipped[l] = norm[l].is_finite() && norm[l] > max;
            factor[l] = max / norm[l];
        }
        for g in grads.tensors_mut().into_iter().flatten() {
            *g = select(clipped, mul(*g, factor), *g);
        }
    }
    let lr = splat(rule.learning_rate);
    for (w, g) in net.tensors_mut().into_iter().zip(grads.tensors()) {
        for (w, &g) in w.iter_mut().zip(g) {
            *w = sub(*w, mul(lr, g));
        }
    }
    loss
}

/// Each lane's [`super::MlpGradients::norm`]: nalgebra's `norm_squared` of each tensor (a dot
/// per column of its column-major matrix, added in turn), summed, square-rooted.
#[inline(always)]
fn gradient_norm(dims: impl Dims, g: &LaneParams) -> Lanes {
    let MlpShape {
        inputs,
        hidden,
        outputs,
    } = dims.shape();
    let square = |v: Lanes| mul(v, v);
    let mut w1 = splat(0.0);
    for i in 0..inputs {
        w1 = add(w1, dot_sum(hidden, |j| square(g.w1[j * inputs + i])));
    }
    let b1 = add(splat(0.0), dot_sum(hidden, |j| square(g.b1[j])));
    let mut w2 = splat(0.0);
    for j in 0..hidden {
        w2 = add(w2, dot_sum(outputs, |a| square(g.w2[a * hidden + j])));
    }
    let b2 = add(splat(0.0), dot_sum(outputs, |a| square(g.b2[a])));
    let mut norm = add(add(add(w1, b1), w2), b2);
    for v in &mut norm {
        *v = v.sqrt();
    }
    norm
}

/// Mlp::forward_into_impl for every lane: `h[b * hidden + j]`, `q[b * outputs + a]`.
#[inline(always)]
fn forward_batch(
    dims: impl Dims,
    net: &LaneParams,
    x: &[Lanes],
    n: usize,
    fused: bool,
    h: &mut [Lanes],
    q: &mut [Lanes],
) {
    let MlpShape {
        inputs,
        hidden,
        outputs,
    } = dims.shape();
    // Rows walked as chunks of their exact lengths, so that the sums' indexing needs no
    // bounds checks (here and in dW1, indexing cost 16% of an update's instructions).
    let hidden_sum = product_sum([hidden, n, hidden, inputs], fused);
    let rows = x.chunks_exact(inputs).zip(h.chunks_exact_mut(hidden));
    for (x_b, h_b) in rows.take(n) {
        let units = net.w1.chunks_exact(inputs).zip(&net.b1).zip(h_b);
        for ((w, &b1), h) in units {
            let z = sum_products(hidden_sum, inputs, |i| (w[i], x_b[i]));
            *h = add(z, b1);
        }
    }
    // The sigmoids in a pass of their own: each is a long chain of dependent operations (the
    // exponential's polynomial, a division), and a loop of nothing but independent ones lets
    // the CPU overlap many, where after each unit's sum it overlapped few (the hidden layer was
    // half of an update's time, latency-bound).
    for h in &mut h[..n * hidden] {
        *h = sigmoids(*h);
    }
    let q_sum = product_sum([n, outputs, n, hidden], fused);
    let rows = h.chunks_exact(hidden).zip(q.chunks_exact_mut(outputs));
    for (h_b, q_b) in rows.take(n) {
        let actions = net.w2.chunks_exact(hidden).zip(&net.b2).zip(q_b);
        for ((w, &b2), q) in actions {
            let v = sum_products(q_sum, hidden, |j| (h_b[j], w[j]));
            *q = add(v, b2);
        }
    }
}
