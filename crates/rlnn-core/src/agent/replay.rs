//! Experience replay (section 3.1: "we record our experiences and at each iteration retrain on
//! them"): a ring buffer of transitions and minibatches that always contain the newest one.

use rand::Rng;
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Deserialize, Serialize, Serializer};

use crate::{Error, Real, Result};

/// One stored transition, borrowed from a [`ReplayBuffer`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<'a> {
    /// Observation the action was taken in.
    pub obs: &'a [Real],
    /// Action taken.
    pub action: usize,
    /// Reward received.
    pub reward: Real,
    /// Observation after the action.
    pub next_obs: &'a [Real],
    /// Whether the transition ended in a collision (or another terminal event).
    pub terminal: bool,
}

impl<'a> Transition<'a> {
    /// The transition from `obs` by `action` to `next_obs`.
    pub fn new(
        obs: &'a [Real],
        action: usize,
        reward: Real,
        next_obs: &'a [Real],
        terminal: bool,
    ) -> Self {
        Transition {
            obs,
            action,
            reward,
            next_obs,
            terminal,
        }
    }
}

/// A fixed-capacity ring buffer of transitions in flat storage.
///
/// Each transition is one row `[obs, next_obs]` of `2 * obs_dim` values beside one outcome
/// (action, reward, terminal): a minibatch is drawn at random from a buffer far larger than the
/// CPU's caches, and this layout makes a drawn transition two cache lines (the paper's 8
/// readings make a row of 64 bytes, and the rows start on a line) instead of the six that one
/// array per field costs (with the touch-first pass of
/// [`ReplayBuffer::gather`]; the measured effect is in docs/BENCHMARKS.md). Once full, a push
/// overwrites the oldest transition.
///
/// Serialised as one array per field (obs, next_obs, actions, rewards, terminals), the format
/// checkpoints have always had.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "ReplayBufferState")]
pub struct ReplayBuffer {
    obs_dim: usize,
    capacity: usize,
    /// Slot the next push writes.
    next: usize,
    /// Transition `i` is `rows[i*2d..(i+1)*2d]`: its observation, then its next observation.
    rows: LineAligned,
    outcomes: Vec<Outcome>,
    /// Stored transitions that are terminal (collisions).
    terminals: usize,
}

/// What followed a stored transition's action: 16 bytes, so at the allocator's 16-byte alignment
/// one never straddles two cache lines.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Outcome {
    action: usize,
    reward: Real,
    terminal: bool,
}

/// The serialised form of a [`ReplayBuffer`], checked on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReplayBufferState {
    obs_dim: usize,
    capacity: usize,
    next: usize,
    obs: Vec<Real>,
    next_obs: Vec<Real>,
    actions: Vec<usize>,
    rewards: Vec<Real>,
    terminals: Vec<bool>,
}

impl TryFrom<ReplayBufferState> for ReplayBuffer {
    type Error = Error;

    fn try_from(s: ReplayBufferState) -> Result<Self> {
        let len = s.actions.len();
        let consistent = s.obs_dim > 0
            && s.capacity > 0
            && len <= s.capacity
            && s.rewards.len() == len
            && s.terminals.len() == len
            && s.obs.len() == len * s.obs_dim
            && s.next_obs.len() == len * s.obs_dim
            && (if len < s.capacity {
                s.next == len
            } else {
                s.next < s.capacity
            });
        if !consistent {
            return Err(Error::InvalidArgument(format!(
                "replay buffer state is inconsistent: obs_dim {}, capacity {}, next {}, {} actions, {} rewards, \
                 {} terminal flags, {} obs values, {} next_obs values",
                s.obs_dim,
                s.capacity,
                s.next,
                len,
                s.rewards.len(),
                s.terminals.len(),
                s.obs.len(),
                s.next_obs.len()
            )));
        }
        let mut buffer = ReplayBuffer::new(s.obs_dim, s.capacity)?;
        let d = s.obs_dim;
        for (i, ((&action, &reward), &terminal)) in s
            .actions
            .iter()
            .zip(&s.rewards)
            .zip(&s.terminals)
            .enumerate()
        {
            let (obs, next_obs) = (&s.obs[i * d..(i + 1) * d], &s.next_obs[i * d..(i + 1) * d]);
            buffer.push(Transition {
                obs,
                action,
                reward,
                next_obs,
                terminal,
            });
        }
        buffer.next = s.next;
        Ok(buffer)
    }
}

