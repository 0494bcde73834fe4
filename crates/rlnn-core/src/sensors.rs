//! The eight IR distance sensors (paper 4.1), each a ray cast through rapier's scene queries.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::world::{Pose2, World};
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// How a distance becomes the reading the learner sees; both give 1.0 for nothing in range and
/// 0.0 for an obstacle touching the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum SensorResponse {
    /// `distance / range`.
    #[default]
    Linear,
    /// One minus an IR-like intensity falling with the square of the distance, rescaled to
    /// [0, 1] over the range: readings change fast near obstacles and little far away.
    InverseSquare,
}

/// Where the sensors sit and how they respond.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Sensor bearings in degrees from the heading, counter-clockwise (Khepera layout: six front
    /// and sides, two back).
    pub angles_deg: Vec<Real>,
    /// Largest distance a sensor detects from the body's surface, metres [4.2: 0.8].
    pub range: Real,
    /// Distance to reading: "linear" (distance / range) or "inverse-square" (IR-like
    /// intensity). 1 = nothing in range.
    pub response: SensorResponse,
    /// Gaussian noise added to each reading (reading units); 0: off.
    ///
    /// The noise's standard deviation, added before clamping to [0, 1] and drawn from the env's own
    /// seeded RNG.
    pub noise_std: Real,
    /// Rays per sensor, spread over its cone; the sensor reports the nearest hit (1: an ideal ray).
    ///
    /// More than one model an IR emitter's cone of `beam_width_deg`.
    pub beam_rays: usize,
    /// Full width of each sensor's cone in degrees.
    ///
    /// Used when `beam_rays > 1`.
    pub beam_width_deg: Real,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            angles_deg: vec![90.0, 45.0, 12.5, -12.5, -45.0, -90.0, -167.5, 167.5],
            range: 0.8,
            response: SensorResponse::Linear,
            noise_std: 0.0,
            // A 30 degree cone of three rays: IR emitters light a cone, not a line, and with
            // single rays a corner between two sensors' rays stays unseen until contact (with
            // single rays the trained RLNN keeps 1 to 3 collisions per epoch; see docs/RESULTS.md).
            beam_rays: 3,
            beam_width_deg: 30.0,
        }
    }
}

impl SensorConfig {
    /// Check every value; errors name the key under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        refuse_if(
            self.angles_deg.is_empty() || self.angles_deg.len() > 64,
            format!("{prefix}.angles_deg"),
            || format!("need 1 to 64 sensors, got {}", self.angles_deg.len()),
        )?;
        if let Some(a) = self.angles_deg.iter().find(|a| !a.is_finite()) {
            return Err(Error::config(
                format!("{prefix}.angles_deg"),
                format!("angles must be finite, got {a}"),
            ));
        }
        refuse_if(
            !(self.range.is_finite() && self.range > 0.0),
            format!("{prefix}.range"),
            || format!("must be a positive number of metres, got {}", self.range),
        )?;
        refuse_if(
            !(self.noise_std.is_finite() && self.noise_std >= 0.0),
            format!("{prefix}.noise_std"),
            || format!("must be >= 0, got {}", self.noise_std),
        )?;
        refuse_if(
            self.beam_rays == 0 || self.beam_rays > 16,
            format!("{prefix}.beam_rays"),
            || format!("need 1 to 16 rays per sensor, got {}", self.beam_rays),
        )?;
        refuse_if(
            !(self.beam_width_deg.is_finite() && (0.0..=180.0).contains(&self.beam_width_deg)),
            format!("{prefix}.beam_width_deg"),
            || format!("must be in [0, 180] degrees, got {}", self.beam_width_deg),
        )?;
        Ok(())
    }
}

