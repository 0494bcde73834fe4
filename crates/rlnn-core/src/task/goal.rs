//! A goal task's episodes: each robot's start and goal, drawn from the map or sampled in free
//! space, the goal entries of its observation, and the reward of each step.

use std::sync::{Arc, OnceLock};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::config::TaskConfig;
use crate::env::StepOutcome;
use crate::seeding::{GOAL_STREAM, START_STREAM, stream_seed};
use crate::world::{Map, NavGrid, Pose2};
use crate::{Error, Real, Result};

/// Draws of a goal around one start before another start is drawn: in a free room almost every
/// draw is taken, and a start in a pocket too small for the distances is given up quickly.
const GOAL_DRAWS: usize = 1_000;
/// Draws of a start (when sampled) before the episode falls back to the last one.
const START_DRAWS: usize = 100;

/// One robot's episode of a goal task, as a checkpoint keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Where it started.
    pub start: Pose2,
    /// The goal `[x, y]`, metres.
    pub goal: [Real; 2],
    /// Steps taken.
    pub steps: u32,
    /// The robot centre's distance to the goal now, metres.
    pub distance: Real,
    /// Path length the robot's centre travelled, metres (SPL's p_i).
    pub travelled: Real,
    /// Length of the shortest collision-free path from the start to the goal, metres (SPL's
    /// l_i, from [`NavGrid::shortest_path_length`]).
    pub shortest: Real,
}

impl Episode {
    /// An episode from `start` to `goal` not yet stepped; its `shortest` is left 0 for the
    /// task to fill in when asked (see [`GoalTask::episode_of`]).
    fn begun(start: Pose2, goal: [Real; 2]) -> Episode {
        Episode {
            start,
            goal,
            steps: 0,
            distance: (goal[0] - start.x).hypot(goal[1] - start.y),
            travelled: 0.0,
            shortest: 0.0,
        }
    }

    /// The success weighted by path length of this episode, were it a success: l / max(p, l)
    /// (Anderson et al. 2018).
    pub fn spl_if_reached(&self) -> Real {
        spl_term(self.shortest, self.travelled)
    }
}

/// SPL's term of one successful episode: `shortest / max(travelled, shortest)`; 1 when both
/// are 0 (a start on the goal).
pub fn spl_term(shortest: Real, travelled: Real) -> Real {
    let longest = travelled.max(shortest);
    if longest > 0.0 {
        shortest / longest
    } else {
        1.0
    }
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum EpisodeEnd {
    /// The goal was reached (terminated).
    #[serde(rename = "reached")]
    Reached,
    /// A collision ended it (terminated, with `on_collision = "end-episode"`).
    #[serde(rename = "collided")]
    Collided,
    /// It ran `max_steps` steps (truncated).
    #[serde(rename = "timeout")]
    TimedOut,
}

impl EpisodeEnd {
    /// How the step `outcome` ended its episode; `None` if it goes on.
    pub fn of(outcome: &StepOutcome) -> Option<EpisodeEnd> {
        if outcome.terminated {
            Some(if outcome.collided {
                EpisodeEnd::Collided
            } else {
                EpisodeEnd::Reached
            })
        } else if outcome.truncated {
            Some(EpisodeEnd::TimedOut)
        } else {
            None
        }
    }
}

/// The part of a goal task that changes as it runs: enough to continue bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalTaskState {
    /// One per robot.
    pub episodes: Vec<Episode>,
    /// The goals' stream.
    pub goal_rng: Pcg64,
    /// The starts' stream.
    pub start_rng: Pcg64,
}

/// A goal task on one map: every robot's episode, and how the next ones are drawn.
pub(crate) struct GoalTask {
    config: TaskConfig,
    /// The map's free space, shared with every other task on an equal map.
    nav: Arc<NavGrid>,
    /// The map's `[[goals]]`.
    listed: Vec<[Real; 2]>,
    arena: [Real; 2],
    map_name: String,
    /// Robot `k`'s start on the map.
    map_starts: Vec<Pose2>,
    /// Robot `k`'s episode, but for its `shortest`, which is `shortest[k]`'s: read them
    /// together through [`GoalTask::episode_of`].
    episodes: Vec<Episode>,
    /// Each episode's shortest path length, searched when first asked for: only a success's
    /// SPL, an evaluation record, a checkpoint or a caller reading the episode needs it, and
    /// most training episodes end in a collision or a timeout. The length depends on the
    /// static map, the start and the goal alone, so searching it late gives the same bits.
    shortest: Vec<OnceLock<Real>>,
    goal_rng: Pcg64,
    start_rng: Pcg64,
}

