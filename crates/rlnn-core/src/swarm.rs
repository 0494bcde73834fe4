//! Several robots in one world. Each senses the walls, the obstacles and the other robots, and
//! a contact between two robots is a collision for both.
//!
//! In a step the moving obstacles move first, then the robots one after another in start
//! order, each against the world as the robots before it left it: no move is ever made into an
//! overlap, so the robots never interpenetrate. A robot that collides goes back to its own
//! start; if another robot stands there, to the free start nearest its own (in the map's
//! order among equals); if every start is taken, it stays where it was, which is free. With
//! one robot a `Swarm` is an [`Env`](crate::env::Env), step for step and bit for bit.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::env::config::{CollisionResponse, EnvConfig};
use crate::env::outcome::StepOutcome;
use crate::env::{ActionSpace, Move, Taken};
use crate::observation::{ObservationBuilder, ObservationLayout, Sense};
use crate::seeding::robot_noise_seed;
use crate::sensors::RangeSensors;
use crate::task::{Episode, GoalTask, GoalTaskState, TaskConfig};
use crate::world::{Map, MoversState, Pose2, World};
use crate::{Error, Real, Result, refuse_if};

/// One robot of a swarm, as a checkpoint keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwarmRobotState {
    /// Its pose.
    pub pose: Pose2,
    /// Its sensor-noise RNG.
    pub rng: Pcg64,
    /// Its last observation, whose stacked readings are its history.
    pub observation: Vec<Real>,
}

/// The part of a swarm that changes as it runs: enough to continue bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwarmState {
    /// Steps since the last reset.
    pub steps: u64,
    /// One per robot.
    pub robots: Vec<SwarmRobotState>,
    /// The moving obstacles; `None` in a static world.
    pub movers: Option<MoversState>,
}

pub use crate::env::MAX_ROBOTS;

/// Refuse `robots` robots on `map` (named `name` to the user) when it has too few starts:
/// each robot needs a `[[starts]]` pose of its own, unless a goal task samples every episode's
/// start in free space (`task.start.sample`), which needs none. Errors name `key`.
pub(crate) fn refuse_too_few_starts(
    key: &str,
    name: &str,
    map: &Map,
    robots: usize,
    task: &TaskConfig,
) -> Result<()> {
    let starts = map.robot_starts().len();
    let sampled = task.is_goal() && task.start.sample;
    refuse_if(robots > starts && !sampled, key, || {
        let fix = if task.is_goal() {
            "set task.start.sample = true to draw every episode's start in free space, or list \
             one `[[starts]]` pose per robot in the map"
        } else {
            "list one `[[starts]]` pose per robot in the map (rlnn maps: swarm has 8)"
        };
        format!(
            "the map `{name}` has {starts} start{}, so it holds at most that many robots, got \
             {robots}; {fix}",
            if starts == 1 { "" } else { "s" }
        )
    })
}

/// Where robot `k` of robots of `radius`, past the map's starts, stands until its first
/// sampled start: outside the arena, apart from the others, where nothing senses it and it
/// blocks no start.
fn parking_pose(k: usize, radius: Real) -> Pose2 {
    Pose2::new(-1000.0 - 4.0 * radius * k as Real, -1000.0, 0.0)
}

/// N robots in one world.
pub struct Swarm {
    world: World,
    sensors: RangeSensors,
    observer: ObservationBuilder,
    config: EnvConfig,
    /// The map's starts; robot `k`'s own is `starts[k]`.
    starts: Vec<Pose2>,
    robots: Vec<SwarmRobotState>,
    outcomes: Vec<StepOutcome>,
    steps: u64,
    /// What each action drives and pays.
    actions: ActionSpace,
    /// The robots a move touches (a scratch list).
    touched: Vec<usize>,
    /// How each robot's next observation follows from its last (a scratch list).
    senses: Vec<Sense>,
    /// The action each robot took this step, for `env.observation.last_action` (a scratch
    /// list: what a checkpoint needs of it is in the observations).
    taken: Vec<Option<Taken>>,
    /// A goal task's episodes; `None` under the wander task.
    task: Option<GoalTask>,
}

impl Swarm {
    /// `robots` robots on `map` with `config`; validates both. The map must list at least
    /// that many starts (`[[starts]]`; a map with only `[start]` holds one robot), unless a
    /// goal task samples them ([`Swarm::with_task`]).
    pub fn new(map: &Map, config: &EnvConfig, robots: usize) -> Result<Swarm> {
        config.validate("env")?;
        Swarm::with_valid_config(map, config, robots)
    }

