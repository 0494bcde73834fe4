//! What a step returns for each robot.

use crate::Real;
use crate::world::Pose2;

/// What one step did to one robot (the observation after it is [`Env::observation`](super::Env::observation), or
/// [`Swarm::observation`](crate::swarm::Swarm::observation)).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StepOutcome {
    /// Reward of eq. 5.
    pub reward: Real,
    /// The robot collided: its move would have overlapped a wall, an obstacle or a robot, or
    /// another robot moved into it.
    pub collided: bool,
    /// The collision was with another robot (counted in `collided` too).
    pub robot_collision: bool,
    /// The episode ended: a collision with [`CollisionResponse::EndEpisode`](super::CollisionResponse::EndEpisode),
    /// or a goal task's goal reached.
    pub terminated: bool,
    /// A goal task's episode ran out of steps (`task.max_steps`) without ending; never under
    /// the wander task.
    pub truncated: bool,
    /// The robot's pose after the step (after the return to start, on a collision).
    pub pose: Pose2,
    /// Where the robot was when it collided: the pose from which the refused move started.
    pub collision_pose: Option<Pose2>,
}
