//! A robot's range sensors: the paper's ring of IR sensors (4.1) or a 2D LiDAR. Both read
//! distances along rays from the robot's centre, cast in one gathering query through
//! [`World::cast_rays`]; [`RangeSensors`] holds either.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::world::{Fan, Pose2, World};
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

/// Which sensor a robot carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// The paper's IR sensors at `angles_deg`, each reading from the body's surface [4.1].
    #[default]
    Ir,
    /// A 2D laser scanner: `beams` rays spread evenly over `fov_deg`, reading from the centre.
    Lidar,
}

impl SensorKind {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Ir => "ir",
            SensorKind::Lidar => "lidar",
        }
    }
}

/// The most beams a LiDAR casts: real 2D scanners give up to a few thousand points per scan.
pub const MAX_LIDAR_BEAMS: usize = 2048;

/// Where the sensors sit and how they respond: the `[env.sensors]` table, resolved.
///
/// Under `kind = "ir"` the IR keys apply and the LiDAR keys hold their defaults; under
/// `kind = "lidar"` the other way round (`noise_std` serves both). A file gives only its
/// kind's keys ([`SensorKeys`]), and the config written back holds only those, so an IR config
/// reads as it did before LiDARs existed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SensorKeys", into = "SensorKeys")]
pub struct SensorConfig {
    /// IR sensors or a LiDAR.
    pub kind: SensorKind,
    /// IR: sensor bearings in degrees from the heading, counter-clockwise.
    pub angles_deg: Vec<Real>,
    /// IR: largest distance a sensor detects from the body's surface, metres.
    pub range: Real,
    /// IR: distance to reading.
    pub response: SensorResponse,
    /// Both: Gaussian noise added to each reading (reading units); 0: off.
    pub noise_std: Real,
    /// IR: rays per sensor, the sensor reporting the nearest hit.
    pub beam_rays: usize,
    /// IR: full width of each sensor's cone in degrees.
    pub beam_width_deg: Real,
    /// LiDAR: beams per scan.
    pub beams: usize,
    /// LiDAR: field of view in degrees, centred on the heading.
    pub fov_deg: Real,
    /// LiDAR: largest distance a beam detects from the robot's centre, metres.
    pub range_m: Real,
    /// LiDAR: the chance that a beam reads its maximum (no return).
    pub dropout: Real,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            kind: SensorKind::Ir,
            angles_deg: vec![90.0, 45.0, 12.5, -12.5, -45.0, -90.0, -167.5, 167.5],
            range: 0.8,
            response: SensorResponse::Linear,
            noise_std: 0.0,
            // A 30 degree cone of three rays: IR emitters light a cone, not a line, and with
            // single rays a corner between two sensors' rays stays unseen until contact (with
            // single rays the trained RLNN keeps 1 to 3 collisions per epoch; see docs/RESULTS.md).
            beam_rays: 3,
            beam_width_deg: 30.0,
            // A full-circle scan at 2 degrees reaching 5 m: the scale of the small 2D scanners
            // (RPLIDAR, LDS-01) that point-goal navigation benchmarks simulate.
            beams: 180,
            fov_deg: 360.0,
            range_m: 5.0,
            dropout: 0.0,
        }
    }
}

/// The `[env.sensors]` table as a file writes it: every key optional, only one kind's keys
/// allowed. [`SensorConfig`] reads and writes itself through this form; its fields' docs are
/// what `rlnn config` prints.
#[derive(Clone, Debug, Default, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields)]
pub struct SensorKeys {
    /// Sensors: "ir", the paper's ring of IR sensors [4.1], or "lidar", a 2D laser scanner of
    /// evenly spread beams (absent: "ir").
    ///
    /// Each kind takes its own keys: `angles_deg`, `range`, `response`, `beam_rays` and
    /// `beam_width_deg` for IR; `beams`, `fov_deg`, `range_m` and `dropout` for a LiDAR;
    /// `noise_std` for both. A key of the other kind is refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<SensorKind>,
    /// IR: sensor bearings in degrees from the heading, counter-clockwise (Khepera layout: six
    /// front and sides, two back).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<Real>>,
    /// IR: largest distance a sensor detects from the body's surface, metres [4.2: 0.8].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<Real>,
    /// IR: distance to reading, "linear" (distance / range) or "inverse-square" (IR-like
    /// intensity). 1 = nothing in range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<SensorResponse>,
    /// LiDAR: beams per scan, 1 to 2048, spread evenly over fov_deg (the RLNN takes one input
    /// per beam).
    ///
    /// Beam `k` of `n` points at `(k - (n - 1) / 2) * step` degrees from the heading,
    /// counter-clockwise: `step = fov_deg / (n - 1)` spans the field of view edge to edge, and
    /// for a full circle `step = 360 / n`, so no beam is cast twice at +-180.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beams: Option<usize>,
    /// LiDAR: field of view in degrees, centred on the heading, in (0, 360].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fov_deg: Option<Real>,
    /// LiDAR: largest distance a beam detects, metres from the robot's centre; a reading is
    /// distance / range_m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range_m: Option<Real>,
    /// Gaussian noise added to each reading, IR or LiDAR (reading units); 0: off.
    ///
    /// The noise's standard deviation, added before clamping to [0, 1] and drawn from the robot's
    /// own seeded RNG.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_std: Option<Real>,
    /// IR: rays per sensor, spread over its cone; the sensor reports the nearest hit (1: an
    /// ideal ray).
    ///
    /// More than one model an IR emitter's cone of `beam_width_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_rays: Option<usize>,
    /// IR: full width of each sensor's cone in degrees.
    ///
    /// Used when `beam_rays > 1`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_width_deg: Option<Real>,
    /// LiDAR: the chance, in [0, 1], that a beam reads its maximum (1, no return), drawn from
    /// the robot's seeded RNG.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropout: Option<Real>,
}

