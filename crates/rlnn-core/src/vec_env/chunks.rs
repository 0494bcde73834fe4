//! The worlds of a [`VecEnv`](super::VecEnv), in chunks of consecutive worlds stepped by the calling thread and a
//! few spinning threads together (see `spin_pool`).
//!
//! Each call hands every pool thread one job and works itself: every thread claims chunks
//! from its own starting point onwards, so with all threads running each keeps stepping the same
//! worlds (they stay in its core's cache), and a thread that starts late, or never gets a core
//! while the machine is busy, finds its chunks already taken by the others. The caller waits only
//! for chunks that another thread is stepping at that moment, never for a thread to wake up (a
//! wake-up can cost as much as stepping dozens of worlds; docs/BENCHMARKS.md).
//!
//! Each chunk also copies out its worlds' observations, poses and step counts as it steps them,
//! so the caller gathers them from a few buffers instead of from every world's memory.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::{Outcomes, Readings};
use crate::Real;
use crate::env::{Env, Move};

use super::spin_pool::SpinPool;

/// Below this many worlds everything runs on the calling thread: a few worlds step faster than a
/// job reaches another core.
const PARALLEL_MIN_WORLDS: usize = 16;

/// Chunks per thread: enough for a late thread's share to be taken over in small pieces.
const CHUNKS_PER_THREAD: usize = 4;

/// How long the caller spins for chunks in progress before it yields its core between checks.
const SPIN_LIMIT: Duration = Duration::from_micros(200);

/// What one call does to every world.
pub(super) enum Op {
    /// Step world `i` driving `moves[i]`, or reset it (no reseed) where `reset[i]`.
    Step {
        moves: Vec<Move>,
        reset: Option<Vec<bool>>,
    },
    /// Reset world `i` where `mask[i]` (all without a mask), reseeded with `seeds[i]` if given.
    Reset {
        seeds: Option<Vec<u64>>,
        mask: Option<Vec<bool>>,
    },
}

/// What a step did to one world (zeros for a reset).
#[derive(Clone, Copy, Default)]
struct Outcome {
    reward: Real,
    collided: bool,
    terminated: bool,
    truncated: bool,
}

impl Op {
    fn apply(&self, i: usize, env: &mut Env) -> Outcome {
        match self {
            Op::Step { moves, reset } => {
                if reset.as_ref().is_some_and(|m| m[i]) {
                    env.reset(None);
                    Outcome::default()
                } else {
                    let (_, out) = env.step_move(moves[i]);
                    Outcome {
                        reward: out.reward,
                        collided: out.collided,
                        terminated: out.terminated,
                        truncated: out.truncated,
                    }
                }
            }
            Op::Reset { seeds, mask } => {
                if mask.as_ref().is_none_or(|m| m[i]) {
                    env.reset(seeds.as_ref().map(|s| s[i]));
                }
                Outcome::default()
            }
        }
    }
}

/// Consecutive worlds from index `start`, and what they read after the last operation.
struct Chunk {
    start: usize,
    envs: Vec<Env>,
    outcomes: Vec<Outcome>,
    readings: Readings,
}

impl Chunk {
    fn new(start: usize, envs: Vec<Env>) -> Chunk {
        let mut chunk = Chunk {
            start,
            outcomes: vec![Outcome::default(); envs.len()],
            readings: Readings::default(),
            envs,
        };
        chunk.copy_out();
        chunk
    }

    fn run(&mut self, op: &Op) {
        self.outcomes.clear();
        self.readings.clear();
        // Each world's readings are copied while its memory is still in cache from the step.
        for (k, env) in self.envs.iter_mut().enumerate() {
            self.outcomes.push(op.apply(self.start + k, env));
            self.readings.record(env);
        }
    }

    fn copy_out(&mut self) {
        self.readings.clear();
        for env in &self.envs {
            self.readings.record(env);
        }
    }
}

impl Readings {
    fn clear(&mut self) {
        self.obs.clear();
        self.poses.clear();
        self.steps.clear();
        self.goals.clear();
        self.goal_distances.clear();
    }

    fn record(&mut self, env: &Env) {
        self.obs.extend_from_slice(env.observation());
        let p = env.pose();
        self.poses.extend_from_slice(&[p.x, p.y, p.theta]);
        self.steps.push(env.steps());
        // Not `env.episode()`, which would search the episode's shortest path.
        if let (Some((_, goal)), Some(distance)) =
            (env.episode_start_and_goal(), env.goal_distance())
        {
            self.goals.extend_from_slice(&goal);
            self.goal_distances.push(distance);
        }
    }

    fn extend(&mut self, other: &Readings) {
        self.obs.extend_from_slice(&other.obs);
        self.poses.extend_from_slice(&other.poses);
        self.steps.extend_from_slice(&other.steps);
        self.goals.extend_from_slice(&other.goals);
        self.goal_distances.extend_from_slice(&other.goal_distances);
    }
}

