//! Every random stream of the crate, derived from one seed in one place: each stream's id, and
//! the SplitMix64 finaliser that turns a seed and an id into the stream's own seed.
//!
//! A run's seed gives the learner's, the env's and the per-epoch maps' streams; the env's seed
//! gives its robots' sensor noise, its movers' random walks and a goal task's goals and starts.
//! Ids never change meaning: adding a stream takes a new id, so that every other stream draws
//! as before.

/// The learner's stream of a run: network initialisation, exploration, replay sampling.
pub const AGENT_STREAM: u64 = 1;
/// The env's stream of a run: the seed of its sensor noise and movers.
pub const ENV_STREAM: u64 = 2;
/// The stream of a run's per-epoch maps (`random_map_each_epoch`).
pub const MAP_STREAM: u64 = 3;
/// The movers' stream of an env seed (random-walk headings), apart from the sensor noise so that
/// adding a mover never changes the noise; mover `k` draws from stream `k` of it, so that its
/// walk is its own whatever the others do.
pub const MOVER_STREAM: u64 = 4;
/// The goals' stream of an env seed (a goal task's sampled goals, or its pick among the map's).
pub const GOAL_STREAM: u64 = 5;
/// The starts' stream of an env seed (a goal task's sampled starts).
pub const START_STREAM: u64 = 6;
/// With independent learners, robot `k >= 1`'s learner takes stream
/// `ROBOT_AGENT_STREAM_BASE + k` of the run seed (robot 0's is [`AGENT_STREAM`], as in a
/// one-robot run).
pub const ROBOT_AGENT_STREAM_BASE: u64 = 1 << 16;
/// Robot `k >= 1`'s sensor noise takes stream `ROBOT_NOISE_STREAM_BASE + k` of the env seed
/// (robot 0 takes the seed itself, as a one-robot env does).
pub const ROBOT_NOISE_STREAM_BASE: u64 = 1 << 16;

/// Independent seeds for the run's random streams, derived from the run seed so that changing
/// one stream's use never shifts another's (SplitMix64 finaliser of seed and stream id).
pub fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of robot `k`'s learner in a run seeded `run_seed`.
pub fn robot_agent_seed(run_seed: u64, k: usize) -> u64 {
    if k == 0 {
        stream_seed(run_seed, AGENT_STREAM)
    } else {
        stream_seed(run_seed, ROBOT_AGENT_STREAM_BASE + k as u64)
    }
}

/// The seed of robot `k`'s sensor noise in an env seeded `env_seed`.
pub fn robot_noise_seed(env_seed: u64, k: usize) -> u64 {
    if k == 0 {
        env_seed
    } else {
        stream_seed(env_seed, ROBOT_NOISE_STREAM_BASE + k as u64)
    }
}