    /// [`Swarm::new`] for a config already validated (a run's, from `ValidConfig`): only the
    /// robot count and the map are checked, against this robot's size.
    pub(crate) fn with_valid_config(map: &Map, config: &EnvConfig, robots: usize) -> Result<Swarm> {
        Swarm::with_valid_task(map, config, &TaskConfig::default(), robots)
    }

    /// [`Swarm::new`] with a task: under a goal task, every robot runs episodes towards goals
    /// (see [`crate::task`]). Validates all three. With sampled starts (`task.start.sample`)
    /// the map needs no start per robot: every robot draws each episode's start in free space,
    /// clear of the others.
    pub fn with_task(
        map: &Map,
        config: &EnvConfig,
        task: &TaskConfig,
        robots: usize,
    ) -> Result<Swarm> {
        config.validate("env")?;
        task.validate("task")?;
        Swarm::with_valid_task(map, config, task, robots)
    }

    /// [`Swarm::with_task`] for configs already validated.
    pub(crate) fn with_valid_task(
        map: &Map,
        config: &EnvConfig,
        task: &TaskConfig,
        robots: usize,
    ) -> Result<Swarm> {
        refuse_if(robots == 0, "robots", || {
            "must be at least 1, got 0".to_string()
        })?;
        refuse_if(robots > MAX_ROBOTS, "robots", || {
            format!("is {robots}, more than {MAX_ROBOTS}, the most robots a world holds")
        })?;
        refuse_too_few_starts("robots", &map.name, map, robots, task)?;
        map.validate(&map.name, config.robot.radius())?;
        let starts = if robots == 1 {
            vec![map.start]
        } else {
            let mut starts = map.robot_starts();
            let parked = (starts.len()..robots).map(|k| parking_pose(k, config.robot.radius()));
            starts.extend(parked);
            starts
        };
        let mut world = World::with_robots_at(map, config.robot.radius(), &starts[..robots]);
        let sensors = RangeSensors::new(&config.sensors, config.robot.radius());
        world.gather_for_sensors(sensors.reach());
        let observer = ObservationBuilder::new(&config.observation, sensors.len());
        let n = config.observation_len_with(task);
        let robot_state = |pose: &Pose2| SwarmRobotState {
            pose: *pose,
            rng: Pcg64::seed_from_u64(0),
            observation: vec![0.0; n],
        };
        let task = match task.is_goal() {
            true => Some(GoalTask::new(
                task,
                map,
                config.robot.radius(),
                &starts[..robots],
            )?),
            false => None,
        };
        let mut swarm = Swarm {
            world,
            sensors,
            observer,
            config: config.clone(),
            robots: starts[..robots].iter().map(robot_state).collect(),
            starts,
            outcomes: vec![StepOutcome::default(); robots],
            steps: 0,
            actions: ActionSpace::new(&config.actions, &config.robot, &config.reward),
            touched: Vec::new(),
            senses: vec![Sense::Start; robots],
            taken: vec![None; robots],
            task,
        };
        swarm.reset(None);
        Ok(swarm)
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Put every robot at its start and the moving obstacles where the map places them;
    /// `Some(seed)` reseeds the sensor noise (robot 0 from `seed`, as a one-robot env; the
    /// others from streams of it) and the movers' random walks. Under a goal task every robot
    /// begins a new episode (and a seed reseeds the goals' and starts' streams).
    pub fn reset(&mut self, seed: Option<u64>) {
        if let Some(seed) = seed {
            for (k, robot) in self.robots.iter_mut().enumerate() {
                robot.rng = Pcg64::seed_from_u64(robot_noise_seed(seed, k));
            }
            if let Some(task) = &mut self.task {
                task.reseed(seed);
            }
        }
        self.world.reset_movers(seed);
        self.steps = 0;
        for k in 0..self.robots.len() {
            self.begin_episode(k);
            let start = self.starts[k];
            self.move_robot(k, start);
        }
        self.senses.fill(Sense::Start);
        self.sense_all();
    }

    /// Under a goal task, draw robot `k`'s next episode: its start becomes the one it returns
    /// to. Nothing under the wander task.
    fn begin_episode(&mut self, k: usize) {
        let Some(task) = &mut self.task else {
            return;
        };
        let world = &mut self.world;
        world.select_robot(k);
        self.starts[k] = task.begin_episode(k, |pose| !world.robot_overlaps(pose));
    }

    /// Begin robot `k`'s next episode of a goal task (after its last ended: terminated or
    /// truncated), at the episode's start; the others go on. Nothing under the wander task.
    pub fn restart_episode(&mut self, k: usize) {
        if self.task.is_none() {
            return;
        }
        self.begin_episode(k);
        let start = self.starts[k];
        self.move_robot(k, start);
        self.senses[k] = Sense::Start;
        self.sense(k);
    }

    /// Under a goal task, begin every robot's next episode with the goals' and starts' streams
    /// of `other`'s task (another world's, as when the robots move onto a new map).
    pub(crate) fn begin_episodes_drawing_from(&mut self, other: &Swarm) {
        let (Some(task), Some(streams)) = (&mut self.task, &other.task) else {
            return;
        };
        task.continue_streams(streams);
        for k in 0..self.robots.len() {
            self.restart_episode(k);
        }
    }

    /// Robot `k`'s episode, under a goal task. Its shortest path is searched on the first call
    /// of the episode (a part of a step's cost); [`Swarm::episode_start_and_goal`] needs none.
    pub fn episode(&self, k: usize) -> Option<Episode> {
        self.task.as_ref().map(|t| t.episode_of(k))
    }

    /// Robot `k`'s episode's start and goal `[x, y]`, under a goal task.
    pub fn episode_start_and_goal(&self, k: usize) -> Option<(Pose2, [Real; 2])> {
        self.task.as_ref().map(|t| t.start_and_goal_of(k))
    }

    /// Robot `k`'s centre's distance to its goal in metres, under a goal task (what a step's
    /// info reports, without the search [`Swarm::episode`] may need).
    pub fn goal_distance(&self, k: usize) -> Option<Real> {
        self.task.as_ref().map(|t| t.distance_of(k))
    }

    /// The task in force (the wander task's default table when there is no goal task).
    pub fn task_config(&self) -> TaskConfig {
        self.task
            .as_ref()
            .map_or_else(TaskConfig::default, |t| t.config().clone())
    }

    /// Whether the robots run a goal task.
    pub fn has_goal_task(&self) -> bool {
        self.task.is_some()
    }

    /// A goal task's state, to save; `None` under the wander task.
    pub fn task_state(&self) -> Option<GoalTaskState> {
        self.task.as_ref().map(GoalTask::state)
    }

    /// Continue a goal task from a saved state (of as many robots, on the same map and task):
    /// each robot's episode, and the goals' and starts' streams. The robots' poses are
    /// restored apart ([`Swarm::restore`]).
    pub fn restore_task(&mut self, state: &GoalTaskState) -> Result<()> {
        let Some(task) = &mut self.task else {
            return Err(Error::config(
                "task.kind",
                "the saved state holds a goal task's episodes, this world runs the wander task",
            ));
        };
        task.restore(state)?;
        for (k, episode) in state.episodes.iter().enumerate() {
            self.starts[k] = episode.start;
        }
        Ok(())
    }

    /// Hold `actions[k]` (a discrete action's index: 0..5 for the paper's patterns) for robot
    /// `k` for one control step; one outcome per robot. Nothing moves unless every action is
    /// valid.
    pub fn step(&mut self, actions: &[usize]) -> Result<&[StepOutcome]> {
        self.check_count(actions.len())?;
        for &a in actions {
            self.actions.of_index(a)?;
        }
        Ok(self.step_with(|space, k| space.moves()[actions[k]]))
    }

    /// Hold the continuous action `actions[k]` (two numbers in [-1, 1], clipped; see
    /// [`ActionSpace::of_continuous`]) for robot `k` for one control step. Nothing moves unless
    /// every action is finite.
    pub fn step_continuous(&mut self, actions: &[[Real; 2]]) -> Result<&[StepOutcome]> {
        self.check_count(actions.len())?;
        let moves = actions
            .iter()
            .map(|&a| self.actions.of_continuous(a))
            .collect::<Result<Vec<Move>>>()?;
        Ok(self.step_with(|_, k| moves[k]))
    }

    fn check_count(&self, actions: usize) -> Result<()> {
        refuse_if(actions != self.robots.len(), "actions", || {
            format!(
                "one action per robot: expected {}, got {actions}",
                self.robots.len(),
            )
        })
    }

    /// [`Swarm::step`] with robot `k` driving `move_of(actions, k)`, known to be valid: every
    /// kind of action steps through here, as the wheel speeds it holds.
    pub(crate) fn step_with(
        &mut self,
        move_of: impl Fn(&ActionSpace, usize) -> Move,
    ) -> &[StepOutcome] {
        self.steps += 1;
        self.world.advance_movers(self.config.robot.step_seconds);
        for (outcome, robot) in self.outcomes.iter_mut().zip(&self.robots) {
            *outcome = StepOutcome {
                pose: robot.pose,
                ..StepOutcome::default()
            };
        }
        self.senses.fill(Sense::Step);
        for k in 0..self.robots.len() {
            let drive = move_of(&self.actions, k);
            self.taken[k] = Some(drive.taken);
            if self.outcomes[k].collided {
                // Hit by a robot that moved before it: it is back at a start already.
                continue;
            }
            let at = self.robots[k].pose;
            let next = self.config.robot.advance_wheels(at, drive.wheels);
            self.world.select_robot(k);
            let mut touched = std::mem::take(&mut self.touched);
            touched.clear();
            let obstacle = self.world.robot_contacts(next, &mut touched);
            if !obstacle && touched.is_empty() {
                self.move_robot(k, next);
                self.outcomes[k].reward = drive.reward;
            } else {
                for &j in &touched {
                    self.outcomes[j].robot_collision = true;
                    if !self.outcomes[j].collided {
                        self.collide(j);
                    }
                }
                self.outcomes[k].robot_collision = !touched.is_empty();
                self.collide(k);
            }
            self.touched = touched;
        }
        for (k, (outcome, robot)) in self.outcomes.iter_mut().zip(&self.robots).enumerate() {
            let before = outcome.pose;
            outcome.pose = robot.pose;
            if let Some(task) = &mut self.task {
                task.score(k, before, outcome);
            }
        }
        self.sense_all();
        &self.outcomes
    }

    /// What the last [`Swarm::step`] did to each robot.
    pub fn outcomes(&self) -> &[StepOutcome] {
        &self.outcomes
    }

    /// Robot `k`'s current observation: its readings in [0, 1] (with older ones and their
    /// changes as `env.observation` sets), laid out as [`Swarm::observation_layout`] says.
    pub fn observation(&self, k: usize) -> &[Real] {
        &self.robots[k].observation
    }

    /// Entries of each robot's observation ([`EnvConfig::observation_len`]'s readings, then a
    /// goal task's three goal entries).
    pub fn observation_len(&self) -> usize {
        self.robots[0].observation.len()
    }

    /// What each entry of an observation is.
    pub fn observation_layout(&self) -> ObservationLayout {
        match &self.task {
            Some(task) => self.config.observation_layout_with(task.config()),
            None => self.config.observation_layout_with(&TaskConfig::default()),
        }
    }

    /// Robot `k`'s pose.
    pub fn pose(&self, k: usize) -> Pose2 {
        self.robots[k].pose
    }

    /// The starts robots return to (robot `k`'s own is the `k`-th).
    pub fn starts(&self) -> &[Pose2] {
        &self.starts
    }

    /// Steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The configuration in force.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The actions: what each one drives and pays.
    pub fn actions(&self) -> &ActionSpace {
        &self.actions
    }

    /// Distances in metres from robot `k`'s surface along each reading's rays, without noise.
    pub fn sensor_distances(&mut self, k: usize) -> Vec<Real> {
        let mut out = vec![0.0; self.sensors.len()];
        self.world.select_robot(k);
        self.sensors
            .distances(&self.world, self.robots[k].pose, &mut out);
        out
    }

    /// Teleport robot `k` to `pose` if its body fits there (overlapping no wall, obstacle or
    /// other robot); returns whether it moved. Every observation is refreshed.
    pub fn set_pose(&mut self, k: usize, pose: Pose2) -> bool {
        self.world.select_robot(k);
        if self.world.robot_overlaps(pose) {
            return false;
        }
        self.move_robot(k, pose);
        self.senses.fill(Sense::Again);
        self.senses[k] = Sense::Start;
        self.sense_all();
        true
    }

    /// The state to save for a later [`Swarm::restore`].
    pub fn state(&self) -> SwarmState {
        SwarmState {
            steps: self.steps,
            robots: self.robots.clone(),
            movers: self.world.movers_state(),
        }
    }

    /// Continue from a saved state (of a swarm of as many robots on the same map and config).
    pub fn restore(&mut self, state: &SwarmState) -> Result<()> {
        if state.robots.len() != self.robots.len()
            || state
                .robots
                .iter()
                .any(|r| r.observation.len() != self.observation_len())
        {
            return Err(Error::config(
                "robots",
                format!(
                    "the saved state holds {} robots with observations of {} entries, this \
                     swarm {} with {}",
                    state.robots.len(),
                    state.robots.first().map_or(0, |r| r.observation.len()),
                    self.robots.len(),
                    self.observation_len()
                ),
            ));
        }
        self.steps = state.steps;
        if let Some(movers) = &state.movers {
            self.world.restore_movers(movers);
        }
        for (k, saved) in state.robots.iter().enumerate() {
            self.move_robot(k, saved.pose);
            self.robots[k] = saved.clone();
        }
        Ok(())
    }

    /// Robot `k`'s pose, sensor-noise RNG and observation.
    pub fn robot_state(&self, k: usize) -> SwarmRobotState {
        self.robots[k].clone()
    }

    /// Continue robot `k` from a saved state, the episode `steps` in. A saved observation of
    /// another length (none: a robot moved into a new world) is read afresh.
    pub(crate) fn restore_robot(&mut self, k: usize, steps: u64, saved: &SwarmRobotState) {
        self.steps = steps;
        self.robots[k].rng = saved.rng.clone();
        self.move_robot(k, saved.pose);
        if saved.observation.len() == self.observation_len() {
            self.robots[k]
                .observation
                .copy_from_slice(&saved.observation);
        } else {
            self.senses.fill(Sense::Again);
            self.senses[k] = Sense::Start;
            self.sense_all();
        }
    }

    /// Continue the moving obstacles from a saved state (of a swarm on the same map).
    pub fn restore_movers(&mut self, state: &MoversState) {
        self.world.restore_movers(state);
    }

    /// The underlying world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Robot `k` collided this step: its outcome says so, and it goes where the collision
    /// response sends it.
    fn collide(&mut self, k: usize) {
        let at = self.robots[k].pose;
        let response = self.config.on_collision;
        let outcome = &mut self.outcomes[k];
        outcome.collided = true;
        outcome.reward = self.config.reward.collision;
        outcome.collision_pose = Some(at);
        outcome.terminated = response == CollisionResponse::EndEpisode;
        if response == CollisionResponse::ResetToStart
            && let Some(start) = self.free_start(k)
        {
            self.move_robot(k, start);
            self.senses[k] = Sense::Start;
        }
    }

    /// The start robot `k` returns to: its own if nothing stands there, else the free start
    /// nearest its own; `None` when every start is taken.
    fn free_start(&mut self, k: usize) -> Option<Pose2> {
        self.world.select_robot(k);
        let own = self.starts[k];
        if !self.world.robot_overlaps(own) {
            return Some(own);
        }
        let mut others: Vec<(Real, usize)> = self
            .starts
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != k)
            .map(|(i, s)| ((s.x - own.x).hypot(s.y - own.y), i))
            .collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        others
            .into_iter()
            .map(|(_, i)| self.starts[i])
            .find(|&start| !self.world.robot_overlaps(start))
    }