impl Serialize for ReplayBuffer {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        let d = self.obs_dim;
        let rows = || self.rows.as_slice().chunks_exact(2 * d);
        let len = self.len();
        let mut state = serializer.serialize_struct("ReplayBufferState", 8)?;
        state.serialize_field("obs_dim", &self.obs_dim)?;
        state.serialize_field("capacity", &self.capacity)?;
        state.serialize_field("next", &self.next)?;
        state.serialize_field("obs", &Seq(len * d, || rows().flat_map(|r| &r[..d])))?;
        state.serialize_field("next_obs", &Seq(len * d, || rows().flat_map(|r| &r[d..])))?;
        let outcomes = || self.outcomes.iter();
        state.serialize_field("actions", &Seq(len, || outcomes().map(|o| o.action)))?;
        state.serialize_field("rewards", &Seq(len, || outcomes().map(|o| o.reward)))?;
        state.serialize_field("terminals", &Seq(len, || outcomes().map(|o| o.terminal)))?;
        state.end()
    }
}

/// A sequence of `.0` values made by `.1`, serialised without collecting it first.
struct Seq<F>(usize, F);

impl<T, I, F> Serialize for Seq<F>
where
    T: Serialize,
    I: Iterator<Item = T>,
    F: Fn() -> I,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(self.0))?;
        for value in (self.1)() {
            seq.serialize_element(&value)?;
        }
        seq.end()
    }
}

/// A gathered minibatch, reused from update to update (no allocation once sized).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayBatch {
    /// Buffer indices of the transitions (each in the buffer it was drawn from); `indices[0]`
    /// is the newest.
    pub indices: Vec<usize>,
    /// Observations, column-major obs_dim x batch.
    pub obs: Vec<Real>,
    /// Next observations, column-major obs_dim x batch.
    pub next_obs: Vec<Real>,
    /// Actions taken.
    pub actions: Vec<usize>,
    /// Rewards.
    pub rewards: Vec<Real>,
    /// Terminal flags.
    pub terminals: Vec<bool>,
}

impl ReplayBatch {
    /// Number of transitions in the batch.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions of `obs_dim`-value observations; storage is
    /// reserved up front so pushes never allocate.
    pub fn new(obs_dim: usize, capacity: usize) -> Result<Self> {
        if obs_dim == 0 {
            return Err(Error::InvalidArgument(
                "replay buffer: observations must have at least one value".into(),
            ));
        }
        if capacity == 0 {
            return Err(Error::InvalidArgument(
                "replay buffer: capacity must be at least 1".into(),
            ));
        }
        let mut buffer = ReplayBuffer {
            obs_dim,
            capacity,
            next: 0,
            rows: LineAligned::default(),
            outcomes: Vec::new(),
            terminals: 0,
        };
        buffer.reserve_all()?;
        Ok(buffer)
    }

    /// Reserve room for `capacity` transitions, so pushes never allocate; a capacity too large
    /// for memory is an error, not an abort.
    fn reserve_all(&mut self) -> Result<()> {
        let missing = self.capacity - self.outcomes.len();
        let too_big = || {
            Error::InvalidArgument(format!(
                "replay buffer: cannot allocate {} transitions of {} values; lower the replay capacity",
                self.capacity, self.obs_dim
            ))
        };
        let values = missing.checked_mul(2 * self.obs_dim).ok_or_else(too_big)?;
        let ok =
            self.rows.try_reserve_exact(values) && self.outcomes.try_reserve_exact(missing).is_ok();
        if ok { Ok(()) } else { Err(too_big()) }
    }

    /// Whether every stored action is below `actions` (a checkpoint's buffer must fit its network).
    pub fn actions_below(&self, actions: usize) -> bool {
        self.outcomes.iter().all(|o| o.action < actions)
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.outcomes.len()
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.outcomes.is_empty()
    }

