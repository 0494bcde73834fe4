//! Animations of one robot: a policy rolled out on a map ([`animate_policy`]), or a recorded
//! trajectory replayed ([`animate_trajectory`]), each frame drawn by a [`FrameRenderer`]; under
//! a goal task each frame also shows its episode's goal and the shortest path to it.

use super::frame::{FrameRenderer, GoalView, RobotView};
use super::goal::{EpisodePath, GoalPaths};
use super::video::AnimationWriter;
use crate::env::{Env, EnvConfig};
use crate::experiment::{TrajectoryGoal, TrajectoryPoint};
use crate::sensors::SensorKind;
use crate::task::TaskConfig;
use crate::world::Map;
use crate::{Error, Real, Result};

/// How an animation is made.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationOptions {
    /// Steps rolled out (a policy) or at most replayed (a trajectory).
    pub steps: usize,
    /// The env's seed (sensor noise, the movers' random walks).
    pub seed: u64,
    /// A frame every this many steps.
    pub every: usize,
    /// Frame width in pixels.
    pub width: u32,
    /// Positions kept in the trail.
    pub trail: usize,
}

impl Default for AnimationOptions {
    /// 300 steps from seed 0, a frame every second step, 480 pixels wide, a 150-position trail:
    /// the paper experiment's `trained.gif` (20 s of the robot's time at 15 frames a second).
    fn default() -> Self {
        AnimationOptions {
            steps: 300,
            seed: 0,
            every: 2,
            width: 480,
            trail: 150,
        }
    }
}

/// The most frames an animation holds: 100,000, almost two hours at the 15 frames a second of
/// `rlnn render`, where the paper's `trained.gif` has 150. Each frame costs a draw and an
/// encode, so a request of millions would run for hours; it is refused from its own numbers
/// (`steps / every`) before anything is drawn or a file created.
pub const MAX_FRAMES: usize = 100_000;

impl AnimationOptions {
    /// Check the options before anything is created: at least one step, a frame every 1 or
    /// more steps, and at most [`MAX_FRAMES`] frames.
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 || self.every == 0 {
            return Err(Error::InvalidArgument(format!(
                "an animation needs at least 1 step and a frame every 1 or more steps, got {} steps, a frame every {}",
                self.steps, self.every
            )));
        }
        let frames = self.steps.div_ceil(self.every);
        if frames > MAX_FRAMES {
            return Err(Error::InvalidArgument(format!(
                "frames: {} steps with a frame every {} make {frames} frames, over the cap of {MAX_FRAMES}; draw fewer steps or raise every",
                self.steps, self.every
            )));
        }
        Ok(())
    }
}

/// A renderer of `map` for the robot and sensors of `config`: a LiDAR's beams drawn faint.
pub fn renderer_for(map: &Map, config: &EnvConfig, width: u32) -> Result<FrameRenderer> {
    let renderer = FrameRenderer::new(
        map,
        config.robot.radius(),
        &config.sensors.reading_angles_deg(),
        config.sensors.reach_from_surface(config.robot.radius()),
        width,
    )?;
    Ok(match config.sensors.kind {
        SensorKind::Ir => renderer,
        SensorKind::Lidar => renderer.with_lidar_beams(),
    })
}

/// One robot on `map` acting by `policy` (observation in, action index out) for
/// `options.steps` steps from the map's start under `task`, the env seeded with
/// `options.seed`; a frame of every `options.every`-th step goes to `out`. A collision (or a
/// goal task's episode ending) clears the trail, and a goal task's next episode begins. Returns
/// the number of frames.
pub fn animate_policy(
    map: &Map,
    config: &EnvConfig,
    task: &TaskConfig,
    mut policy: impl FnMut(&[Real]) -> usize,
    options: &AnimationOptions,
    out: &mut dyn AnimationWriter,
) -> Result<usize> {
    let mut film = Film::new(map, config, task, task, options)?;
    let mut offsets = Vec::new();
    for step in 0..options.steps {
        let action = policy(film.env.observation());
        let (_, outcome) = film.env.step_index(action).map_err(|e| {
            Error::InvalidArgument(format!("the policy chose action {action}: {e}"))
        })?;
        // Under the wander task only a collision ends an episode, and it resets the env.
        let ended = outcome.terminated || outcome.truncated;
        film.moved_to([outcome.pose.x, outcome.pose.y], outcome.collided || ended);
        if ended {
            if film.env.swarm().has_goal_task() {
                film.env.restart_episode();
            } else {
                film.env.reset(None);
            }
        }
        if step % options.every != 0 {
            continue;
        }
        offsets.clear();
        offsets.extend(
            film.env
                .world()
                .mover_positions()
                .zip(film.renderer.mover_origins())
                .map(|((_, p), o)| [p[0] - o[0], p[1] - o[1]]),
        );
        let pose = film.env.pose();
        let episode = film
            .env
            .episode_start_and_goal()
            .map(|(start, goal)| ([start.x, start.y], goal));
        film.shoot(pose, episode, &offsets, out)?;
    }
    Ok(film.frames)
}

