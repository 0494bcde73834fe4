//! Animations of one robot: a policy rolled out on a map ([`animate_policy`]), or a recorded
//! trajectory replayed ([`animate_trajectory`]), each frame drawn by a [`FrameRenderer`].

use super::frame::{FrameRenderer, RobotView};
use super::video::AnimationWriter;
use crate::env::{Action, Env, EnvConfig};
use crate::experiment::TrajectoryPoint;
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

impl AnimationOptions {
    fn validate(&self) -> Result<()> {
        if self.steps == 0 || self.every == 0 {
            return Err(Error::InvalidArgument(format!(
                "an animation needs at least 1 step and a frame every 1 or more steps, got {} steps, a frame every {}",
                self.steps, self.every
            )));
        }
        Ok(())
    }
}

/// A renderer of `map` for the robot and sensors of `config`.
pub fn renderer_for(map: &Map, config: &EnvConfig, width: u32) -> Result<FrameRenderer> {
    FrameRenderer::new(
        map,
        config.robot.radius(),
        &config.sensors.angles_deg,
        config.sensors.range,
        width,
    )
}

/// One robot on `map` acting by `policy` (observation in, action index out) for
/// `options.steps` steps from the map's start, the env seeded with `options.seed`; a frame of
/// every `options.every`-th step goes to `out`. A collision clears the trail. Returns the
/// number of frames.
pub fn animate_policy(
    map: &Map,
    config: &EnvConfig,
    mut policy: impl FnMut(&[Real]) -> usize,
    options: &AnimationOptions,
    out: &mut dyn AnimationWriter,
) -> Result<usize> {
    options.validate()?;
    let one_robot = EnvConfig {
        robots: 1,
        ..config.clone()
    };
    let mut env = Env::new(map, &one_robot)?;
    env.reset(Some(options.seed));
    let mut renderer = renderer_for(map, &one_robot, options.width)?;
    let (mut trail, mut rgb, mut offsets) = (Vec::new(), Vec::new(), Vec::new());
    let mut frames = 0;
    for step in 0..options.steps {
        let action = policy(env.observation());
        let action = *Action::ALL.get(action).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "the policy chose action {action}; actions are 0..=4"
            ))
        })?;
        let (_, outcome) = env.step(action);
        if outcome.collided {
            trail.clear();
        } else {
            keep_last(&mut trail, options.trail, [outcome.pose.x, outcome.pose.y]);
        }
        if outcome.terminated {
            env.reset(None);
        }
        if step % options.every != 0 {
            continue;
        }
        offsets.clear();
        offsets.extend(
            env.world()
                .mover_positions()
                .zip(renderer.mover_origins())
                .map(|((_, p), o)| [p[0] - o[0], p[1] - o[1]]),
        );
        let distances = env.sensor_distances();
        let robot = RobotView {
            pose: env.pose(),
            distances: &distances,
            trail: &trail,
        };
        renderer.draw(&[robot], &offsets)?;
        renderer.rgb_into(&mut rgb);
        out.add_frame(&rgb)?;
        frames += 1;
    }
    Ok(frames)
}

/// A recorded trajectory (`trajectories.csv`'s points of one epoch) replayed on `map`: the
/// robot at each point, its rays as its sensors would see from there, a collision point ending
/// the trail. The file records no mover positions, so moving obstacles stay where the map places
/// them. At most `options.steps` points; a frame every `options.every`-th.
pub fn animate_trajectory(
    map: &Map,
    config: &EnvConfig,
    points: &[TrajectoryPoint],
    options: &AnimationOptions,
    out: &mut dyn AnimationWriter,
) -> Result<usize> {
    options.validate()?;
    if points.is_empty() {
        return Err(Error::InvalidArgument(
            "the trajectory has no points to draw".into(),
        ));
    }
    let one_robot = EnvConfig {
        robots: 1,
        ..config.clone()
    };
    let mut env = Env::new(map, &one_robot)?;
    env.reset(Some(options.seed));
    let mut renderer = renderer_for(map, &one_robot, options.width)?;
    let (mut trail, mut rgb) = (Vec::new(), Vec::new());
    let mut frames = 0;
    for (i, p) in points.iter().take(options.steps).enumerate() {
        let pose = crate::world::Pose2::new(p.x, p.y, p.theta);
        if p.collision {
            trail.clear();
        } else {
            keep_last(&mut trail, options.trail, [p.x, p.y]);
        }
        if i % options.every != 0 {
            continue;
        }
        // A pose where the body does not fit (a map other than the run's) keeps the rays of
        // the last pose that did.
        env.set_pose(pose);
        let distances = env.sensor_distances();
        let robot = RobotView {
            pose,
            distances: &distances,
            trail: &trail,
        };
        renderer.draw(&[robot], &[])?;
        renderer.rgb_into(&mut rgb);
        out.add_frame(&rgb)?;
        frames += 1;
    }
    Ok(frames)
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