    /// Stored transitions that are terminal (collisions).
    pub fn terminal_count(&self) -> usize {
        self.terminals
    }

    /// Maximum number of transitions kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Values per observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Index of the most recently pushed transition, if any.
    pub fn newest_index(&self) -> Option<usize> {
        (!self.is_empty()).then(|| (self.next + self.capacity - 1) % self.capacity)
    }

    /// Stores a transition, overwriting the oldest once full.
    ///
    /// # Panics
    /// If an observation does not have `obs_dim` values.
    pub fn push(&mut self, t: Transition<'_>) {
        let d = self.obs_dim;
        assert_eq!(
            t.obs.len(),
            d,
            "replay push: observation has {} values, expected {d}",
            t.obs.len()
        );
        assert_eq!(
            t.next_obs.len(),
            d,
            "replay push: next observation has {} values, expected {d}",
            t.next_obs.len()
        );
        let outcome = Outcome {
            action: t.action,
            reward: t.reward,
            terminal: t.terminal,
        };
        if self.len() < self.capacity {
            self.rows.extend_from_slice(t.obs);
            self.rows.extend_from_slice(t.next_obs);
            self.outcomes.push(outcome);
            self.terminals += usize::from(t.terminal);
        } else {
            let i = self.next;
            let row = &mut self.rows.as_mut_slice()[i * 2 * d..(i + 1) * 2 * d];
            row[..d].copy_from_slice(t.obs);
            row[d..].copy_from_slice(t.next_obs);
            self.terminals -= usize::from(self.outcomes[i].terminal);
            self.terminals += usize::from(t.terminal);
            self.outcomes[i] = outcome;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// The transition at buffer index `i` (`i < len`; not in age order once wrapped).
    ///
    /// # Panics
    /// If `i >= len`.
    pub fn get(&self, i: usize) -> Transition<'_> {
        let d = self.obs_dim;
        let (obs, next_obs) = self.rows.as_slice()[i * 2 * d..(i + 1) * 2 * d].split_at(d);
        let outcome = self.outcomes[i];
        Transition {
            obs,
            action: outcome.action,
            reward: outcome.reward,
            next_obs,
            terminal: outcome.terminal,
        }
    }

    /// Indices of a minibatch of `min(batch_size, len)` transitions into `out` (cleared first).
    ///
    /// The newest transition is always first: the network trains after every action on it plus
    /// replayed experience (sections 3.1, 4.2). While `len <= batch_size` the batch is every
    /// stored transition (newest first, then in buffer order) and `rng` is not used. Otherwise
    /// the other `batch_size - 1` are drawn uniformly with replacement from the `len - 1` older
    /// transitions (one draw each).
    pub fn sample_indices<R: Rng + ?Sized>(
        &self,
        batch_size: usize,
        rng: &mut R,
        out: &mut Vec<usize>,
    ) {
        out.clear();
        let Some(newest) = self.newest_index() else {
            return;
        };
        if batch_size == 0 {
            return;
        }
        out.push(newest);
        let len = self.len();
        if len <= batch_size {
            out.extend((0..len).filter(|&i| i != newest));
        } else {
            for _ in 1..batch_size {
                let r = rng.random_range(0..len - 1);
                out.push(if r >= newest { r + 1 } else { r });
            }
        }
    }

    /// Samples a minibatch as [`ReplayBuffer::sample_indices`] does and gathers it into `batch`.
    pub fn sample_into<R: Rng + ?Sized>(
        &self,
        batch_size: usize,
        rng: &mut R,
        batch: &mut ReplayBatch,
    ) {
        let mut indices = std::mem::take(&mut batch.indices);
        self.sample_indices(batch_size, rng, &mut indices);
        batch.indices = indices;
        self.gather(batch);
    }

    /// Appends `count` transitions drawn uniformly with replacement (one draw each) to `batch`,
    /// after what it holds; their `indices` are this buffer's. Nothing is drawn from an empty
    /// buffer. The RLNN agent fills a reserved share of its minibatch this way from its
    /// collision memory.
    pub fn append_sample<R: Rng + ?Sized>(
        &self,
        count: usize,
        rng: &mut R,
        batch: &mut ReplayBatch,
    ) {
        let start = batch.indices.len();
        self.append_indices(count, rng, &mut batch.indices);
        let d = self.obs_dim;
        for &i in &batch.indices[start..] {
            let (o, next_o) = self.rows.as_slice()[i * 2 * d..(i + 1) * 2 * d].split_at(d);
            let outcome = self.outcomes[i];
            batch.obs.extend_from_slice(o);
            batch.next_obs.extend_from_slice(next_o);
            batch.actions.push(outcome.action);
            batch.rewards.push(outcome.reward);
            batch.terminals.push(outcome.terminal);
        }
    }

    /// The indices [`ReplayBuffer::append_sample`] draws, with the same draws of `rng`,
    /// appended to `out`; nothing is gathered.
    pub fn append_indices<R: Rng + ?Sized>(&self, count: usize, rng: &mut R, out: &mut Vec<usize>) {
        if self.is_empty() {
            return;
        }
        for _ in 0..count {
            out.push(rng.random_range(0..self.len()));
        }
    }

    /// Fills `batch`'s data from its `indices`.
    ///
    /// # Panics
    /// If an index is out of range.
    pub fn gather(&self, batch: &mut ReplayBatch) {
        let d = self.obs_dim;
        let ReplayBatch {
            indices,
            obs,
            next_obs,
            actions,
            rewards,
            terminals,
        } = batch;
        obs.clear();
        next_obs.clear();
        actions.clear();
        rewards.clear();
        terminals.clear();
        // Touch every drawn transition first. These loads do not wait on each other, so the
        // CPU fetches all the rows from memory at once; the copies below then hit the cache
        // instead of stalling on one miss after another.
        let mut touched = 0.0;
        let rows = self.rows.as_slice();
        for &i in indices.iter() {
            touched += rows[i * 2 * d] + rows[(i + 1) * 2 * d - 1] + self.outcomes[i].reward;
        }
        std::hint::black_box(touched);
        for &i in indices.iter() {
            let (o, next_o) = self.rows.as_slice()[i * 2 * d..(i + 1) * 2 * d].split_at(d);
            obs.extend_from_slice(o);
            next_obs.extend_from_slice(next_o);
            let outcome = self.outcomes[i];
            actions.push(outcome.action);
            rewards.push(outcome.reward);
            terminals.push(outcome.terminal);
        }
    }
}

/// Values in whole cache lines, so that the first starts on a line: the replay rows' storage.
#[derive(Clone, Debug, Default)]
struct LineAligned {
    lines: Vec<Line>,
    /// Values in use, from the first line's start; the rest of the last line is zeros.
    len: usize,
}

/// One cache line of values.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Line([Real; LINE]);

/// Values in a [`Line`].
const LINE: usize = 64 / std::mem::size_of::<Real>();

impl LineAligned {
    #[allow(unsafe_code)] // a view of whole lines as their values
    fn as_slice(&self) -> &[Real] {
        // SAFETY: a `Line` is `LINE` values with no padding (`repr(C)`, its size is its
        // alignment), so `lines` is `lines.len() * LINE` initialised values in a row, and `len`
        // never exceeds that.
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr().cast(), self.len) }
    }

    #[allow(unsafe_code)] // as `as_slice`
    fn as_mut_slice(&mut self) -> &mut [Real] {
        // SAFETY: as in `as_slice`; the borrow of `self` is unique.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr().cast(), self.len) }
    }

    /// Room for `values` more values without allocating; false if memory is short.
    fn try_reserve_exact(&mut self, values: usize) -> bool {
        let lines = (self.len + values).div_ceil(LINE);
        let more = lines.saturating_sub(self.lines.len());
        self.lines.try_reserve_exact(more).is_ok()
    }

    fn extend_from_slice(&mut self, values: &[Real]) {
        let len = self.len + values.len();
        self.lines.resize(len.div_ceil(LINE), Line([0.0; LINE]));
        let start = self.len;
        self.len = len;
        self.as_mut_slice()[start..].copy_from_slice(values);
    }
}

impl PartialEq for LineAligned {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}
