//! How a moving obstacle moves (issue 15): the `[obstacles.motion]` table, its validation, and
//! the closed-form position of a waypoint path.
//!
//! A mover translates and never turns. Its reference point (a circle's or box's centre, a wall's
//! midpoint, a polygon's vertex mean) is what `points` and the reported poses place. Movers pass
//! through one another: they are scenery for the robot, not agents that avoid each other.

use serde::{Deserialize, Serialize};

use crate::Real;
use crate::error::MapFault;

/// The fastest a mover may go, in m/s: ten times the paper robot's top speed (0.5 m/s at the
/// default wheel speeds), and half a metre per 0.1 s step, about where a step-wise contact test
/// starts to miss a mover crossing the robot.
pub const MAX_MOVER_SPEED: Real = 5.0;

/// How far a waypoint's first point may sit from the obstacle's reference point, in metres.
const START_TOLERANCE: Real = 1e-3;

/// The motion of one obstacle. The `kind` key selects the variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// Along the polyline through `points` at constant speed, from `points[0]`, which must be
    /// where the obstacle is.
    Waypoints {
        /// At least two points `[x, y]`, inside the arena.
        points: Vec<[Real; 2]>,
        /// Metres per second along the path.
        speed: Real,
        /// What happens at the last point.
        #[serde(default)]
        mode: PathMode,
    },
    /// Straight lines at constant velocity, reflected off the walls, the static obstacles and the
    /// robot's start disc (so that a reset always finds the start clear).
    Bounce {
        /// `[vx, vy]` in m/s.
        velocity: [Real; 2],
    },
    /// Constant speed, the heading a random walk, reflected as `Bounce` is.
    RandomWalk {
        /// Metres per second.
        speed: Real,
        /// Standard deviation of the heading's change over one second, in degrees. The walk
        /// goes in straight legs and turns once a second (`TURN_SECONDS`), by a normal draw of
        /// this deviation, whatever the control step: a walker's legs are worked out ahead, not
        /// step by step (`world::movers`).
        #[serde(default = "Motion::default_turn_sd_deg")]
        turn_sd_deg: Real,
    },
}

/// What a waypoint mover does at its last point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PathMode {
    /// Straight back to the first point, and round again.
    #[default]
    Loop,
    /// Back along the path, reversing at each end.
    Pingpong,
}

impl Motion {
    fn default_turn_sd_deg() -> Real {
        30.0
    }