/// A recorded trajectory (`trajectories.csv`'s points of one epoch) replayed on `map`: the
/// robot at each point, its rays as its sensors would see from there, a collision point ending
/// the trail. The file records no mover positions, so moving obstacles stay where the map places
/// them. At most `options.steps` points; a frame every `options.every`-th.
///
/// Under a goal task `task`, `goals` holds each point's episode (a goal run's extra columns)
/// and each frame shows that episode's goal and shortest path, a new episode clearing the
/// trail; empty, no goal is drawn (a run recorded before trajectories held them).
pub fn animate_trajectory(
    map: &Map,
    config: &EnvConfig,
    task: &TaskConfig,
    points: &[TrajectoryPoint],
    goals: &[TrajectoryGoal],
    options: &AnimationOptions,
    out: &mut dyn AnimationWriter,
) -> Result<usize> {
    if points.is_empty() {
        return Err(Error::InvalidArgument(
            "the trajectory has no points to draw".into(),
        ));
    }
    if !goals.is_empty() && goals.len() != points.len() {
        return Err(Error::InvalidArgument(format!(
            "expected one goal per trajectory point ({}), got {}",
            points.len(),
            goals.len()
        )));
    }
    // The replay only senses: its env needs no episodes, whatever the run's task.
    let shown = if goals.is_empty() {
        &TaskConfig::default()
    } else {
        task
    };
    let mut film = Film::new(map, config, &TaskConfig::default(), shown, options)?;
    for (i, p) in points.iter().take(options.steps).enumerate() {
        let episode = goals
            .get(i)
            .map(|g| ([g.start_x, g.start_y], [g.goal_x, g.goal_y]));
        let new_episode = i > 0 && episode.is_some() && goals.get(i - 1) != goals.get(i);
        film.moved_to([p.x, p.y], p.collision || new_episode);
        if i % options.every != 0 {
            continue;
        }
        // A pose where the body does not fit (a map other than the run's) keeps the rays of
        // the last pose that did.
        let pose = crate::world::Pose2::new(p.x, p.y, p.theta);
        film.env.set_pose(pose);
        film.shoot(pose, episode, &[], out)?;
    }
    Ok(film.frames)
}

/// What both animations share: one robot's env seeded from the options, a renderer for it, the
/// trail and the frames written; under a goal task, the episodes' paths.
struct Film {
    env: Env,
    renderer: FrameRenderer,
    /// The paths, the episode's, and the goals' reach radius.
    goals: Option<(GoalPaths, EpisodePath, Real)>,
    trail: Vec<[Real; 2]>,
    keep: usize,
    rgb: Vec<u8>,
    frames: usize,
}

impl Film {
    /// A film whose env runs `task` and whose frames show the goals of `shown` (a goal task's,
    /// or the wander task: none).
    fn new(
        map: &Map,
        config: &EnvConfig,
        task: &TaskConfig,
        shown: &TaskConfig,
        options: &AnimationOptions,
    ) -> Result<Film> {
        options.validate()?;
        let one_robot = EnvConfig {
            robots: 1,
            ..config.clone()
        };
        let mut env = Env::with_task(map, &one_robot, task)?;
        env.reset(Some(options.seed));
        let goals = if shown.is_goal() {
            let paths = GoalPaths::new(map, one_robot.robot.radius())?;
            Some((paths, EpisodePath::default(), shown.goal.radius))
        } else {
            None
        };
        Ok(Film {
            renderer: renderer_for(map, &one_robot, options.width)?,
            env,
            goals,
            trail: Vec::new(),
            keep: options.trail,
            rgb: Vec::new(),
            frames: 0,
        })
    }

    /// The robot is at `point` now; a collision clears the trail instead of extending it.
    fn moved_to(&mut self, point: [Real; 2], collided: bool) {
        if collided {
            self.trail.clear();
        } else {
            keep_last(&mut self.trail, self.keep, point);
        }
    }

    /// A frame of the robot at `pose` (its rays as the env senses now), of the goal task's
    /// episode from `episode`'s start to its goal (if any), and of the movers at `offsets`,
    /// written to `out`.
    fn shoot(
        &mut self,
        pose: crate::world::Pose2,
        episode: Option<([Real; 2], [Real; 2])>,
        offsets: &[[Real; 2]],
        out: &mut dyn AnimationWriter,
    ) -> Result<()> {
        // From the body's surface for either kind of sensor, as the renderer draws them.
        let distances = self.env.sensor_distances();
        let robot = RobotView {
            pose,
            distances: &distances,
            trail: &self.trail,
        };
        let goal: Option<GoalView<'_>> = match (&mut self.goals, episode) {
            (Some((paths, path, radius)), Some((start, goal))) => {
                Some(path.view(paths, start, goal, *radius))
            }
            _ => None,
        };
        self.renderer
            .draw_with_goals(&[robot], goal.as_slice(), offsets)?;
        self.renderer.rgb_into(&mut self.rgb);
        out.add_frame(&self.rgb)?;
        self.frames += 1;
        Ok(())
    }
}

fn keep_last(trail: &mut Vec<[Real; 2]>, keep: usize, point: [Real; 2]) {
    if keep == 0 {
        return;
    }
    if trail.len() >= keep {
        trail.drain(..trail.len() + 1 - keep);
    }
    trail.push(point);
}
