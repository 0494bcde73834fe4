//! [`VecEnv`]: `n` worlds of one map and settings, stepped together in one call.
//!
//! The worlds are kept in chunks of consecutive indices; a call steps the chunks on the calling
//! thread and a few spinning threads together (`chunks`, `spin_pool`), and each chunk copies out
//! its worlds' readings as it steps them. World `i` behaves exactly as an [`Env`] seeded `seed + i`
//! given the same actions: which thread steps it changes nothing.
//!
//! Under a goal task ([`VecEnv::with_task`]) every world runs its own episodes, as an
//! [`Env::with_task`] does; a world whose episode ended goes on until it is reset.

mod chunks;
mod spin_pool;

use crate::env::{Action, ActionSpace, Env, EnvConfig, Move};
use crate::observation::ObservationLayout;
use crate::task::TaskConfig;
use crate::world::Map;
use crate::{Error, Real, Result};

use chunks::{Op, Worlds};

/// What the last [`VecEnv::step`] did to each world, in world order (zeros and `false` for the
/// worlds it reset, and after a [`VecEnv::reset`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcomes {
    /// Reward of each world's step.
    pub rewards: Vec<Real>,
    /// Whether each world's move was refused by a collision.
    pub collided: Vec<bool>,
    /// Whether each world's episode ended (with `on_collision = "end-episode"`, or a goal task's
    /// goal reached).
    pub terminated: Vec<bool>,
    /// Whether each world's goal-task episode ran `task.max_steps` steps without ending (never
    /// under the wander task).
    pub truncated: Vec<bool>,
}

/// What every world reads now, in world order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Readings {
    /// Observations, `observation_len()` values per world.
    pub obs: Vec<Real>,
    /// Poses, `x, y, theta` per world.
    pub poses: Vec<Real>,
    /// Steps since each world's last reset.
    pub steps: Vec<u64>,
    /// Under a goal task, each world's goal, `x, y` per world; empty under the wander task.
    pub goals: Vec<Real>,
    /// Under a goal task, each robot centre's distance to its goal in metres; empty under the
    /// wander task.
    pub goal_distances: Vec<Real>,
}

/// `n` worlds of the same map and settings, stepped and reset together, the work spread over
/// cores. Built already reset, world `i` seeded `seed + i`.
pub struct VecEnv {
    worlds: Worlds,
    len: usize,
    obs_len: usize,
    config: EnvConfig,
    actions: ActionSpace,
    task: TaskConfig,
    layout: ObservationLayout,
}

impl VecEnv {
    /// The most worlds a `VecEnv` holds. A world takes about 21 KiB on the paper map, so this is
    /// about 1.4 GiB; without a cap, a request for 10^12 worlds was killed by the kernel for
    /// want of memory.
    pub const MAX_WORLDS: usize = 65_536;

    /// `n` worlds (1 to [`VecEnv::MAX_WORLDS`]) of `map` with `config`, world `i` reset with seed
    /// `seed + i` (wrapping).
    pub fn new(map: &Map, config: &EnvConfig, n: usize, seed: u64) -> Result<VecEnv> {
        VecEnv::with_task(map, config, &TaskConfig::default(), n, seed)
    }

    /// [`VecEnv::new`] with a task: world `i` is an [`Env::with_task`] reset with seed
    /// `seed + i`, so under a goal task each world draws its own goals.
    pub fn with_task(
        map: &Map,
        config: &EnvConfig,
        task: &TaskConfig,
        n: usize,
        seed: u64,
    ) -> Result<VecEnv> {
        if n == 0 || n > Self::MAX_WORLDS {
            return Err(Error::InvalidArgument(format!(
                "a VecEnv needs at least 1 world and at most {}, got n = {n}",
                Self::MAX_WORLDS
            )));
        }
        // Built one after the other on one thread, so each chunk's worlds lie together in
        // memory: built in parallel, neighbouring worlds of different chunks shared cache lines
        // and stepping them on several cores scaled poorly.
        let envs = (0..n as u64)
            .map(|i| {
                let mut env = Env::with_task(map, config, task)?;
                env.reset(Some(seed.wrapping_add(i)));
                Ok(env)
            })
            .collect::<Result<Vec<Env>>>()?;
        let obs_len = envs[0].observation_len();
        let config = envs[0].config().clone();
        let actions = envs[0].actions().clone();
        let task = envs[0].swarm().task_config();
        let layout = envs[0].observation_layout();
        Ok(VecEnv {
            worlds: Worlds::new(envs),
            len: n,
            obs_len,
            config,
            actions,
            task,
            layout,
        })
    }