type Chunks = Arc<[Mutex<Chunk>]>;

/// A chunk's lock; a panic while stepping it poisons it, and the panic itself is re-raised.
fn lock(chunk: &Mutex<Chunk>) -> MutexGuard<'_, Chunk> {
    chunk
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// One call shared by the threads: the operation, which chunks are taken, how many are done.
struct Call {
    op: Op,
    chunks: Chunks,
    claimed: Box<[AtomicBool]>,
    done: AtomicUsize,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

impl Call {
    /// Claim and step every chunk not yet taken, from chunk `first` on, wrapping around.
    fn work(&self, first: usize) {
        let n = self.claimed.len();
        for j in 0..n {
            let k = (first + j) % n;
            if self.claimed[k].swap(true, Ordering::AcqRel) {
                continue;
            }
            let stepped = catch_unwind(AssertUnwindSafe(|| lock(&self.chunks[k]).run(&self.op)));
            if let Err(panic) = stepped {
                let mut first_panic = self.panic.lock().unwrap_or_else(|p| p.into_inner());
                first_panic.get_or_insert(panic);
            }
            self.done.fetch_add(1, Ordering::Release);
        }
    }
}

/// `n` worlds in chunks of consecutive indices.
pub(super) struct Worlds {
    chunks: Chunks,
    starts: Vec<usize>,
    len: usize,
}

impl Worlds {
    /// The worlds `envs`, in one chunk if there are few, else in a few chunks per core.
    pub(super) fn new(mut envs: Vec<Env>) -> Worlds {
        let len = envs.len();
        let count = match SpinPool::global() {
            Some(pool) if len >= PARALLEL_MIN_WORLDS => {
                ((pool.threads() + 1) * CHUNKS_PER_THREAD).min(len)
            }
            _ => 1,
        };
        let size = len.div_ceil(count.max(1));
        let mut chunks = Vec::with_capacity(count);
        let mut starts = Vec::with_capacity(count);
        let mut start = 0;
        while !envs.is_empty() {
            let rest = envs.split_off(size.min(envs.len()));
            let chunk = std::mem::replace(&mut envs, rest);
            starts.push(start);
            start += chunk.len();
            chunks.push(Mutex::new(Chunk::new(*starts.last().unwrap(), chunk)));
        }
        Worlds {
            chunks: chunks.into(),
            starts,
            len,
        }
    }

    /// `f` on world `i`, or None if there is no world `i`.
    pub(super) fn with_world<R>(&self, i: usize, f: impl FnOnce(&mut Env) -> R) -> Option<R> {
        let k = self.starts.iter().rposition(|&s| s <= i)?;
        lock(&self.chunks[k])
            .envs
            .get_mut(i - self.starts[k])
            .map(f)
    }

    /// Apply `op` to every world, the chunks in parallel. A panic in any chunk is re-raised here
    /// once every chunk is done.
    pub(super) fn apply(&mut self, op: Op) {
        let n = self.chunks.len();
        let Some(pool) = SpinPool::global().filter(|_| n > 1) else {
            for chunk in self.chunks.iter() {
                lock(chunk).run(&op);
            }
            return;
        };
        let call = Arc::new(Call {
            op,
            chunks: Arc::clone(&self.chunks),
            claimed: (0..n).map(|_| AtomicBool::new(false)).collect(),
            done: AtomicUsize::new(0),
            panic: Mutex::new(None),
        });
        let threads = pool.threads() + 1;
        for t in 1..threads {
            let call = Arc::clone(&call);
            pool.submit(t - 1, move || call.work(t * n / threads));
        }
        call.work(0);
        // What is left is being stepped right now by a thread that has a core.
        let started = Instant::now();
        while call.done.load(Ordering::Acquire) < n {
            if started.elapsed() < SPIN_LIMIT {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let panic = call.panic.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(panic) = panic {
            resume_unwind(panic);
        }
    }

    /// The outcomes of the last operation and every world's readings, in world order.
    pub(super) fn gather(&self, obs_len: usize) -> (Outcomes, Readings) {
        let mut outcomes = Outcomes {
            rewards: Vec::with_capacity(self.len),
            collided: Vec::with_capacity(self.len),
            terminated: Vec::with_capacity(self.len),
            truncated: Vec::with_capacity(self.len),
        };
        let mut readings = Readings {
            obs: Vec::with_capacity(self.len * obs_len),
            poses: Vec::with_capacity(self.len * 3),
            steps: Vec::with_capacity(self.len),
            goals: Vec::new(),
            goal_distances: Vec::new(),
        };
        for chunk in self.chunks.iter() {
            let chunk = lock(chunk);
            for o in &chunk.outcomes {
                outcomes.rewards.push(o.reward);
                outcomes.collided.push(o.collided);
                outcomes.terminated.push(o.terminated);
                outcomes.truncated.push(o.truncated);
            }
            readings.extend(&chunk.readings);
        }
        (outcomes, readings)
    }
}