impl KeyDocs for SensorConfig {
    fn key_docs() -> Vec<(String, &'static str)> {
        SensorKeys::key_docs()
    }
}

impl TryFrom<SensorKeys> for SensorConfig {
    type Error = String;

    /// The resolved sensors of a table; a key of the other kind is refused by name.
    fn try_from(keys: SensorKeys) -> std::result::Result<SensorConfig, String> {
        let d = SensorConfig::default();
        let kind = keys.kind.unwrap_or_default();
        let ir_keys = [
            ("angles_deg", keys.angles_deg.is_some()),
            ("range", keys.range.is_some()),
            ("response", keys.response.is_some()),
            ("beam_rays", keys.beam_rays.is_some()),
            ("beam_width_deg", keys.beam_width_deg.is_some()),
        ];
        let lidar_keys = [
            ("beams", keys.beams.is_some()),
            ("fov_deg", keys.fov_deg.is_some()),
            ("range_m", keys.range_m.is_some()),
            ("dropout", keys.dropout.is_some()),
        ];
        let (foreign, owner) = match kind {
            SensorKind::Ir => (lidar_keys.as_slice(), "a LiDAR's"),
            SensorKind::Lidar => (ir_keys.as_slice(), "the IR sensors'"),
        };
        if let Some((key, _)) = foreign.iter().find(|(_, given)| *given) {
            return Err(format!(
                "`{key}` is {owner} key, refused under kind = \"{}\" (which takes {})",
                kind.name(),
                match kind {
                    SensorKind::Ir => {
                        "angles_deg, range, response, noise_std, beam_rays and beam_width_deg; \
                         set kind = \"lidar\" for a LiDAR"
                    }
                    SensorKind::Lidar => "beams, fov_deg, range_m, noise_std and dropout",
                }
            ));
        }
        Ok(SensorConfig {
            kind,
            angles_deg: keys.angles_deg.unwrap_or(d.angles_deg),
            range: keys.range.unwrap_or(d.range),
            response: keys.response.unwrap_or(d.response),
            noise_std: keys.noise_std.unwrap_or(d.noise_std),
            beam_rays: keys.beam_rays.unwrap_or(d.beam_rays),
            beam_width_deg: keys.beam_width_deg.unwrap_or(d.beam_width_deg),
            beams: keys.beams.unwrap_or(d.beams),
            fov_deg: keys.fov_deg.unwrap_or(d.fov_deg),
            range_m: keys.range_m.unwrap_or(d.range_m),
            dropout: keys.dropout.unwrap_or(d.dropout),
        })
    }
}

impl From<SensorConfig> for SensorKeys {
    /// Every key of the config's kind, resolved; the other kind's left out (and `kind` too for
    /// IR, so an IR config writes the keys it always wrote).
    fn from(c: SensorConfig) -> SensorKeys {
        let common = SensorKeys {
            noise_std: Some(c.noise_std),
            ..SensorKeys::default()
        };
        match c.kind {
            SensorKind::Ir => SensorKeys {
                angles_deg: Some(c.angles_deg),
                range: Some(c.range),
                response: Some(c.response),
                beam_rays: Some(c.beam_rays),
                beam_width_deg: Some(c.beam_width_deg),
                ..common
            },
            SensorKind::Lidar => SensorKeys {
                kind: Some(SensorKind::Lidar),
                beams: Some(c.beams),
                fov_deg: Some(c.fov_deg),
                range_m: Some(c.range_m),
                dropout: Some(c.dropout),
                ..common
            },
        }
    }
}