    /// Number of worlds.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a `VecEnv` holds at least one world.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of readings in one world's observation.
    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// The env settings every world runs with.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The task every world runs (the wander task's default table when there is no goal task).
    pub fn task(&self) -> &TaskConfig {
        &self.task
    }

    /// What each entry of a world's observation is: the readings, then a goal task's entries.
    pub fn observation_layout(&self) -> &ObservationLayout {
        &self.layout
    }

    /// Step world `i` with the paper's pattern `actions[i]` (as [`Env::step`] takes it: under
    /// `env.actions.list`, the list's action of its name), or, where `reset` is given and
    /// `reset[i]`, reset it instead (no reseed; its outcome is zeros): Gymnasium's next-step
    /// autoreset. Nothing moves unless every pattern is one of the actions.
    pub fn step(&mut self, actions: Vec<Action>, reset: Option<Vec<bool>>) -> Result<()> {
        let moves = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| self.actions.of_pattern(a).map_err(|e| in_world(i, e)))
            .collect::<Result<_>>()?;
        self.step_moves(moves, reset)
    }

    /// [`VecEnv::step`] with discrete action indices (0..5 for the paper's patterns, else
    /// indices of `env.actions.list`); nothing moves unless every index is valid.
    pub fn step_indices(&mut self, actions: &[usize], reset: Option<Vec<bool>>) -> Result<()> {
        let moves = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| self.actions.of_index(a).map_err(|e| in_world(i, e)))
            .collect::<Result<_>>()?;
        self.step_moves(moves, reset)
    }

    /// [`VecEnv::step`] with continuous actions, two numbers in [-1, 1] per world (clipped);
    /// nothing moves unless every number is finite.
    pub fn step_continuous(
        &mut self,
        actions: &[[Real; 2]],
        reset: Option<Vec<bool>>,
    ) -> Result<()> {
        let moves = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| self.actions.of_continuous(a).map_err(|e| in_world(i, e)))
            .collect::<Result<_>>()?;
        self.step_moves(moves, reset)
    }

    fn step_moves(&mut self, moves: Vec<Move>, reset: Option<Vec<bool>>) -> Result<()> {
        self.check_len("actions", moves.len())?;
        if let Some(mask) = &reset {
            self.check_len("reset", mask.len())?;
        }
        self.worlds.apply(Op::Step { moves, reset });
        Ok(())
    }

    /// The actions every world takes.
    pub fn actions(&self) -> &ActionSpace {
        &self.actions
    }

    /// Reset world `i` to its start pose where `mask[i]` (every world without a mask), reseeded
    /// with `seeds[i]` if seeds are given; the other worlds keep their state. Under a goal task a
    /// reset world begins a new episode, as [`Env::reset`] does.
    pub fn reset(&mut self, seeds: Option<Vec<u64>>, mask: Option<Vec<bool>>) -> Result<()> {
        if let Some(seeds) = &seeds {
            self.check_len("seeds", seeds.len())?;
        }
        if let Some(mask) = &mask {
            self.check_len("mask", mask.len())?;
        }
        self.worlds.apply(Op::Reset { seeds, mask });
        Ok(())
    }

    /// The outcomes of the last call and what every world reads now.
    pub fn gather(&self) -> (Outcomes, Readings) {
        self.worlds.gather(self.obs_len)
    }

    /// `f` on world `i`, or None if there is no world `i`.
    pub fn with_world<R>(&mut self, i: usize, f: impl FnOnce(&mut Env) -> R) -> Option<R> {
        self.worlds.with_world(i, f)
    }

    fn check_len(&self, what: &str, len: usize) -> Result<()> {
        if len == self.len {
            Ok(())
        } else {
            Err(Error::InvalidArgument(format!(
                "{what} must hold one value per world ({}), got {len}",
                self.len
            )))
        }
    }
}

