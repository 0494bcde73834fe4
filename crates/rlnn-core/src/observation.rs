//! What the learner observes, built from the range sensors' readings: the newest reading,
//! optionally the readings of the steps before it (`history`) and each reading's change since
//! the last step (`deltas`), and the [`ObservationLayout`] that names every entry.
//!
//! The observation is one vector per robot. Its *sensor part* comes first and is
//! [`ObservationBuilder`]'s: the newest reading, then each older one, newest first, then the
//! deltas. Entries of other sources (a task's, such as a goal's) follow it. The sensor part is
//! the builder's only state: the next observation is made from the last one and a fresh
//! reading, so a checkpoint that keeps the observation keeps the history with it.

use serde::{Deserialize, Serialize};

use crate::sensors::{SensorConfig, SensorKind, SensorResponse};
use crate::{KeyDocs, Real, Result, refuse_if};

/// The most readings an observation stacks. Frame stacks in the field hold about 4; 32 is
/// 3.2 s of the paper's 0.1 s steps, more than a mover's approach across the sensors' range.
pub const MAX_HISTORY: usize = 32;

/// The most entries the sensor part holds: the network's widest layer
/// ([`MlpShape::MAX_LAYER`](crate::nn::MlpShape::MAX_LAYER)).
pub const MAX_SENSOR_ENTRIES: usize = 65_536;

/// The `[env.observation]` table: what the learner sees of its sensors beyond the newest
/// reading.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Readings stacked in the observation, the newest first, from 1 (the paper's one instant)
    /// to 32; after a reset, and after a collision puts the robot back at a start, every older
    /// one is the first reading.
    pub history: usize,
    /// Add each reading's change since the last step (newest minus the one before, in [-1, 1])
    /// after the readings.
    ///
    /// 0 after a reset or a return to a start.
    pub deltas: bool,
    /// Add the action taken last step, after every other entry: one entry per discrete action
    /// (1 for the one taken, 0 for the rest), or the two continuous numbers as clipped.
    ///
    /// All 0 after a reset or a return to a start. A reading does not say which way the robot
    /// was turning, so a greedy policy that cannot tell may turn back and forth for ever in
    /// front of an obstacle between it and its goal; the last action tells it. Left out of the
    /// resolved config when false.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub last_action: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig {
            history: 1,
            deltas: false,
            last_action: false,
        }
    }
}

impl ObservationConfig {
    /// Whether this is the paper's observation (one instant, no deltas, no last action): the
    /// config written back then leaves the table out.
    pub fn is_default(&self) -> bool {
        *self == ObservationConfig::default()
    }

    /// Entries of the sensor part for `readings` readings.
    pub fn sensor_len(&self, readings: usize) -> usize {
        readings * (self.history + usize::from(self.deltas))
    }

    /// Check every value for `readings` readings per step; errors name the key under `prefix`.
    pub fn validate(&self, prefix: &str, readings: usize) -> Result<()> {
        refuse_if(
            self.history == 0 || self.history > MAX_HISTORY,
            format!("{prefix}.history"),
            || {
                format!(
                    "must be in 1..={MAX_HISTORY} readings (1: the newest alone), got {}",
                    self.history
                )
            },
        )?;
        let len = self.sensor_len(readings);
        refuse_if(
            len > MAX_SENSOR_ENTRIES,
            format!("{prefix}.history"),
            || {
                format!(
                    "{} readings of {readings} entries{} make {len} entries, more than \
                 {MAX_SENSOR_ENTRIES}, the widest network layer",
                    self.history,
                    if self.deltas { " and their deltas" } else { "" }
                )
            },
        )
    }
}

/// How the next observation follows from the last one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// A step went by: the history ages by one reading.
    Step,
    /// The robot starts afresh (a reset, or a collision's return to a start): every older
    /// slot holds the new reading, and the deltas are 0.
    Start,
    /// The same step seen again (another robot was moved): the newest reading is replaced and
    /// the history kept.
    Again,
}