impl SensorConfig {
    /// A LiDAR of `beams` beams over `fov_deg` degrees reaching `range_m` metres, noiseless.
    pub fn lidar(beams: usize, fov_deg: Real, range_m: Real) -> SensorConfig {
        SensorConfig {
            kind: SensorKind::Lidar,
            beams,
            fov_deg,
            range_m,
            ..SensorConfig::default()
        }
    }

    /// Number of readings per observation: one per IR sensor, or one per LiDAR beam.
    pub fn readings(&self) -> usize {
        match self.kind {
            SensorKind::Ir => self.angles_deg.len(),
            SensorKind::Lidar => self.beams,
        }
    }

    /// Each reading's bearing in degrees from the heading, counter-clockwise: the IR angles, or
    /// the LiDAR's beams (see [`SensorKeys::beams`]).
    pub fn reading_angles_deg(&self) -> Vec<Real> {
        match self.kind {
            SensorKind::Ir => self.angles_deg.clone(),
            SensorKind::Lidar => {
                let n = self.beams;
                let full = self.fov_deg >= 360.0;
                let step = if n < 2 {
                    0.0
                } else if full {
                    self.fov_deg / n as Real
                } else {
                    self.fov_deg / (n - 1) as Real
                };
                let centre = (n as Real - 1.0) / 2.0;
                (0..n).map(|k| (k as Real - centre) * step).collect()
            }
        }
    }

    /// How far each reading sees past the body's surface, metres: the cap of
    /// [`RangeSensors::distances`] and what a drawing of the sensors' reach uses (a LiDAR's
    /// range counts from the centre).
    pub fn reach_from_surface(&self, body_radius: Real) -> Real {
        match self.kind {
            SensorKind::Ir => self.range,
            SensorKind::Lidar => (self.range_m - body_radius).max(0.0),
        }
    }

    /// Rays cast per step.
    pub fn rays_per_step(&self) -> usize {
        match self.kind {
            SensorKind::Ir => self.angles_deg.len() * self.beam_rays,
            SensorKind::Lidar => self.beams,
        }
    }

    /// Check every value of the config's kind; errors name the key under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        match self.kind {
            SensorKind::Ir => self.validate_ir(prefix),
            SensorKind::Lidar => self.validate_lidar(prefix),
        }
    }

    fn validate_ir(&self, prefix: &str) -> Result<()> {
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
        self.validate_noise(prefix)?;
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

    fn validate_noise(&self, prefix: &str) -> Result<()> {
        refuse_if(
            !(self.noise_std.is_finite() && self.noise_std >= 0.0),
            format!("{prefix}.noise_std"),
            || format!("must be >= 0, got {}", self.noise_std),
        )
    }

    fn validate_lidar(&self, prefix: &str) -> Result<()> {
        refuse_if(
            self.beams == 0 || self.beams > MAX_LIDAR_BEAMS,
            format!("{prefix}.beams"),
            || format!("need 1 to {MAX_LIDAR_BEAMS} beams, got {}", self.beams),
        )?;
        refuse_if(
            !(self.fov_deg.is_finite() && self.fov_deg > 0.0 && self.fov_deg <= 360.0),
            format!("{prefix}.fov_deg"),
            || format!("must be in (0, 360] degrees, got {}", self.fov_deg),
        )?;
        refuse_if(
            !(self.range_m.is_finite() && self.range_m > 0.0),
            format!("{prefix}.range_m"),
            || format!("must be a positive number of metres, got {}", self.range_m),
        )?;
        self.validate_noise(prefix)?;
        refuse_if(
            !(self.dropout.is_finite() && (0.0..=1.0).contains(&self.dropout)),
            format!("{prefix}.dropout"),
            || format!("must be a chance in [0, 1], got {}", self.dropout),
        )?;
        Ok(())
    }
}

/// One robot's sensors, IR or LiDAR: unit bearings in the body frame, each reading the nearest
/// hit along its rays, read against a [`World`].
#[derive(Clone, Debug)]
pub struct RangeSensors {
    /// Rays per reading (an IR sensor's cone; 1 for a LiDAR beam).
    rays: usize,
    /// Unit bearings in the body frame, `rays` consecutive ones per reading.
    bearings: Vec<[Real; 2]>,
    /// Where a reading's distance starts, metres from the centre: the body's surface for IR,
    /// the centre for a LiDAR.
    origin_offset: Real,
    body_radius: Real,
    /// The distance that reads 1.
    range: Real,
    response: SensorResponse,
    noise: Option<Normal<Real>>,
    dropout: Real,
    /// A LiDAR's beams in wedges, for its scan to cull neighbours by (None for IR).
    fan: Option<Fan>,
    // Scratch buffers, kept to read without allocating.
    world_dirs: Vec<[Real; 2]>,
    hits: Vec<Option<Real>>,
}

