//! Reference-free data: shots in spread-out directions and runs of shots that point at one
//! target while the device is rolled about its pointing axis (the layout of a DistoX or
//! SAP calibration, and of a field check of a probe).
//!
//! Frames: the body frame is the device's (for a probe, the probe frame P); the
//! accelerometer's error model `G' = Kg g + Og` is written in it, the magnetometer's
//! `M'' = Km m + Om` too (a rotation of the magnetometer against the body frame is part of
//! `Km`). The world frame is the reference frame N (north, east, down). The device points
//! along `p`, the named body axis `a` tilted by a small rotation (the laser is never
//! exactly on a sensor axis).
//!
//! A shot's attitude is built from the probe attitude of the model crate: with `Q` the
//! proper rotation taking the body frame to a frame whose z axis is `p` (a cyclic
//! permutation of the axes, then the misalignment undone), the body vectors are
//! `g = Q^T C [0, 0, 1]` and `m = Q^T C f` for `C = Rz(roll) Ry(INC) Rz(AZ)`. The pointing
//! direction in the world is then `[sin INC cos AZ, sin INC sin AZ, cos INC]` whatever the
//! roll, and the roll is a rotation about `p`.

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::seed::{Purpose, ShotStream, stream, uniform};
use crate::stand::{Simulator, Thermal, drifting, normal, probe_vectors};
use model::attitude::{Attitude, wrap_360_deg};
use model::{BodyAxis, ProbeErrors, Shot};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// How a set of shots is taken: `free` shots in spread-out directions, then `groups` runs
/// of `per_group` shots each at one target, rolled about the pointing axis by `roll_deg`
/// between successive shots.
///
/// The default is the layout SAP and DistoX users follow: 8 free shots, 2 groups of 8 at
/// targets 90 deg apart in azimuth and at moderate inclination, rolled by 45 deg (a full
/// turn per group), pointing along the body `z` axis exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShotsPattern {
    /// Free shots: pointing directions on a Fibonacci sphere (evenly spread over all
    /// directions) turned by a random rotation per device, each at a uniform random roll.
    pub free: usize,
    /// Number of targets (same-direction groups).
    pub groups: usize,
    /// Shots per group (>= 1 when `groups > 0`).
    pub per_group: usize,
    /// Roll between successive shots of a group, degrees, in [0, 360]; the first shot's
    /// roll is uniform random.
    pub roll_deg: f64,
    /// Interval of the targets' inclinations, degrees from vertical down (90 = level),
    /// within [0, 180]; each target's uniform in it.
    pub target_inc_deg: [f64; 2],
    /// Azimuth step between successive targets, degrees in [0, 360]; the first target's
    /// azimuth is uniform random.
    pub target_az_step_deg: f64,
    /// The body axis the device points along (`z` for a probe, `y` for a DistoX or SAP).
    pub pointing_axis: BodyAxis,
    /// Largest misalignment of the pointing direction against the named body axis,
    /// degrees in [0, 10]: per device, an angle uniform in `[0, max]` in a uniform direction.
    pub pointing_misalignment_deg: f64,
}

impl Default for ShotsPattern {
    fn default() -> Self {
        Self {
            free: 8,
            groups: 2,
            per_group: 8,
            roll_deg: 45.0,
            target_inc_deg: [60.0, 120.0],
            target_az_step_deg: 90.0,
            pointing_axis: BodyAxis::Z,
            pointing_misalignment_deg: 0.0,
        }
    }
}

impl ShotsPattern {
    /// The default layout with the pointing axis misaligned by up to 1 deg, for the
    /// low-cost MEMS device of [`Scenario::field_mems`].
    pub fn field_mems() -> Self {
        Self {
            pointing_misalignment_deg: 1.0,
            ..Self::default()
        }
    }

    /// Total number of shots, `free + groups * per_group` (saturating at `usize::MAX`, so
    /// that an absurd layout is a size to refuse, never an overflow).
    pub fn len(&self) -> usize {
        self.free
            .saturating_add(self.groups.saturating_mul(self.per_group))
    }