    fn move_robot(&mut self, k: usize, pose: Pose2) {
        self.robots[k].pose = pose;
        self.world.select_robot(k);
        self.world.set_robot_pose(pose);
    }

    /// Read every robot's sensors into its observation, as `senses[k]` says for robot `k`.
    fn sense_all(&mut self) {
        for k in 0..self.robots.len() {
            self.sense(k);
        }
    }

    /// Robot `k`'s observation, as `senses[k]` says: its readings (stacked, with their deltas),
    /// then a goal task's entries.
    fn sense(&mut self, k: usize) {
        self.world.select_robot(k);
        let (sensors, world) = (&mut self.sensors, &self.world);
        let SwarmRobotState {
            pose,
            rng,
            observation,
        } = &mut self.robots[k];
        self.observer
            .observe(observation, self.senses[k], |reading| {
                sensors.read(world, *pose, rng, reading)
            });
        if let Some(task) = &self.task {
            let n = self.config.observation_len();
            task.observe(k, *pose, &mut observation[n..]);
        }
        let m = self.config.last_action_entries();
        if m > 0 {
            let last = observation.len() - m;
            match self.senses[k] {
                Sense::Start => Taken::write(None, &mut observation[last..]),
                Sense::Step => Taken::write(self.taken[k], &mut observation[last..]),
                Sense::Again => {}
            }
        }
    }
}