    /// The schema's name of this motion.
    pub fn kind(&self) -> &'static str {
        match self {
            Motion::Waypoints { .. } => "waypoints",
            Motion::Bounce { .. } => "bounce",
            Motion::RandomWalk { .. } => "random_walk",
        }
    }

    /// Whether the mover reflects off what it meets (bounce and random walk) rather than
    /// following a fixed path.
    pub fn reflects(&self) -> bool {
        !matches!(self, Motion::Waypoints { .. })
    }

    /// Check the values of the motion of an obstacle whose reference point is `at`, in an
    /// arena of `width` x `height` metres. An error's location is the key under `motion.`.
    /// Geometry against the rest of the map is the map's to check.
    pub(crate) fn check(
        &self,
        at: [Real; 2],
        width: Real,
        height: Real,
    ) -> std::result::Result<(), MapFault> {
        fn speed_ok(key: &str, speed: Real) -> std::result::Result<(), MapFault> {
            if speed.is_finite() && speed > 0.0 && speed <= MAX_MOVER_SPEED {
                Ok(())
            } else {
                Err(MapFault::new(
                    key,
                    format!(
                        "must be a speed above 0 and at most {MAX_MOVER_SPEED} m/s, got {speed}"
                    ),
                ))
            }
        }
        match self {
            Motion::Waypoints { points, speed, .. } => {
                speed_ok("speed", *speed)?;
                if points.len() < 2 {
                    return Err(MapFault::new(
                        "points",
                        format!("a path needs at least 2 waypoints, got {}", points.len()),
                    ));
                }
                for (j, p) in points.iter().enumerate() {
                    if !(p[0].is_finite() && p[1].is_finite()) {
                        return Err(MapFault::new(
                            format!("points[{j}]"),
                            format!("must be finite, got {p:?}"),
                        ));
                    }
                    if p[0] < 0.0 || p[0] > width || p[1] < 0.0 || p[1] > height {
                        return Err(MapFault::new(
                            format!("points[{j}]"),
                            format!(
                                "({}, {}) is outside the {width} x {height} m arena",
                                p[0], p[1]
                            ),
                        ));
                    }
                }
                let p0 = points[0];
                if (p0[0] - at[0]).hypot(p0[1] - at[1]) > START_TOLERANCE {
                    return Err(MapFault::new(
                        "points[0]",
                        format!(
                            "a mover starts at its first waypoint, but ({}, {}) is not where the \
                             obstacle is: its reference point is ({}, {})",
                            p0[0], p0[1], at[0], at[1]
                        ),
                    ));
                }
                if WaypointPath::new(points, PathMode::Pingpong).length == 0.0 {
                    return Err(MapFault::new(
                        "points",
                        "the waypoints are all the same point: the path has no length",
                    ));
                }
            }
            Motion::Bounce { velocity } => {
                if !(velocity[0].is_finite() && velocity[1].is_finite()) {
                    return Err(MapFault::new(
                        "velocity",
                        format!("must be finite, got {velocity:?}"),
                    ));
                }
                let speed = velocity[0].hypot(velocity[1]);
                if speed == 0.0 {
                    return Err(MapFault::new(
                        "velocity",
                        "must be nonzero: an obstacle that does not move needs no motion",
                    ));
                }
                if speed > MAX_MOVER_SPEED {
                    return Err(MapFault::new(
                        "velocity",
                        format!("its speed {speed} m/s is above the cap of {MAX_MOVER_SPEED} m/s"),
                    ));
                }
            }
            Motion::RandomWalk { speed, turn_sd_deg } => {
                speed_ok("speed", *speed)?;
                if !(turn_sd_deg.is_finite() && *turn_sd_deg >= 0.0) {
                    return Err(MapFault::new(
                        "turn_sd_deg",
                        format!("must be a finite number of degrees, 0 or more, got {turn_sd_deg}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A waypoint polyline with its cumulative lengths, for the position at any distance travelled.
/// Lengths are f64 so that a position after millions of steps is still exact to the millimetre.
#[derive(Clone, Debug)]
pub(crate) struct WaypointPath {
    /// The points, closed back to the first for [`PathMode::Loop`].
    points: Vec<[f64; 2]>,
    /// `cumulative[i]`: the length from `points[0]` to `points[i]`.
    cumulative: Vec<f64>,
    /// The length of one lap (loop) or of one way (pingpong).
    length: f64,
    mode: PathMode,
}

impl WaypointPath {
    pub(crate) fn new(points: &[[Real; 2]], mode: PathMode) -> WaypointPath {
        let mut points: Vec<[f64; 2]> = points.iter().map(|p| [p[0] as f64, p[1] as f64]).collect();
        if mode == PathMode::Loop {
            points.push(points[0]);
        }
        let mut cumulative = vec![0.0];
        for pair in points.windows(2) {
            let d = (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]);
            cumulative.push(cumulative.last().expect("starts with 0") + d);
        }
        let length = *cumulative.last().expect("starts with 0");
        WaypointPath {
            points,
            cumulative,
            length,
            mode,
        }
    }

    /// The point reached after travelling `distance` metres from the first waypoint.
    pub(crate) fn position_at(&self, distance: f64) -> [Real; 2] {
        let s = match self.mode {
            PathMode::Loop => distance.rem_euclid(self.length),
            PathMode::Pingpong => {
                let u = distance.rem_euclid(2.0 * self.length);
                if u > self.length {
                    2.0 * self.length - u
                } else {
                    u
                }
            }
        };
        // The segment holding s: the last whose start is at or before it.
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .clamp(1, self.points.len() - 1)
            - 1;
        let span = self.cumulative[i + 1] - self.cumulative[i];
        let f = if span > 0.0 {
            (s - self.cumulative[i]) / span
        } else {
            0.0
        };
        let (a, b) = (self.points[i], self.points[i + 1]);
        [
            (a[0] + (b[0] - a[0]) * f) as Real,
            (a[1] + (b[1] - a[1]) * f) as Real,
        ]
    }

    /// The waypoints (the first again at the end of a loop).
    pub(crate) fn points(&self) -> impl Iterator<Item = [Real; 2]> + '_ {
        self.points.iter().map(|p| [p[0] as Real, p[1] as Real])
    }

    /// The larger side of the waypoints' bounding box, in metres.
    pub(crate) fn extent(&self) -> f64 {
        let (lo, hi) = self.points.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        (hi[0] - lo[0]).max(hi[1] - lo[1])
    }

    /// The waypoints passed between `from` and `to` metres travelled (exclusive).
    pub(crate) fn corners_between(
        &self,
        from: f64,
        to: f64,
    ) -> impl Iterator<Item = [Real; 2]> + '_ {
        // A corner's distance: `cumulative[i]` into each lap, and for pingpong also on the way
        // back, `2 * length - cumulative[i]`.
        let period = match self.mode {
            PathMode::Loop => self.length,
            PathMode::Pingpong => 2.0 * self.length,
        };
        let laps = (from / period).floor() as i64..=(to / period).floor() as i64;
        let back = self.mode == PathMode::Pingpong;
        // A loop's closing point is the next lap's first.
        let corners = self.points.len() - usize::from(!back);
        laps.flat_map(move |lap| {
            let base = lap as f64 * period;
            let out = self.cumulative[..corners].iter().map(move |&c| base + c);
            // The way back passes the inner points only: its ends are the way out's.
            let inner = if back { 1..self.points.len() - 1 } else { 0..0 };
            let home = self.cumulative[inner.clone()]
                .iter()
                .map(move |&c| base + period - c);
            out.zip(&self.points).chain(home.zip(&self.points[inner]))
        })
        .filter(move |(d, _)| *d > from && *d < to)
        .map(|(_, p)| [p[0] as Real, p[1] as Real])
    }

    /// The path's segments, as point pairs (the closing one included for a loop).
    pub(crate) fn segments(&self) -> impl Iterator<Item = ([Real; 2], [Real; 2])> + '_ {
        self.points.windows(2).map(|w| {
            (
                [w[0][0] as Real, w[0][1] as Real],
                [w[1][0] as Real, w[1][1] as Real],
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_loop_and_its_pingpong_are_where_the_arithmetic_says() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let lap = WaypointPath::new(&square, PathMode::Loop);
        assert_eq!(lap.length, 4.0);
        assert_eq!(lap.position_at(0.5), [0.5, 0.0]);
        assert_eq!(lap.position_at(1.5), [1.0, 0.5]);
        assert_eq!(lap.position_at(3.5), [0.0, 0.5]);
        assert_eq!(lap.position_at(4.25), [0.25, 0.0]);
        let back = WaypointPath::new(&square, PathMode::Pingpong);
        assert_eq!(back.length, 3.0);
        assert_eq!(back.position_at(3.0), [0.0, 1.0]);
        assert_eq!(back.position_at(3.5), [0.5, 1.0]);
        assert_eq!(back.position_at(5.75), [0.25, 0.0]);
        assert_eq!(back.position_at(6.0), [0.0, 0.0]);
    }

    #[test]
    fn the_corners_passed_between_two_distances_are_the_path_s_own() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let lap = WaypointPath::new(&square, PathMode::Loop);
        let between = |p: &WaypointPath, a, b| p.corners_between(a, b).collect::<Vec<_>>();
        assert_eq!(between(&lap, 0.5, 2.5), vec![[1.0, 0.0], [1.0, 1.0]]);
        // Round the end of a lap: the closing corner, the first point, the next.
        assert_eq!(between(&lap, 3.5, 5.5), vec![[0.0, 0.0], [1.0, 0.0]]);
        assert_eq!(
            between(&lap, 1.0, 2.0),
            Vec::<[Real; 2]>::new(),
            "exclusive"
        );
        let back = WaypointPath::new(&square, PathMode::Pingpong);
        // Out to the last point (3 m) and back past the one before it.
        assert_eq!(between(&back, 2.5, 4.5), vec![[0.0, 1.0], [1.0, 1.0]]);
        assert_eq!(between(&back, 5.5, 6.5), vec![[0.0, 0.0]]);
        assert_eq!(lap.extent(), 1.0);
    }

    #[test]
    fn repeated_points_make_empty_segments_that_cost_nothing() {
        let path = WaypointPath::new(&[[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]], PathMode::Pingpong);
        assert_eq!(path.position_at(1.0), [1.0, 0.0]);
        assert_eq!(path.position_at(0.0), [0.0, 0.0]);
    }
}