    /// No shots at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Check every setting; the first impossible one is an error naming its key
    /// (`shots.<field>`, the `[shots]` table of an experiment TOML).
    pub fn validate(&self) -> Result<()> {
        if self.groups > u32::MAX as usize {
            return Err(Error::OutOfRange {
                key: "shots.groups".into(),
                lo: 0.0,
                hi: u32::MAX as f64,
                value: self.groups as f64,
            });
        }
        if self.groups > 0 && self.per_group == 0 {
            return Err(Error::ZeroCount {
                key: "shots.per_group".into(),
                value: 0,
            });
        }
        if self.is_empty() {
            return Err(Error::NoShots);
        }
        in_range("shots.roll_deg", self.roll_deg, 0.0, 360.0)?;
        let [lo, hi] = self.target_inc_deg;
        for v in [lo, hi] {
            finite("shots.target_inc_deg", v)?;
        }
        if lo > hi {
            return Err(Error::Reversed {
                key: "shots.target_inc_deg".into(),
                got_lo: lo,
                got_hi: hi,
            });
        }
        if lo < 0.0 || hi > 180.0 {
            return Err(Error::RangeOutside {
                key: "shots.target_inc_deg".into(),
                lo: 0.0,
                hi: 180.0,
                why: " (degrees from vertical down)",
                got_lo: lo,
                got_hi: hi,
            });
        }
        in_range(
            "shots.target_az_step_deg",
            self.target_az_step_deg,
            0.0,
            360.0,
        )?;
        in_range(
            "shots.pointing_misalignment_deg",
            self.pointing_misalignment_deg,
            0.0,
            10.0,
        )
    }
}

fn finite(key: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite {
            key: key.into(),
            value,
        })
    }
}

fn in_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    finite(key, value)?;
    if value < lo || value > hi {
        return Err(Error::OutOfRange {
            key: key.into(),
            lo,
            hi,
            value,
        });
    }
    Ok(())
}

/// What a simulated shot really was.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShotTruth {
    /// Inclination of the true world pointing direction, degrees from vertical down.
    pub inc_deg: f64,
    /// Azimuth of the true world pointing direction, degrees clockwise from magnetic north,
    /// in [0, 360).
    pub az_deg: f64,
    /// Roll about the pointing axis, degrees in [0, 360) (for a probe pointing along `z`
    /// with no misalignment: the gravity toolface).
    pub roll_deg: f64,
    /// The target of a grouped shot (the same as `Shot::group`), `None` for a free shot.
    pub target: Option<u32>,
    /// Ideal body-frame gravity, unit length.
    pub g: Vector3<f64>,
    /// Ideal body-frame earth field (magnitude B), before interference.
    pub m: Vector3<f64>,
    /// Raw accelerometer output without noise and quantisation.
    pub g_clean: Vector3<f64>,
    /// Raw magnetometer output without noise and quantisation.
    pub m_clean: Vector3<f64>,
    /// The sensor's own temperature, degC (see the scenario's temperature lag).
    pub sensor_temp_c: Option<f64>,
}

/// One simulated device's shots: free shots first, then the groups in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shots {
    /// The shots as a calibration sees them (noisy raw outputs, group, recorded
    /// temperature).
    pub shots: Vec<Shot>,
    /// The truth of each shot, in the same order.
    pub truth: Vec<ShotTruth>,
    /// The device's true sensor errors (`Km` includes the magnetometer's frame rotation).
    pub errors: ProbeErrors,
    /// The named pointing axis.
    pub pointing_axis: BodyAxis,
    /// The true pointing direction in the body frame (unit; the named axis when not
    /// misaligned).
    pub pointing: Vector3<f64>,
    /// The targets' true `(inc_deg, az_deg)`, one per group.
    pub targets: Vec<[f64; 2]>,
}