impl RangeSensors {
    /// Sensors for a body of radius `body_radius`; `config` must be valid.
    pub fn new(config: &SensorConfig, body_radius: Real) -> RangeSensors {
        let unit = |a: Real| {
            let (s, c) = a.to_radians().sin_cos();
            [c, s]
        };
        let (rays, bearings, origin_offset, range, response, dropout) = match config.kind {
            SensorKind::Ir => {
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
                    .map(unit)
                    .collect();
                (
                    rays,
                    bearings,
                    body_radius,
                    config.range,
                    config.response,
                    0.0,
                )
            }
            SensorKind::Lidar => (
                1,
                config.reading_angles_deg().into_iter().map(unit).collect(),
                0.0,
                config.range_m,
                SensorResponse::Linear,
                config.dropout,
            ),
        };
        let n = bearings.len();
        let fan = match config.kind {
            SensorKind::Ir => None,
            SensorKind::Lidar => Fan::new(&config.reading_angles_deg(), origin_offset + range),
        };
        RangeSensors {
            fan,
            noise: (config.noise_std > 0.0)
                .then(|| Normal::new(0.0, config.noise_std).expect("validated std")),
            rays,
            bearings,
            origin_offset,
            body_radius,
            range,
            response,
            dropout,
            world_dirs: vec![[0.0; 2]; n],
            hits: vec![None; n],
        }
    }

    /// Number of readings.
    pub fn len(&self) -> usize {
        self.bearings.len() / self.rays
    }

    /// Whether there are no readings (never, for a validated config).
    pub fn is_empty(&self) -> bool {
        self.bearings.is_empty()
    }

    /// Distances from the body's surface to the nearest obstacle along each reading's rays,
    /// capped at what the sensor sees past the surface ([`SensorConfig::reach_from_surface`]:
    /// nothing seen), into `out`: what drawings show, for either kind.
    pub fn distances(&mut self, world: &World, pose: Pose2, out: &mut [Real]) {
        self.measure(world, pose, out);
        if self.origin_offset != self.body_radius {
            // A LiDAR measures from the centre.
            let reach = (self.range - self.body_radius).max(0.0);
            for d in out.iter_mut() {
                *d = (*d - self.body_radius).clamp(0.0, reach);
            }
        }
    }

    /// Distances from the readings' origin (the surface for IR, the centre for a LiDAR) to the
    /// nearest obstacle along each reading's rays, capped at the range, into `out`.
    /// How far the rays reach from the robot's centre (the offset plus the range).
    pub fn reach(&self) -> Real {
        self.origin_offset + self.range
    }

    fn measure(&mut self, world: &World, pose: Pose2, out: &mut [Real]) {
        let (s, c) = pose.theta.sin_cos();
        for (w, b) in self.world_dirs.iter_mut().zip(&self.bearings) {
            *w = [c * b[0] - s * b[1], s * b[0] + c * b[1]];
        }
        // Rays start at the centre (always free: the body never overlaps anything) and reach
        // the offset plus the range; one gathering query serves the whole scan.
        let (origin, reach) = ([pose.x, pose.y], self.reach());
        match &mut self.fan {
            Some(fan) => {
                fan.turn(s, c);
                world.cast_fan(origin, &self.world_dirs, fan, reach, &mut self.hits);
            }
            None => world.cast_rays(origin, &self.world_dirs, reach, &mut self.hits),
        }
        let (offset, range) = (self.origin_offset, self.range);
        if self.rays == 1 {
            // A LiDAR's reading is its one ray's hit: the fold below over a single ray.
            for (d, hit) in out.iter_mut().zip(&self.hits) {
                let nearest = hit.map_or(Real::INFINITY, |t| Real::INFINITY.min(t));
                *d = (nearest - offset).clamp(0.0, range);
            }
            return;
        }
        for (d, hits) in out.iter_mut().zip(self.hits.chunks_exact(self.rays)) {
            let nearest = hits.iter().flatten().fold(Real::INFINITY, |m, t| m.min(*t));
            *d = (nearest - offset).clamp(0.0, range);
        }
    }

    /// Normalised readings in [0, 1] (1 = nothing in range), with noise and dropout if
    /// configured. Each reading draws one normal sample when noisy, then one uniform when
    /// beams drop out, so a stream's draws do not depend on what the beams saw.
    pub fn read(&mut self, world: &World, pose: Pose2, rng: &mut impl Rng, out: &mut [Real]) {
        self.measure(world, pose, out);
        for v in out.iter_mut() {
            let mut reading = normalise(self.response, *v, self.range);
            if let Some(noise) = &self.noise {
                reading += noise.sample(rng);
            }
            if self.dropout > 0.0 && rng.random::<Real>() < self.dropout {
                reading = 1.0;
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