/// Writes the sensor part of observations: stacks readings, newest first, and their deltas.
#[derive(Clone, Debug)]
pub struct ObservationBuilder {
    readings: usize,
    history: usize,
    deltas: bool,
}

impl ObservationBuilder {
    /// A builder for `readings` readings per step; `config` must be valid.
    pub fn new(config: &ObservationConfig, readings: usize) -> ObservationBuilder {
        ObservationBuilder {
            readings,
            history: config.history,
            deltas: config.deltas,
        }
    }

    /// Readings per step.
    pub fn readings(&self) -> usize {
        self.readings
    }

    /// Entries of the sensor part: the first ones of every observation.
    pub fn sensor_len(&self) -> usize {
        self.readings * (self.history + usize::from(self.deltas))
    }

    /// Make `observation`'s next sensor part: `read` writes the fresh reading into the slice it
    /// is given (the newest slot), and the history and deltas follow from `sense`.
    /// `observation` holds the last one (any values for [`Sense::Start`]) and at least
    /// [`Self::sensor_len`] entries; later entries are left alone.
    pub fn observe(&self, observation: &mut [Real], sense: Sense, read: impl FnOnce(&mut [Real])) {
        let n = self.readings;
        if self.history == 1 && !self.deltas {
            // The paper's observation: the fresh reading alone, whatever `sense` says.
            return read(&mut observation[..n]);
        }
        let stacked = n * self.history;
        let (readings, rest) = observation.split_at_mut(stacked);
        let deltas = &mut rest[..if self.deltas { n } else { 0 }];
        match sense {
            Sense::Step => {
                // The deltas' slot holds the last newest reading until the fresh one is in.
                deltas.copy_from_slice(&readings[..deltas.len()]);
                readings.copy_within(..stacked - n, n);
                read(&mut readings[..n]);
                for (d, now) in deltas.iter_mut().zip(&readings[..n]) {
                    *d = now - *d;
                }
            }
            Sense::Start => {
                read(&mut readings[..n]);
                let (newest, older) = readings.split_at_mut(n);
                for slot in older.chunks_exact_mut(n) {
                    slot.copy_from_slice(newest);
                }
                deltas.fill(0.0);
            }
            Sense::Again => {
                // The change since the last step is kept: the delta moves with the reading.
                for (d, was) in deltas.iter_mut().zip(&readings[..n]) {
                    *d -= was;
                }
                read(&mut readings[..n]);
                for (d, now) in deltas.iter_mut().zip(&readings[..n]) {
                    *d += now;
                }
            }
        }
    }
}

/// Where an observation entry comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EntrySource {
    /// A sensor's reading this step.
    Sensor,
    /// A sensor's reading `age` steps ago (`history` > 1).
    History,
    /// A sensor's reading minus its reading a step ago (`deltas`).
    Delta,
    /// A goal task's goal, seen from the robot (`[task] kind = "goal"`).
    Goal,
    /// The action taken last step (`last_action`).
    Action,
}

impl EntrySource {
    /// The lowercase name of layouts and policy cards.
    pub fn name(self) -> &'static str {
        match self {
            EntrySource::Sensor => "sensor",
            EntrySource::History => "history",
            EntrySource::Delta => "delta",
            EntrySource::Goal => "goal",
            EntrySource::Action => "action",
        }
    }
}

/// One entry of the observation vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservationEntry {
    /// A unique name: `ir3`, `beam17`, `ir3_prev1` (a step ago), `d_ir3` (its delta).
    pub name: String,
    /// Where it comes from.
    pub source: EntrySource,
    /// The sensor reading's index (0-based) it is made from, if any.
    pub reading: Option<usize>,
    /// Steps ago of the reading it holds (0: this step's).
    pub age: usize,
    /// The bearing in degrees from the heading, counter-clockwise, of its sensor, if any.
    pub angle_deg: Option<Real>,
    /// The unit of the quantity before scaling.
    pub unit: String,
    /// How the quantity becomes the entry, e.g. `distance / 0.8 m`.
    pub scale: String,
    /// The least value the entry takes.
    pub low: Real,
    /// The greatest value the entry takes.
    pub high: Real,
}

