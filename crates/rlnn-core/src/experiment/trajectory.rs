//! Trajectories (paper Figure 7): the poses and collision points of chosen epochs.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::csv_rows::{csv_text, read_csv};
use crate::world::Pose2;
use crate::{Real, Result};

/// Which part of an epoch a trajectory is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrajectoryKind {
    /// The epoch's longest collision-free stretch, with the collision that ended it (Figure 7a).
    Longest,
    /// Every pose of the epoch, collisions marked (Figure 7b).
    Full,
}

impl TrajectoryKind {
    /// Name in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::Longest => "longest",
            TrajectoryKind::Full => "full",
        }
    }
}

/// One recorded pose: where the robot was after step `step` of the epoch, or, with
/// `collision`, where it was when a move hit something.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// 1-based step in the epoch (0: the pose the epoch began in).
    pub step: u32,
    /// x in metres.
    pub x: Real,
    /// y in metres.
    pub y: Real,
    /// Heading in radians.
    pub theta: Real,
    /// This point is a collision (the robot then went back to the start). `1` or `0` in
    /// `trajectories.csv`.
    #[serde(deserialize_with = "super::csv_rows::flag")]
    pub collision: bool,
}

/// The goal task's episode a recorded point belongs to: its start and its goal, metres. A goal
/// run's `trajectories.csv` holds them after each point's columns (a wander run's has none),
/// so that a replay shows the goal of each moment and the shortest path to it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryGoal {
    /// The episode's start, x.
    pub start_x: Real,
    /// The episode's start, y.
    pub start_y: Real,
    /// The episode's goal, x.
    pub goal_x: Real,
    /// The episode's goal, y.
    pub goal_y: Real,
}

/// The recorded poses of one epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// 1-based epoch.
    pub epoch: usize,
    /// What was recorded.
    pub kind: TrajectoryKind,
    /// The points, in time order.
    pub points: Vec<TrajectoryPoint>,
}

/// The columns a row of `trajectories.csv` has before its point's.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct TrajectoryColumns {
    epoch: usize,
    kind: TrajectoryKind,
}

impl Default for TrajectoryColumns {
    fn default() -> Self {
        TrajectoryColumns {
            epoch: 0,
            kind: TrajectoryKind::Longest,
        }
    }
}

/// A row of `trajectories.csv`: one point of one trajectory.
type TrajectoryRow = (TrajectoryColumns, TrajectoryPoint);

/// All trajectories as one CSV table, one row per point.
pub fn trajectories_csv(trajectories: &[Trajectory]) -> String {
    let rows: Vec<TrajectoryRow> = trajectories
        .iter()
        .flat_map(|t| {
            let columns = TrajectoryColumns {
                epoch: t.epoch,
                kind: t.kind,
            };
            t.points.iter().map(move |p| (columns, *p))
        })
        .collect();
    csv_text(&rows)
}

/// A goal run's trajectories as one CSV table: [`trajectories_csv`]'s rows, each followed by
/// the point's episode (`goals[i][j]` is trajectory `i`'s point `j`'s). A trajectory without
/// its episodes (recorded before a resume from a checkpoint that held none) has NaN there.
pub fn goal_trajectories_csv(trajectories: &[Trajectory], goals: &[Vec<TrajectoryGoal>]) -> String {
    let unknown = TrajectoryGoal {
        start_x: Real::NAN,
        start_y: Real::NAN,
        goal_x: Real::NAN,
        goal_y: Real::NAN,
    };
    let rows: Vec<GoalTrajectoryRow> = trajectories
        .iter()
        .enumerate()
        .flat_map(|(i, t)| {
            let columns = TrajectoryColumns {
                epoch: t.epoch,
                kind: t.kind,
            };
            let goals = goals.get(i).map_or(&[][..], Vec::as_slice);
            t.points
                .iter()
                .enumerate()
                .map(move |(j, p)| (columns, *p, goals.get(j).copied().unwrap_or(unknown)))
        })
        .collect();
    csv_text(&rows)
}

/// A row of a goal run's `trajectories.csv`: a point and its episode.
type GoalTrajectoryRow = (TrajectoryColumns, TrajectoryPoint, TrajectoryGoal);

/// A goal run's `trajectories.csv` back into trajectories and each point's episode, as
/// [`goal_trajectories_csv`] writes it; a file without the episode columns (written before
/// trajectories held them) reads as [`read_trajectories`] does, with no episodes.
pub(crate) fn read_goal_trajectories(
    path: &Path,
) -> Result<(Vec<Trajectory>, Vec<Vec<TrajectoryGoal>>)> {
    let text = crate::input::read_text(path)?;
    let header = text.lines().next().unwrap_or_default().trim();
    if header == super::csv_rows::csv_header::<TrajectoryRow>() {
        return Ok((read_trajectories(path)?, Vec::new()));
    }
    let mut out: Vec<(Trajectory, Vec<TrajectoryGoal>)> = Vec::new();
    for (TrajectoryColumns { epoch, kind }, point, goal) in read_csv::<GoalTrajectoryRow>(path)? {
        match out.last_mut() {
            Some((t, goals)) if t.epoch == epoch && t.kind == kind => {
                t.points.push(point);
                goals.push(goal);
            }
            _ => out.push((
                Trajectory {
                    epoch,
                    kind,
                    points: vec![point],
                },
                vec![goal],
            )),
        }
    }
    Ok(out.into_iter().unzip())
}