/// The sensor ring of one robot: bearings as unit vectors, read against a [`World`].
#[derive(Clone, Debug)]
pub struct IrSensors {
    config: SensorConfig,
    /// Rays per sensor.
    rays: usize,
    /// Unit bearings in the body frame, `rays` consecutive ones per sensor.
    bearings: Vec<[Real; 2]>,
    body_radius: Real,
    noise: Option<Normal<Real>>,
    // Scratch buffers, kept to read without allocating.
    world_dirs: Vec<[Real; 2]>,
    hits: Vec<Option<Real>>,
}

impl IrSensors {
    /// Sensors for a body of radius `body_radius`; `config` must be valid.
    pub fn new(config: &SensorConfig, body_radius: Real) -> IrSensors {
        let rays = config.beam_rays.max(1);
        let offsets: Vec<Real> = (0..rays)
            .map(|k| {
                if rays == 1 {
                    0.0
                } else {
                    config.beam_width_deg * (k as Real / (rays - 1) as Real - 0.5)
                }
            })
            .collect();
        let bearings: Vec<[Real; 2]> = config
            .angles_deg
            .iter()
            .flat_map(|a| offsets.iter().map(move |o| a + o))
            .map(|a| {
                let (s, c) = a.to_radians().sin_cos();
                [c, s]
            })
            .collect();
        let n = bearings.len();
        IrSensors {
            noise: (config.noise_std > 0.0)
                .then(|| Normal::new(0.0, config.noise_std).expect("validated std")),
            config: config.clone(),
            rays,
            bearings,
            body_radius,
            world_dirs: vec![[0.0; 2]; n],
            hits: vec![None; n],
        }
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.bearings.len() / self.rays
    }

    /// Whether there are no sensors (never, for a validated config).
    pub fn is_empty(&self) -> bool {
        self.bearings.is_empty()
    }

    /// Distances from the body's surface to the nearest obstacle along each sensor ray, capped
    /// at the range (`range` means nothing seen), into `out`.
    pub fn distances(&mut self, world: &World, pose: Pose2, out: &mut [Real]) {
        let (s, c) = pose.theta.sin_cos();
        for (w, b) in self.world_dirs.iter_mut().zip(&self.bearings) {
            *w = [c * b[0] - s * b[1], s * b[0] + c * b[1]];
        }
        // Rays start at the centre (always free: the body never overlaps anything) and reach
        // the radius plus the range; the sensor measures from the surface.
        let reach = self.body_radius + self.config.range;
        world.cast_rays([pose.x, pose.y], &self.world_dirs, reach, &mut self.hits);
        for (d, hits) in out.iter_mut().zip(self.hits.chunks_exact(self.rays)) {
            let nearest = hits.iter().flatten().fold(Real::INFINITY, |m, t| m.min(*t));
            *d = (nearest - self.body_radius).clamp(0.0, self.config.range);
        }
    }

    /// Normalised readings in [0, 1] (1 = nothing in range), with noise if configured.
    pub fn read(&mut self, world: &World, pose: Pose2, rng: &mut impl Rng, out: &mut [Real]) {
        self.distances(world, pose, out);
        let range = self.config.range;
        for v in out.iter_mut() {
            let mut reading = normalise(self.config.response, *v, range);
            if let Some(noise) = &self.noise {
                reading += noise.sample(rng);
            }
            *v = reading.clamp(0.0, 1.0);
        }
    }
}

/// Map a distance in [0, range] to a reading in [0, 1] under `response`.
pub fn normalise(response: SensorResponse, distance: Real, range: Real) -> Real {
    let x = (distance / range).clamp(0.0, 1.0);
    match response {
        SensorResponse::Linear => x,
        SensorResponse::InverseSquare => {
            // Intensity 1 / (x + x0)^2, rescaled so x = 0 reads 0 and x = 1 reads 1. The offset
            // x0 = 0.1 (8 cm at the paper's range) keeps the curve finite at contact.
            const X0: Real = 0.1;
            let i = |x: Real| 1.0 / ((x + X0) * (x + X0));
            let (i0, i1) = (i(0.0), i(1.0));
            1.0 - (i(x) - i1) / (i0 - i1)
        }
    }
}