impl GoalTask {
    /// The task `config` (a goal task's, validated) on `map` for robots of `robot_radius`
    /// starting at `map_starts`; refuses a map that cannot give an episode: no listed goals
    /// when they are not sampled, or no room for a sampled one.
    pub fn new(
        config: &TaskConfig,
        map: &Map,
        robot_radius: Real,
        map_starts: &[Pose2],
    ) -> Result<GoalTask> {
        let listed: Vec<[Real; 2]> = map.goals.iter().map(|g| [g.x, g.y]).collect();
        if !config.goal.sample && listed.is_empty() {
            return Err(Error::config(
                "task.goal.sample",
                format!(
                    "is false, and the map `{}` lists no [[goals]]: set task.goal.sample = true to \
                     sample goals in free space, or list goals in the map",
                    map.name
                ),
            ));
        }
        let mut task = GoalTask {
            config: config.clone(),
            nav: NavGrid::shared(map, robot_radius)?,
            listed,
            arena: [map.arena.width, map.arena.height],
            map_name: map.name.clone(),
            map_starts: map_starts.to_vec(),
            episodes: Vec::new(),
            shortest: Vec::new(),
            goal_rng: Pcg64::seed_from_u64(stream_seed(0, GOAL_STREAM)),
            start_rng: Pcg64::seed_from_u64(stream_seed(0, START_STREAM)),
        };
        // The first episodes are drawn here so that a map with no room for them is refused
        // before anything runs; every later draw can fall back on the episode before.
        for k in 0..map_starts.len() {
            let Some((start, goal)) = task.draw(k, |_| true) else {
                return Err(task.no_room(k));
            };
            task.episodes.push(Episode::begun(start, goal));
            task.shortest.push(OnceLock::new());
        }
        task.reseed(0);
        Ok(task)
    }

    fn no_room(&self, k: usize) -> Error {
        let g = &self.config.goal;
        let from = if self.config.start.sample {
            "any sampled start".to_string()
        } else {
            let s = self.map_starts[k];
            format!("the start ({}, {})", s.x, s.y)
        };
        Error::config(
            "task.goal.sample",
            format!(
                "no free goal with a collision-free path from {from} lies between \
                 task.goal.min_distance ({} m) and task.goal.max_distance ({} m) on the map `{}` \
                 (tried {GOAL_DRAWS} draws); change the distances, or list [[goals]] in the map",
                g.min_distance, g.max_distance, self.map_name
            ),
        )
    }