/// `trajectories.csv` back into trajectories: consecutive rows of one epoch and kind are one
/// trajectory, as [`trajectories_csv`] writes them.
pub(crate) fn read_trajectories(path: &Path) -> Result<Vec<Trajectory>> {
    let mut out: Vec<Trajectory> = Vec::new();
    for (TrajectoryColumns { epoch, kind }, point) in read_csv::<TrajectoryRow>(path)? {
        match out.last_mut() {
            Some(t) if t.epoch == epoch && t.kind == kind => t.points.push(point),
            _ => out.push(Trajectory {
                epoch,
                kind,
                points: vec![point],
            }),
        }
    }
    Ok(out)
}

/// Recorded points, and under a goal task each one's episode.
#[derive(Debug, Default)]
struct Stretch {
    points: Vec<TrajectoryPoint>,
    goals: Vec<TrajectoryGoal>,
}

impl Stretch {
    fn starting(first: TrajectoryPoint, goal: Option<TrajectoryGoal>) -> Stretch {
        let mut s = Stretch::default();
        s.push(first, goal);
        s
    }

    fn push(&mut self, point: TrajectoryPoint, goal: Option<TrajectoryGoal>) {
        self.points.push(point);
        self.goals.extend(goal);
    }

    fn len(&self) -> usize {
        self.points.len()
    }

    fn clear(&mut self) {
        self.points.clear();
        self.goals.clear();
    }
}

/// Records the trajectories of one epoch while it runs.
#[derive(Debug, Default)]
pub(crate) struct TrajectoryRecorder {
    longest: Option<(Stretch, Stretch)>,
    full: Option<Stretch>,
}

impl TrajectoryRecorder {
    /// Start an epoch beginning at `pose` in the goal task's episode `goal` (`None` under the
    /// wander task), recording what is asked.
    pub fn begin(&mut self, pose: Pose2, goal: Option<TrajectoryGoal>, longest: bool, full: bool) {
        let first = point(0, pose, false);
        self.longest = longest.then(|| (Stretch::starting(first, goal), Stretch::default()));
        self.full = full.then(|| Stretch::starting(first, goal));
    }

    pub fn is_recording(&self) -> bool {
        self.longest.is_some() || self.full.is_some()
    }

    /// Record step `step`: the pose after it, and where a collision happened if one did, in
    /// the goal task's episode `goal` (the one the step ended in, if it ended one).
    pub fn record(
        &mut self,
        step: u32,
        pose: Pose2,
        collision_at: Option<Pose2>,
        goal: Option<TrajectoryGoal>,
    ) {
        if let Some(points) = &mut self.full {
            if let Some(at) = collision_at {
                points.push(point(step, at, true), goal);
            }
            points.push(point(step, pose, false), goal);
        }
        if let Some((current, best)) = &mut self.longest {
            if let Some(at) = collision_at {
                current.push(point(step, at, true), goal);
                if current.len() > best.len() {
                    std::mem::swap(current, best);
                }
                current.clear();
            }
            current.push(point(step, pose, false), goal);
        }
    }

    /// The epoch's trajectories, each with its points' episodes (none under the wander task).
    pub fn finish(&mut self, epoch: usize) -> Vec<(Trajectory, Vec<TrajectoryGoal>)> {
        let mut out = Vec::new();
        if let Some((current, best)) = self.longest.take() {
            let kept = if current.len() > best.len() {
                current
            } else {
                best
            };
            out.push((
                Trajectory {
                    epoch,
                    kind: TrajectoryKind::Longest,
                    points: kept.points,
                },
                kept.goals,
            ));
        }
        if let Some(kept) = self.full.take() {
            out.push((
                Trajectory {
                    epoch,
                    kind: TrajectoryKind::Full,
                    points: kept.points,
                },
                kept.goals,
            ));
        }
        out
    }
}

impl TrajectoryGoal {
    /// The columns of an episode from `start` to `goal`.
    pub fn of((start, goal): (Pose2, [Real; 2])) -> TrajectoryGoal {
        TrajectoryGoal {
            start_x: start.x,
            start_y: start.y,
            goal_x: goal[0],
            goal_y: goal[1],
        }
    }
}

fn point(step: u32, pose: Pose2, collision: bool) -> TrajectoryPoint {
    TrajectoryPoint {
        step,
        x: pose.x,
        y: pose.y,
        theta: pose.theta,
        collision,
    }
}