/// `error`, about world `i`'s action, saying which world it is.
fn in_world(i: usize, error: Error) -> Error {
    match error {
        Error::InvalidArgument(message) => Error::InvalidArgument(format!("world {i}'s {message}")),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_world_steps_as_a_single_env_with_its_seed() {
        let map = Map::builtin("paper").unwrap();
        let mut config = EnvConfig::default();
        config.sensors.noise_std = 0.05;
        // Enough worlds for several chunks, so the parallel path runs where there are cores.
        let n = 40;
        let mut vec = VecEnv::new(&map, &config, n, 7).unwrap();
        let mut singles: Vec<Env> = (0..n as u64)
            .map(|i| {
                let mut env = Env::new(&map, &config).unwrap();
                env.reset(Some(7 + i));
                env
            })
            .collect();
        for t in 0..300 {
            let actions: Vec<Action> = (0..n).map(|i| Action::ALL[(i * 7 + t) % 5]).collect();
            let reset = (t % 50 == 49).then(|| (0..n).map(|i| i % 3 == 0).collect::<Vec<_>>());
            vec.step(actions.clone(), reset.clone()).unwrap();
            let (outcomes, readings) = vec.gather();
            for (i, env) in singles.iter_mut().enumerate() {
                let (reward, collided) = if reset.as_ref().is_some_and(|m| m[i]) {
                    env.reset(None);
                    (0.0, false)
                } else {
                    let (_, out) = env.step(actions[i]).unwrap();
                    (out.reward, out.collided)
                };
                assert_eq!(outcomes.rewards[i].to_bits(), reward.to_bits());
                assert_eq!(outcomes.collided[i], collided);
                let obs = &readings.obs[i * vec.observation_len()..][..vec.observation_len()];
                assert_eq!(obs, env.observation(), "world {i} at step {t}");
                assert_eq!(readings.steps[i], env.steps());
            }
        }
    }

    /// Steps `n` goal worlds and `n` single goal envs with the same actions, resetting each
    /// world on the step after its episode ended (Gymnasium's next-step autoreset), and checks
    /// every outcome and reading bit for bit; returns how many episodes reached their goal or
    /// timed out, so the caller can see both ends were exercised.
    fn goal_worlds_match_singles(
        config: &EnvConfig,
        act: impl Fn(usize, usize) -> [Real; 2],
    ) -> (usize, usize) {
        let map = Map::builtin("paper").unwrap();
        let mut task = TaskConfig {
            kind: crate::task::TaskKind::Goal,
            max_steps: 40,
            ..TaskConfig::default()
        };
        task.goal.sample = true;
        task.goal.min_distance = 0.4;
        task.goal.max_distance = 1.0;
        let n = 20;
        let mut vec = VecEnv::with_task(&map, config, &task, n, 3).unwrap();
        assert_eq!(vec.observation_len(), config.observation_len() + 3);
        assert_eq!(
            vec.observation_layout().entries.len(),
            vec.observation_len()
        );
        let mut singles: Vec<Env> = (0..n as u64)
            .map(|i| {
                let mut env = Env::with_task(&map, config, &task).unwrap();
                env.reset(Some(3 + i));
                env
            })
            .collect();
        let continuous = config.actions.kind == crate::env::ActionKind::Continuous;
        let mut ended = vec![false; n];
        let (mut reached, mut timed_out) = (0, 0);
        for t in 0..200 {
            let reset = ended.iter().any(|&e| e).then(|| ended.clone());
            if continuous {
                let actions: Vec<[Real; 2]> = (0..n).map(|i| act(i, t)).collect();
                vec.step_continuous(&actions, reset.clone()).unwrap();
            } else {
                let actions: Vec<usize> = (0..n).map(|i| act(i, t)[0] as usize).collect();
                vec.step_indices(&actions, reset.clone()).unwrap();
            }
            let (outcomes, readings) = vec.gather();
            for (i, env) in singles.iter_mut().enumerate() {
                let out = if ended[i] {
                    env.reset(None);
                    crate::env::StepOutcome::default()
                } else if continuous {
                    env.step_continuous(act(i, t)).unwrap().1
                } else {
                    env.step_index(act(i, t)[0] as usize).unwrap().1
                };
                assert_eq!(
                    outcomes.rewards[i].to_bits(),
                    out.reward.to_bits(),
                    "world {i} at step {t}"
                );
                assert_eq!(outcomes.collided[i], out.collided);
                assert_eq!(outcomes.terminated[i], out.terminated);
                assert_eq!(outcomes.truncated[i], out.truncated);
                let obs = &readings.obs[i * vec.observation_len()..][..vec.observation_len()];
                assert_eq!(obs, env.observation(), "world {i} at step {t}");
                let episode = env.episode().unwrap();
                assert_eq!(readings.goals[2 * i..2 * i + 2], episode.goal);
                assert_eq!(
                    readings.goal_distances[i].to_bits(),
                    episode.distance.to_bits()
                );
                reached += (out.terminated && !out.collided) as usize;
                timed_out += out.truncated as usize;
                ended[i] = out.terminated || out.truncated;
            }
        }
        (reached, timed_out)
    }

    #[test]
    fn goal_worlds_step_discrete_actions_as_single_goal_envs_with_their_seeds() {
        let config = EnvConfig {
            on_collision: crate::env::CollisionResponse::EndEpisode,
            ..EnvConfig::default()
        };
        // Mostly forward with some turns, so goals 0.4-1 m away are reached now and then; every
        // fourth world only spins, so its episodes time out.
        let (reached, timed_out) = goal_worlds_match_singles(&config, |i, t| {
            let a = if i % 4 == 3 {
                3
            } else {
                [0, 0, 0, 1, 2][(i + t) % 5]
            };
            [a as Real, 0.0]
        });
        assert!(
            reached > 0 && timed_out > 0,
            "reached {reached}, timed out {timed_out}"
        );
    }

    #[test]
    fn goal_worlds_step_continuous_actions_as_single_goal_envs_with_their_seeds() {
        let mut config = EnvConfig {
            on_collision: crate::env::CollisionResponse::EndEpisode,
            ..EnvConfig::default()
        };
        config.actions.kind = crate::env::ActionKind::Continuous;
        config.actions.mode = crate::env::ContinuousMode::Unicycle;
        let (reached, timed_out) = goal_worlds_match_singles(&config, |i, t| {
            [1.0, ((i * 13 + t * 7) % 11) as Real / 5.0 - 1.0]
        });
        assert!(
            reached > 0 && timed_out > 0,
            "reached {reached}, timed out {timed_out}"
        );
    }

    #[test]
    fn wander_worlds_read_no_goals() {
        let map = Map::builtin("paper").unwrap();
        let vec = VecEnv::new(&map, &EnvConfig::default(), 2, 0).unwrap();
        let (outcomes, readings) = vec.gather();
        assert!(readings.goals.is_empty() && readings.goal_distances.is_empty());
        assert_eq!(outcomes.truncated, vec![false; 2]);
        assert!(!vec.task().is_goal());
    }

    #[test]
    fn wrong_lengths_and_sizes_are_refused_naming_them() {
        let map = Map::builtin("paper").unwrap();
        let config = EnvConfig::default();
        for n in [0, VecEnv::MAX_WORLDS + 1] {
            let e = VecEnv::new(&map, &config, n, 0).err().unwrap().to_string();
            assert!(e.contains(&format!("got n = {n}")), "{e}");
        }
        let mut vec = VecEnv::new(&map, &config, 3, 0).unwrap();
        let e = vec.step(vec![Action::Forward; 2], None).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("actions must hold one value per world (3)")
        );
        let e = vec.reset(None, Some(vec![true; 4])).unwrap_err();
        assert!(e.to_string().contains("mask"), "{e}");
        let e = vec.step_indices(&[0, 9, 0], None).unwrap_err().to_string();
        assert!(e.starts_with("world 1's "), "{e}");
        let mut config = EnvConfig::default();
        config.actions.kind = crate::env::ActionKind::Continuous;
        let mut vec = VecEnv::new(&map, &config, 2, 0).unwrap();
        let e = vec
            .step_continuous(&[[0.5, 0.0], [0.0, Real::NAN]], None)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("world 1's continuous action [0, NaN]"), "{e}");
        assert_eq!(vec.gather().1.steps, vec![0, 0], "nothing moved");
    }
}