/// Every entry of an observation vector, in order.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ObservationLayout {
    /// The entries, one per value of the observation.
    pub entries: Vec<ObservationEntry>,
}

impl ObservationLayout {
    /// The sensor part of the observation of `sensors` under `observation` (both valid).
    pub fn of_sensors(
        sensors: &SensorConfig,
        observation: &ObservationConfig,
    ) -> ObservationLayout {
        let angles = sensors.reading_angles_deg();
        let (prefix, reading_scale) = match sensors.kind {
            SensorKind::Ir => {
                let distance = format!("distance from the body's surface / {} m", sensors.range);
                let scale = match sensors.response {
                    SensorResponse::Linear => distance,
                    SensorResponse::InverseSquare => format!(
                        "1 - (i(x) - i(1)) / (i(0) - i(1)), i(x) = 1 / (x + 0.1)^2, x = {distance}"
                    ),
                };
                ("ir", scale)
            }
            SensorKind::Lidar => (
                "beam",
                format!("distance from the centre / {} m", sensors.range_m),
            ),
        };
        let clipped = format!("{reading_scale}, clipped to [0, 1]");
        let entry = |k: usize, source, age: usize, name: String, scale: &str| ObservationEntry {
            name,
            source,
            reading: Some(k),
            age,
            angle_deg: Some(angles[k]),
            unit: "m".to_string(),
            scale: scale.to_string(),
            low: if source == EntrySource::Delta {
                -1.0
            } else {
                0.0
            },
            high: 1.0,
        };
        let history = observation.history;
        let mut entries = Vec::with_capacity(observation.sensor_len(angles.len()));
        for age in 0..history {
            for k in 0..angles.len() {
                entries.push(if age == 0 {
                    entry(k, EntrySource::Sensor, 0, format!("{prefix}{k}"), &clipped)
                } else {
                    entry(
                        k,
                        EntrySource::History,
                        age,
                        format!("{prefix}{k}_prev{age}"),
                        &clipped,
                    )
                });
            }
        }
        if observation.deltas {
            let delta =
                format!("({reading_scale}) now minus a step ago, in [-1, 1]; 0 after a reset");
            for k in 0..angles.len() {
                entries.push(entry(
                    k,
                    EntrySource::Delta,
                    0,
                    format!("d_{prefix}{k}"),
                    &delta,
                ));
            }
        }
        ObservationLayout { entries }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether it has no entries (never, for a valid config).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn builder(history: usize, deltas: bool) -> ObservationBuilder {
        ObservationBuilder::new(
            &ObservationConfig {
                history,
                deltas,
                ..ObservationConfig::default()
            },
            2,
        )
    }

    #[test]
    fn the_default_observation_is_the_reading_itself() {
        let b = builder(1, false);
        let mut obs = vec![9.0; 2];
        b.observe(&mut obs, Sense::Step, |r| r.copy_from_slice(&[0.25, 0.5]));
        assert_eq!(obs, [0.25, 0.5]);
    }

    #[test]
    fn deltas_without_history_follow_from_the_last_observation() {
        let b = builder(1, true);
        let mut obs = vec![0.0; 4];
        b.observe(&mut obs, Sense::Start, |r| r.copy_from_slice(&[0.5, 1.0]));
        assert_eq!(obs, [0.5, 1.0, 0.0, 0.0]);
        b.observe(&mut obs, Sense::Step, |r| r.copy_from_slice(&[0.25, 1.0]));
        assert_eq!(obs, [0.25, 1.0, -0.25, 0.0]);
        b.observe(&mut obs, Sense::Again, |r| r.copy_from_slice(&[0.125, 1.0]));
        assert_eq!(obs, [0.125, 1.0, -0.375, 0.0]);
    }

    #[test]
    fn entries_after_the_sensor_part_are_left_alone() {
        let b = builder(2, false);
        let mut obs = vec![7.0; 5];
        b.observe(&mut obs, Sense::Start, |r| r.copy_from_slice(&[0.5, 1.0]));
        assert_eq!(obs, [0.5, 1.0, 0.5, 1.0, 7.0]);
    }
}