impl Shots {
    /// Number of shots.
    pub fn len(&self) -> usize {
        self.shots.len()
    }

    /// No shots.
    pub fn is_empty(&self) -> bool {
        self.shots.is_empty()
    }
}

/// The cyclic permutation taking the body frame to a frame whose z axis is `axis`:
/// rows are the new x, y, z axes in body coordinates.
fn permutation(axis: BodyAxis) -> Matrix3<f64> {
    match axis {
        BodyAxis::Z => Matrix3::identity(),
        // (x', y', z') = (z, x, y).
        BodyAxis::Y => Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        // (x', y', z') = (y, z, x).
        BodyAxis::X => Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
    }
}

/// The `i`-th of `n` points of the Fibonacci sphere: `z = 1 - (2 i + 1) / n`, longitude
/// `i` times the golden angle `pi (3 - sqrt 5)` (equal-area latitude bands, near-uniform
/// spread).
fn fibonacci(i: usize, n: usize) -> Vector3<f64> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (golden * i as f64).sin_cos();
    Vector3::new(r * c, r * s, z)
}

/// Inclination (from vertical down) and azimuth of a world direction, degrees.
fn inc_az_deg(d: &Vector3<f64>) -> (f64, f64) {
    let inc = d.x.hypot(d.y).atan2(d.z).to_degrees();
    let az = wrap_360_deg(d.y.atan2(d.x).to_degrees());
    (inc, az)
}

impl Simulator {
    /// One simulated device's shots for `seed`, with the scenario's true errors for `seed`
    /// (the same device as the scenario's stand and trial of that seed), noise,
    /// quantisation, temperature and interference. Validates `pattern`.
    pub fn shots(&self, pattern: &ShotsPattern, seed: u64) -> Result<Shots> {
        self.shots_with(&self.true_errors(seed), pattern, seed)
    }