    /// Restart both streams from the env seed `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.goal_rng = Pcg64::seed_from_u64(stream_seed(seed, GOAL_STREAM));
        self.start_rng = Pcg64::seed_from_u64(stream_seed(seed, START_STREAM));
    }

    /// Draw from the streams of `other` (another world's task) from now on.
    pub fn continue_streams(&mut self, other: &GoalTask) {
        self.goal_rng = other.goal_rng.clone();
        self.start_rng = other.start_rng.clone();
    }

    /// The config in force.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }

    /// Robot `k`'s episode, its shortest path searched if it has not been yet.
    pub fn episode_of(&self, k: usize) -> Episode {
        Episode {
            shortest: self.shortest_of(k),
            ..self.episodes[k]
        }
    }

    /// Robot `k`'s episode's start and goal (what a trajectory's rows name), without the
    /// search [`GoalTask::episode_of`] may need.
    pub fn start_and_goal_of(&self, k: usize) -> (Pose2, [Real; 2]) {
        (self.episodes[k].start, self.episodes[k].goal)
    }

    /// The robot `k`'s centre's distance to its goal now, metres, without the search
    /// [`GoalTask::episode_of`] may need.
    pub fn distance_of(&self, k: usize) -> Real {
        self.episodes[k].distance
    }

    /// SPL's l_i of robot `k`'s episode: the shortest collision-free path from its start to its
    /// goal, or the straight line between them where the grid finds none.
    fn shortest_of(&self, k: usize) -> Real {
        *self.shortest[k].get_or_init(|| {
            let Episode { start, goal, .. } = self.episodes[k];
            let straight = (goal[0] - start.x).hypot(goal[1] - start.y);
            self.nav
                .shortest_path_length((start.x, start.y), (goal[0], goal[1]))
                .unwrap_or(straight)
        })
    }

    /// Start robot `k`'s next episode: its start and goal drawn (the start where `fits` says
    /// the robot's body fits, when sampled). Returns the start.
    pub fn begin_episode(&mut self, k: usize, fits: impl Fn(Pose2) -> bool) -> Pose2 {
        let drawn = self.draw(k, fits);
        let (start, goal) = drawn.unwrap_or_else(|| {
            // No room this time (a sampled start among robots and movers): the last episode's
            // start and goal, which were valid.
            let last = &self.episodes[k];
            (last.start, last.goal)
        });
        self.episodes[k] = Episode::begun(start, goal);
        self.shortest[k] = OnceLock::new();
        start
    }

    /// A start and goal for robot `k`, or `None` if none was found.
    fn draw(&mut self, k: usize, fits: impl Fn(Pose2) -> bool) -> Option<(Pose2, [Real; 2])> {
        for _ in 0..START_DRAWS {
            let start = if self.config.start.sample {
                self.sample_start(&fits)?
            } else {
                self.map_starts[k]
            };
            if let Some(goal) = self.pick_goal(start) {
                return Some((start, goal));
            }
            if !self.config.start.sample {
                return None;
            }
        }
        None
    }

    /// A free pose of uniform position and heading.
    fn sample_start(&mut self, fits: &impl Fn(Pose2) -> bool) -> Option<Pose2> {
        let [w, h] = self.arena;
        for _ in 0..GOAL_DRAWS {
            let x = self.start_rng.random_range(0.0..w);
            let y = self.start_rng.random_range(0.0..h);
            let theta = self
                .start_rng
                .random_range(-std::f32::consts::PI..std::f32::consts::PI);
            let pose = Pose2::new(x, y, theta);
            if self.nav.is_free(x, y) && fits(pose) {
                return Some(pose);
            }
        }
        None
    }

    /// A goal for an episode from `start`: one of the map's, or sampled.
    fn pick_goal(&mut self, start: Pose2) -> Option<[Real; 2]> {
        if !self.config.goal.sample {
            return Some(self.listed[self.goal_rng.random_range(0..self.listed.len())]);
        }
        let g = &self.config.goal;
        let [w, h] = self.arena;
        for _ in 0..GOAL_DRAWS {
            // Uniform in direction and in distance over [min_distance, max_distance]: every
            // distance as likely, however little of its ring is free.
            let angle = self
                .goal_rng
                .random_range(-std::f32::consts::PI..std::f32::consts::PI);
            let r = self.goal_rng.random_range(g.min_distance..=g.max_distance);
            let (x, y) = (start.x + r * angle.cos(), start.y + r * angle.sin());
            let inside = (0.0..=w).contains(&x) && (0.0..=h).contains(&y);
            if inside && self.nav.is_free(x, y) && self.nav.reachable((start.x, start.y), (x, y)) {
                return Some([x, y]);
            }
        }
        None
    }

    /// Robot `k`'s goal entries of the observation at `pose`: distance / max_distance clipped
    /// to 1, then the sine and cosine of the goal's bearing from the heading.
    pub fn observe(&self, k: usize, pose: Pose2, out: &mut [Real]) {
        let [gx, gy] = self.episodes[k].goal;
        let (dx, dy) = (gx - pose.x, gy - pose.y);
        let bearing = dy.atan2(dx) - pose.theta;
        out[0] = (dx.hypot(dy) / self.config.max_distance).min(1.0);
        out[1] = bearing.sin();
        out[2] = bearing.cos();
    }

    /// Score robot `k`'s step from `before`: its reward, and whether the step reached the goal
    /// (terminated) or ran out of steps (truncated). A collision pays no progress, wherever the
    /// collision response put the robot.
    pub fn score(&mut self, k: usize, before: Pose2, outcome: &mut StepOutcome) {
        let r = &self.config.reward;
        let episode = &mut self.episodes[k];
        episode.steps += 1;
        let [gx, gy] = episode.goal;
        let d = (gx - outcome.pose.x).hypot(gy - outcome.pose.y);
        let mut reward = r.time;
        if outcome.collided {
            reward += r.collision;
        } else {
            reward += r.progress * (episode.distance - d);
            episode.travelled += (outcome.pose.x - before.x).hypot(outcome.pose.y - before.y);
            if d <= self.config.goal.radius {
                reward += r.reach;
                outcome.terminated = true;
            }
        }
        episode.distance = d;
        outcome.reward = reward;
        outcome.truncated = !outcome.terminated && episode.steps as usize >= self.config.max_steps;
    }

    /// The state to save (every episode's shortest path searched).
    pub fn state(&self) -> GoalTaskState {
        GoalTaskState {
            episodes: (0..self.episodes.len())
                .map(|k| self.episode_of(k))
                .collect(),
            goal_rng: self.goal_rng.clone(),
            start_rng: self.start_rng.clone(),
        }
    }

    /// Continue from a saved state (of as many robots).
    pub fn restore(&mut self, state: &GoalTaskState) -> Result<()> {
        if state.episodes.len() != self.episodes.len() {
            return Err(Error::config(
                "task",
                format!(
                    "the saved goal task holds {} robots' episodes, this world {}",
                    state.episodes.len(),
                    self.episodes.len()
                ),
            ));
        }
        self.episodes.clone_from(&state.episodes);
        // The saved lengths stand as they were searched, whatever a search would give now.
        self.shortest = state.episodes.iter().map(|e| e.shortest.into()).collect();
        self.goal_rng = state.goal_rng.clone();
        self.start_rng = state.start_rng.clone();
        Ok(())
    }
}