    /// As [`Simulator::shots`] with your own true errors.
    pub fn shots_with(
        &self,
        truth: &ProbeErrors,
        pattern: &ShotsPattern,
        seed: u64,
    ) -> Result<Shots> {
        pattern.validate()?;
        crate::stand::check_truth(truth)?;
        let sc: &Scenario = self.scenario();
        let field = self.field();
        let n = pattern.len();
        let axis = pattern.pointing_axis;
        let a = axis.unit();

        // The device: the pointing misalignment (three uniforms whatever the magnitude).
        let mut dev = stream(seed, Purpose::Shots(ShotStream::Device));
        let angle = uniform(
            &mut dev,
            0.0,
            pattern.pointing_misalignment_deg.to_radians(),
        );
        let phi = uniform(&mut dev, 0.0, std::f64::consts::TAU);
        let perm = permutation(axis);
        // The two body axes after `a` in cyclic order: rows 0 and 1 of the permutation.
        let (b, c) = (
            perm.row(0).transpose().into_owned(),
            perm.row(1).transpose().into_owned(),
        );
        let tilt_axis = b * phi.cos() + c * phi.sin();
        let mis = Rotation3::new(tilt_axis * angle).into_inner();
        let pointing = mis * a;
        // Probe-like frame (z = pointing) to body: body = mis perm^T probe.
        let to_body = mis * perm.transpose();

        let (acc, mag) = drifting(sc, truth);
        let mut thermal = sc.temperature.as_ref().map(|t| Thermal::new(t, n));
        let axial = sc.interference.map_or(0.0, |i| i.axial);
        let (sg, sm) = (sc.noise.sigma_g, sc.noise.sigma_m);
        let quant = self.quantisers();

        // Free directions: a random rotation of the Fibonacci sphere (a uniform unit
        // quaternion from four normals), then one roll per shot.
        let mut free_rng = stream(seed, Purpose::Shots(ShotStream::FreeDirections));
        let q = nalgebra::Quaternion::new(
            normal(&mut free_rng),
            normal(&mut free_rng),
            normal(&mut free_rng),
            normal(&mut free_rng),
        );
        let spin = UnitQuaternion::from_quaternion(q);
        // Targets: the first azimuth, then per group its inclination and first roll.
        let mut tgt_rng = stream(seed, Purpose::Shots(ShotStream::Targets));
        let az0 = uniform(&mut tgt_rng, 0.0, 360.0);
        let targets: Vec<[f64; 3]> = (0..pattern.groups)
            .map(|k| {
                let inc = uniform(
                    &mut tgt_rng,
                    pattern.target_inc_deg[0],
                    pattern.target_inc_deg[1],
                );
                let roll0 = uniform(&mut tgt_rng, 0.0, 360.0);
                let az = wrap_360_deg(az0 + k as f64 * pattern.target_az_step_deg);
                [inc, az, roll0]
            })
            .collect();
        let mut noise_free = stream(seed, Purpose::Shots(ShotStream::FreeNoise));
        let mut noise_grp = stream(seed, Purpose::Shots(ShotStream::GroupNoise));
        let mut temp_free = stream(seed, Purpose::Shots(ShotStream::FreeTemperature));
        let mut temp_grp = stream(seed, Purpose::Shots(ShotStream::GroupTemperature));

        let mut out = Shots {
            shots: Vec::with_capacity(n),
            truth: Vec::with_capacity(n),
            errors: *truth,
            pointing_axis: axis,
            pointing,
            targets: targets.iter().map(|t| [t[0], t[1]]).collect(),
        };
        for i in 0..n {
            let (inc_deg, az_deg, roll_deg, target, noise_rng, temp_rng) = if i < pattern.free {
                let d = spin * fibonacci(i, pattern.free);
                let (inc, az) = inc_az_deg(&d);
                let roll = uniform(&mut free_rng, 0.0, 360.0);
                (inc, az, roll, None, &mut noise_free, &mut temp_free)
            } else {
                let j = i - pattern.free;
                let (k, r) = (j / pattern.per_group, j % pattern.per_group);
                let [inc, az, roll0] = targets[k];
                let roll = wrap_360_deg(roll0 + r as f64 * pattern.roll_deg);
                // `groups <= u32::MAX` is validated.
                (inc, az, roll, Some(k as u32), &mut noise_grp, &mut temp_grp)
            };
            let att = Attitude::from_degrees(inc_deg, az_deg, roll_deg);
            let (gp, mp) = probe_vectors(&att, &field);
            let g = to_body * gp;
            let m = to_body * mp;
            let m_seen = m + a * axial;

            let reading = thermal.as_mut().map(|t| t.next(i, temp_rng));
            let (dt, branch) = reading.map_or((0.0, 0.0), |r| (r.dt, r.branch));
            let g_clean = acc.apply(&g, dt, branch);
            let m_clean = mag.apply(&m_seen, dt, branch);
            let mut gn = g_clean;
            let mut mn = m_clean;
            for x in gn.iter_mut() {
                *x += sg * normal(noise_rng);
            }
            for x in mn.iter_mut() {
                *x += sm * normal(noise_rng);
            }
            if let Some(q) = &quant[0] {
                gn = q.apply(&gn);
            }
            if let Some(q) = &quant[1] {
                mn = q.apply(&mn);
            }
            out.shots.push(Shot {
                g: gn,
                m: mn,
                group: target,
                temp_c: reading.map(|r| r.recorded),
            });
            out.truth.push(ShotTruth {
                inc_deg,
                az_deg,
                roll_deg,
                target,
                g,
                m,
                g_clean,
                m_clean,
                sensor_temp_c: reading.map(|r| r.sensor),
            });
        }
        Ok(out)
    }
}

impl Scenario {
    /// One simulated device's shots for `seed` (see [`Simulator::shots`]). Validates the
    /// scenario; for many devices build a [`Simulator`] once.
    pub fn shots(&self, pattern: &ShotsPattern, seed: u64) -> Result<Shots> {
        Simulator::new(self)?.shots(pattern, seed)
    }
}
