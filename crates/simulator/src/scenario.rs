//! The scenario: everything the calibration stand needs, as a person writes it in the
//! `[scenario]` table of an experiment TOML (degrees and raw units), with
//! [`Scenario::validate`].

use crate::error::{Error, Result};
use crate::pattern::Pattern;
use model::SensorErrors;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A calibration-stand scenario. `Scenario::default()` is the paper scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Dip of the earth field, degrees, positive down (default 60; a documented assumption).
    pub dip_deg: f64,
    /// Magnitude of the earth field B (default 1; a documented assumption).
    pub b: f64,
    /// Training positions per set (default 100).
    pub train_positions: usize,
    /// Test positions per set (default 25).
    pub test_positions: usize,
    /// The tilt set's pattern (default: INC uniform in (0, 120), AZ, TF in [0, 360)).
    pub tilt_set: Pattern,
    /// The azimuth set's pattern (default: INC uniform in (9, 120), AZ, TF in [0, 360)).
    pub azimuth_set: Pattern,
    /// The true sensor errors (default: the paper's).
    pub errors: TrueErrors,
    /// White Gaussian noise on each raw output.
    pub noise: Noise,
    /// ADC quantisation of the raw outputs (default: none).
    pub quantisation: Option<Quantisation>,
    /// Temperature drift of bias and scale (default: none).
    pub temperature: Option<Temperature>,
    /// Axial magnetic interference from the drill string (default: none).
    pub interference: Option<Interference>,
    /// Gaussian errors of the stand's recorded reference angles (default: none).
    pub reference_error: Option<ReferenceError>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scenario {
    /// The paper scenario (Xue & Zhang, section 4).
    pub fn paper() -> Self {
        Self {
            dip_deg: 60.0,
            b: 1.0,
            train_positions: 100,
            test_positions: 25,
            tilt_set: Pattern::paper_tilt(),
            azimuth_set: Pattern::paper_azimuth(),
            errors: TrueErrors::paper(),
            noise: Noise::default(),
            quantisation: None,
            temperature: None,
            interference: None,
            reference_error: None,
        }
    }
}

impl Scenario {
    /// A low-cost MEMS compass-and-clinometer in the field (DistoX, SAP, a drone or IMU):
    /// true errors uniform within [`BoundedSensor::mems_acc`] and
    /// [`BoundedSensor::mems_mag`] (misalignment to 2 deg, scale errors to 3 %, hard iron to
    /// 30 % of the field, the magnetometer rotated against the accelerometer by up to
    /// 2 deg), both sensors in units of their field (g and B = 1), dip 60 deg, and white
    /// noise of 0.1 deg of angle per component (`sigma = 0.1 deg in rad * scale`,
    /// `1.745e-3`). The stand settings are the paper's. Pair it with
    /// [`ShotsPattern::field_mems`](crate::ShotsPattern::field_mems).
    pub fn field_mems() -> Self {
        Self {
            errors: TrueErrors::Uniform {
                acc: BoundedSensor::mems_acc(),
                mag: BoundedSensor::mems_mag(),
            },
            noise: Noise {
                sigma_g: 1.745e-3,
                sigma_m: 1.745e-3,
            },
            ..Self::paper()
        }
    }
}

/// The true sensor errors of the simulated probe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrueErrors {
    /// Fixed K and O for each sensor.
    Given {
        /// Accelerometer `Kg`, `Og` (raw units per unit gravity).
        acc: GivenSensor,
        /// Magnetometer `Km`, `Om` (raw units per unit field B).
        mag: GivenSensor,
    },
    /// Drawn per seed from the errors stream, around nominal scales.
    Random {
        /// Accelerometer magnitudes (default: scale 9.8).
        #[serde(default = "RandomSensor::acc_default")]
        acc: RandomSensor,
        /// Magnetometer magnitudes (default: scale 0.65).
        #[serde(default = "RandomSensor::mag_default")]
        mag: RandomSensor,
    },
    /// Drawn per seed from the errors stream, each error uniform within its bound ("up
    /// to": the way device data sheets state them).
    Uniform {
        /// Accelerometer bounds.
        acc: BoundedSensor,
        /// Magnetometer bounds.
        mag: BoundedSensor,
    },
}

impl Default for TrueErrors {
    fn default() -> Self {
        Self::paper()
    }
}

impl TrueErrors {
    /// The paper's fitted values, used as the true errors.
    pub fn paper() -> Self {
        TrueErrors::Given {
            acc: GivenSensor {
                k: [
                    [9.8031, 0.0314, -0.0016],
                    [0.0314, 9.7955, -0.0445],
                    [-0.0016, -0.0445, 9.8040],
                ],
                o: [0.0098, 0.0053, 0.0021],
            },
            mag: GivenSensor {
                k: [
                    [0.6484, 0.0016, -0.0006],
                    [0.0016, 0.6485, -0.0023],
                    [-0.0006, -0.0023, 0.6552],
                ],
                o: [0.1542, 0.0771, 0.0308],
            },
        }
    }
}

/// One sensor's given `K` (rows) and `O`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GivenSensor {
    /// Sensitivity matrix, row by row.
    pub k: [[f64; 3]; 3],
    /// Offset.
    pub o: [f64; 3],
}

impl GivenSensor {
    /// As the model's [`SensorErrors`].
    pub fn to_sensor(&self) -> SensorErrors {
        let k = &self.k;
        SensorErrors::new(
            Matrix3::new(
                k[0][0], k[0][1], k[0][2], k[1][0], k[1][1], k[1][2], k[2][0], k[2][1], k[2][2],
            ),
            Vector3::from(self.o),
        )
    }
}

/// Magnitudes from which one sensor's true errors are drawn (see the README, "Random true
/// errors"): row r of K is `scale (1 + e_r) u_r`, with `e_r ~ N(0, (scale_rms_ppm 1e-6)^2)`
/// and `u_r` the unit sensitive axis, tilted from the nominal axis by an angle whose rms
/// over draws is `misalignment_rms_deg` (isotropic direction); O ~ N(0, bias_rms^2) per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSensor {
    /// Nominal scale (raw units per unit input): 9.8 for the accelerometer, 0.65 for the
    /// magnetometer (the paper's units).
    pub scale: f64,
    /// RMS scale-factor error of each axis, ppm.
    #[serde(default)]
    pub scale_rms_ppm: f64,
    /// RMS misalignment angle of each sensitive axis, degrees (the rms of the total angle
    /// between the sensitive axis and its nominal direction).
    #[serde(default)]
    pub misalignment_rms_deg: f64,
    /// RMS bias of each axis, raw units.
    #[serde(default)]
    pub bias_rms: f64,
    /// Replace K by its symmetric part `(K + K^T) / 2` after drawing, so that the paper's
    /// `symmetric` parameterisation can represent the truth exactly.
    #[serde(default)]
    pub symmetric: bool,
    /// RMS angle of a rotation of the whole sensor frame against the body (probe) frame,
    /// degrees (default 0): `K` becomes `K R`. Set on one sensor it is the rotation between
    /// the two sensors. Drawn after both sensors' other errors, so it moves none of them.
    #[serde(default)]
    pub rotation_rms_deg: f64,
}

/// Bounds from which one sensor's true errors are drawn uniformly (see the README, "Random
/// true errors"): per axis a scale error uniform in `+-scale_max_pct`, a sensitive axis
/// tilted by an angle uniform in `[0, misalignment_max_deg]` in a uniform direction, a
/// bias uniform in `+-bias_max`; then the whole sensor frame rotated by an angle uniform in
/// `[0, rotation_max_deg]` about a uniformly distributed axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundedSensor {
    /// Nominal scale, raw units per unit input (> 0).
    pub scale: f64,
    /// Largest scale error of an axis, percent (0 to 10).
    #[serde(default)]
    pub scale_max_pct: f64,
    /// Largest misalignment angle of a sensitive axis, degrees (0 to 10).
    #[serde(default)]
    pub misalignment_max_deg: f64,
    /// Largest bias of an axis, raw units (`0.3 * scale` is a hard iron of 30 % of the
    /// field per axis).
    #[serde(default)]
    pub bias_max: f64,
    /// Largest rotation of the sensor frame against the body frame, degrees (0 to 180).
    #[serde(default)]
    pub rotation_max_deg: f64,
}

impl BoundedSensor {
    /// A low-cost MEMS accelerometer in units of g: scale 1, scale errors to 3 %,
    /// misalignment to 2 deg, bias to 0.05 g, its frame the body frame.
    pub fn mems_acc() -> Self {
        Self {
            scale: 1.0,
            scale_max_pct: 3.0,
            misalignment_max_deg: 2.0,
            bias_max: 0.05,
            rotation_max_deg: 0.0,
        }
    }

    /// A low-cost MEMS magnetometer in units of the earth field: scale 1, scale errors to
    /// 3 %, misalignment to 2 deg, hard iron to 30 % of the field per axis, its frame
    /// rotated against the accelerometer's by up to 2 deg.
    pub fn mems_mag() -> Self {
        Self {
            scale: 1.0,
            scale_max_pct: 3.0,
            misalignment_max_deg: 2.0,
            bias_max: 0.3,
            rotation_max_deg: 2.0,
        }
    }
}

impl RandomSensor {
    /// Accelerometer defaults: scale 9.8, 1000 ppm, 0.2 deg, bias 0.01 (the order of the
    /// paper's values).
    pub fn acc_default() -> Self {
        Self {
            scale: 9.8,
            scale_rms_ppm: 1000.0,
            misalignment_rms_deg: 0.2,
            bias_rms: 0.01,
            symmetric: false,
            rotation_rms_deg: 0.0,
        }
    }

    /// Magnetometer defaults: scale 0.65, 5000 ppm, 0.2 deg, bias 0.1 (the order of the
    /// paper's values).
    pub fn mag_default() -> Self {
        Self {
            scale: 0.65,
            scale_rms_ppm: 5000.0,
            misalignment_rms_deg: 0.2,
            bias_rms: 0.1,
            symmetric: false,
            rotation_rms_deg: 0.0,
        }
    }
}

/// White Gaussian noise, standard deviation per raw output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    /// Accelerometer, raw units (default 0.008).
    pub sigma_g: f64,
    /// Magnetometer, raw units (default 5.3e-4).
    pub sigma_m: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Self {
            sigma_g: 0.008,
            sigma_m: 5.3e-4,
        }
    }
}

/// ADC quantisation per sensor (a sensor without an entry is not quantised).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quantisation {
    /// Accelerometer ADC.
    #[serde(default)]
    pub acc: Option<Adc>,
    /// Magnetometer ADC.
    #[serde(default)]
    pub mag: Option<Adc>,
}

/// A two's-complement ADC of `bits` over `[-full_scale, full_scale)`: step
/// `2 full_scale / 2^bits`, codes `-2^(bits-1) ..= 2^(bits-1) - 1`; a reading is rounded to
/// the nearest step and clamped to the code range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adc {
    /// Resolution, bits (2 to 48).
    pub bits: u32,
    /// Full scale, raw units (> 0).
    pub full_scale: f64,
}

impl Adc {
    /// The quantisation step `2 full_scale / 2^bits`.
    pub fn step(&self) -> f64 {
        2.0 * self.full_scale / 2f64.powi(self.bits as i32)
    }
}

/// Temperature drift: each position has a recorded (stand) temperature in `range_c`, uniform
/// per position or in `steps` equal steps; at sensor temperature T, row r of K is scaled by
/// `1 + s_r (T - reference_c)` (s in ppm/degC) and O gains `b (T - reference_c)`.
///
/// The sensor temperature is the recorded one unless `lag` is set (it then trails the
/// recorded temperature by a first-order time constant over the positions in order), and
/// `hysteresis` adds a bias that differs between the heating and the cooling branch. The
/// recorded `temp_c` of a position is always what the stand records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Temperature {
    /// Temperature interval of the positions, degC.
    pub range_c: [f64; 2],
    /// Temperature at which the true errors hold, degC.
    pub reference_c: f64,
    /// Accelerometer drift.
    #[serde(default)]
    pub acc: Drift,
    /// Magnetometer drift.
    #[serde(default)]
    pub mag: Drift,
    /// `None` (default): each position's recorded temperature uniform in `range_c`.
    /// `Some(k)`: the positions of a set, in order, split into `k` equal blocks at `k`
    /// evenly spaced temperatures from `range_c[0]` to `range_c[1]` (one block: `range_c[0]`).
    #[serde(default)]
    pub steps: Option<usize>,
    /// First-order lag of the sensor temperature behind the recorded one (default: none).
    #[serde(default)]
    pub lag: Option<Lag>,
    /// Bias hysteresis between the heating and the cooling branch (default: none).
    #[serde(default)]
    pub hysteresis: Option<Hysteresis>,
}

impl Default for Temperature {
    /// 25 degC everywhere, no drift, no lag, no hysteresis.
    fn default() -> Self {
        Self {
            range_c: [25.0, 25.0],
            reference_c: 25.0,
            acc: Drift::default(),
            mag: Drift::default(),
            steps: None,
            lag: None,
            hysteresis: None,
        }
    }
}

/// The sensor temperature as a first-order lag of the recorded one:
/// `dT_s/dt = (T_rec - T_s) / time_constant_s`. The positions of a set (or the shots of a
/// pattern) are taken in order, one every `step_s` seconds; the recorded temperature of a
/// position is held from the previous reading to this one, so exactly
/// `T_s[i] = T_rec[i] + (T_s[i-1] - T_rec[i]) exp(-step_s / time_constant_s)`, starting
/// soaked, `T_s[0] = T_rec[0]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lag {
    /// Time constant, seconds (> 0).
    pub time_constant_s: f64,
    /// Time between successive positions, seconds (> 0).
    pub step_s: f64,
}

/// Bias hysteresis: on the heating branch (the sensor temperature rose since the previous
/// position) each axis' bias is offset by `+gap / 2`, on the cooling branch by `-gap / 2`;
/// an unchanged temperature keeps the branch, and the first position counts as heating (a
/// tool warms from storage to its first temperature). Raw units per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Hysteresis {
    /// Accelerometer bias gap between the branches, raw units per axis.
    pub acc: [f64; 3],
    /// Magnetometer bias gap between the branches, raw units per axis.
    pub mag: [f64; 3],
}

/// One sensor's linear temperature drift, per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Drift {
    /// Bias drift, raw units per degC.
    pub bias_per_c: [f64; 3],
    /// Scale drift, ppm per degC.
    pub scale_ppm_per_c: [f64; 3],
}

/// Axial magnetic interference: a field `axial` (units of B) added to the probe-z component
/// of the earth field before the magnetometer's error model (drill-string magnetisation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interference {
    /// Axial field, units of B.
    pub axial: f64,
}

/// Standard deviations of the stand's reference-angle errors, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceError {
    /// INC.
    pub inc_deg: f64,
    /// AZ.
    pub az_deg: f64,
    /// TF.
    pub tf_deg: f64,
}

// ---------------------------------------------------------------------------------------
// validation

fn finite(key: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite {
            key: key.to_string(),
            value,
        })
    }
}

fn finite_all(key: &str, values: &[f64]) -> Result<()> {
    values.iter().try_for_each(|&v| finite(key, v))
}

fn non_negative(key: &str, value: f64) -> Result<()> {
    finite(key, value)?;
    if value < 0.0 {
        return Err(Error::Negative {
            key: key.to_string(),
            value,
        });
    }
    Ok(())
}

fn positive(key: &str, value: f64) -> Result<()> {
    finite(key, value)?;
    if value <= 0.0 {
        return Err(Error::NotPositive {
            key: key.to_string(),
            value,
        });
    }
    Ok(())
}

fn interval(key: &str, r: [f64; 2], lo: f64, hi: f64, why: &'static str) -> Result<()> {
    finite_all(key, &r)?;
    if r[0] > r[1] {
        return Err(Error::Reversed {
            key: key.to_string(),
            got_lo: r[0],
            got_hi: r[1],
        });
    }
    if r[0] < lo || r[1] > hi {
        return Err(Error::RangeOutside {
            key: key.to_string(),
            lo,
            hi,
            why,
            got_lo: r[0],
            got_hi: r[1],
        });
    }
    Ok(())
}

fn count(key: &str, n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::ZeroCount {
            key: key.to_string(),
            value: n,
        });
    }
    Ok(())
}

/// Azimuth positions keep INC > 9 deg (the azimuth is undefined near vertical), and by symmetry below 171 deg (pointing
/// up-hole is as vertical as down-hole).
pub const AZIMUTH_INC_DEG: [f64; 2] = [9.0, 171.0];

fn pattern(key: &str, p: &Pattern, azimuth: bool) -> Result<()> {
    match p {
        Pattern::Random {
            inc_deg,
            az_deg,
            tf_deg,
        } => {
            if azimuth {
                interval(
                    &format!("{key}.inc_deg"),
                    *inc_deg,
                    AZIMUTH_INC_DEG[0],
                    AZIMUTH_INC_DEG[1],
                    " (azimuth is undefined near vertical)",
                )?;
            } else {
                interval(&format!("{key}.inc_deg"), *inc_deg, 0.0, 180.0, "")?;
            }
            interval(&format!("{key}.az_deg"), *az_deg, 0.0, 360.0, "")?;
            interval(&format!("{key}.tf_deg"), *tf_deg, 0.0, 360.0, "")?;
        }
        Pattern::Six { az_offset_deg }
        | Pattern::Twelve { az_offset_deg }
        | Pattern::TwentyFour { az_offset_deg } => {
            interval(
                &format!("{key}.az_offset_deg"),
                *az_offset_deg,
                0.0,
                360.0,
                "",
            )?;
            let vertical = p.scheme().is_some_and(|s| {
                s.iter()
                    .any(|a| a[0] < AZIMUTH_INC_DEG[0] || a[0] > AZIMUTH_INC_DEG[1])
            });
            if azimuth && vertical {
                return Err(Error::VerticalAzimuthScheme {
                    key: format!("{key}.kind"),
                    scheme: p.name(),
                });
            }
        }
    }
    Ok(())
}

fn given(key: &str, s: &GivenSensor, name: &'static str) -> Result<()> {
    finite_all(&format!("{key}.k"), s.k.as_flattened())?;
    finite_all(&format!("{key}.o"), &s.o)?;
    s.to_sensor()
        .corrector(name)
        .map_err(|cause| Error::Singular {
            key: format!("{key}.k"),
            cause,
        })?;
    Ok(())
}

fn random_sensor(key: &str, s: &RandomSensor) -> Result<()> {
    positive(&format!("{key}.scale"), s.scale)?;
    non_negative(&format!("{key}.scale_rms_ppm"), s.scale_rms_ppm)?;
    // 1e5 ppm = 10 %: beyond that a scale error is a broken sensor, and 1 + e could reach 0.
    if s.scale_rms_ppm > 1e5 {
        return Err(Error::OutOfRange {
            key: format!("{key}.scale_rms_ppm"),
            lo: 0.0,
            hi: 1e5,
            value: s.scale_rms_ppm,
        });
    }
    non_negative(
        &format!("{key}.misalignment_rms_deg"),
        s.misalignment_rms_deg,
    )?;
    // 10 deg rms keeps the drawn axes far from coplanar (a singular K).
    if s.misalignment_rms_deg > 10.0 {
        return Err(Error::OutOfRange {
            key: format!("{key}.misalignment_rms_deg"),
            lo: 0.0,
            hi: 10.0,
            value: s.misalignment_rms_deg,
        });
    }
    non_negative(&format!("{key}.bias_rms"), s.bias_rms)?;
    bounded(&format!("{key}.rotation_rms_deg"), s.rotation_rms_deg, 10.0)
}

/// Finite, in `[0, hi]`.
fn bounded(key: &str, value: f64, hi: f64) -> Result<()> {
    non_negative(key, value)?;
    if value > hi {
        return Err(Error::OutOfRange {
            key: key.to_string(),
            lo: 0.0,
            hi,
            value,
        });
    }
    Ok(())
}

fn bounded_sensor(key: &str, s: &BoundedSensor) -> Result<()> {
    positive(&format!("{key}.scale"), s.scale)?;
    // 10 % keeps 1 + e far from 0; 10 deg keeps the axes far from coplanar.
    bounded(&format!("{key}.scale_max_pct"), s.scale_max_pct, 10.0)?;
    bounded(
        &format!("{key}.misalignment_max_deg"),
        s.misalignment_max_deg,
        10.0,
    )?;
    non_negative(&format!("{key}.bias_max"), s.bias_max)?;
    bounded(
        &format!("{key}.rotation_max_deg"),
        s.rotation_max_deg,
        180.0,
    )
}

fn adc(key: &str, a: &Adc) -> Result<()> {
    // 48 bits keeps the step far above the double-precision spacing of the readings.
    if !(2..=48).contains(&a.bits) {
        return Err(Error::Bits {
            key: format!("{key}.bits"),
            lo: 2,
            hi: 48,
            value: a.bits,
        });
    }
    positive(&format!("{key}.full_scale"), a.full_scale)
}

fn drift(key: &str, d: &Drift, t: &Temperature) -> Result<()> {
    finite_all(&format!("{key}.bias_per_c"), &d.bias_per_c)?;
    let skey = format!("{key}.scale_ppm_per_c");
    finite_all(&skey, &d.scale_ppm_per_c)?;
    for &s in &d.scale_ppm_per_c {
        for temp_c in t.range_c {
            let factor = 1.0 + s * 1e-6 * (temp_c - t.reference_c);
            if factor <= 0.0 {
                return Err(Error::ScaleDriftSign {
                    key: skey,
                    value: s,
                    factor,
                    temp_c,
                });
            }
        }
    }
    Ok(())
}

impl Scenario {
    /// Check every setting; the first impossible one is an error naming its key.
    pub fn validate(&self) -> Result<()> {
        finite("scenario.dip_deg", self.dip_deg)?;
        if !(-90.0..=90.0).contains(&self.dip_deg) {
            return Err(Error::OutOfRange {
                key: "scenario.dip_deg".into(),
                lo: -90.0,
                hi: 90.0,
                value: self.dip_deg,
            });
        }
        if self.dip_deg.abs() == 90.0 {
            return Err(Error::VerticalField {
                key: "scenario.dip_deg".into(),
                value: self.dip_deg,
            });
        }
        positive("scenario.b", self.b)?;
        count("scenario.train_positions", self.train_positions)?;
        count("scenario.test_positions", self.test_positions)?;
        pattern("scenario.tilt_set", &self.tilt_set, false)?;
        pattern("scenario.azimuth_set", &self.azimuth_set, true)?;
        match &self.errors {
            TrueErrors::Given { acc, mag } => {
                given("scenario.errors.acc", acc, "Kg")?;
                given("scenario.errors.mag", mag, "Km")?;
            }
            TrueErrors::Random { acc, mag } => {
                random_sensor("scenario.errors.acc", acc)?;
                random_sensor("scenario.errors.mag", mag)?;
            }
            TrueErrors::Uniform { acc, mag } => {
                bounded_sensor("scenario.errors.acc", acc)?;
                bounded_sensor("scenario.errors.mag", mag)?;
            }
        }
        non_negative("scenario.noise.sigma_g", self.noise.sigma_g)?;
        non_negative("scenario.noise.sigma_m", self.noise.sigma_m)?;
        if let Some(q) = &self.quantisation {
            if let Some(a) = &q.acc {
                adc("scenario.quantisation.acc", a)?;
            }
            if let Some(a) = &q.mag {
                adc("scenario.quantisation.mag", a)?;
            }
        }
        if let Some(t) = &self.temperature {
            interval(
                "scenario.temperature.range_c",
                t.range_c,
                -273.15,
                1000.0,
                " degC",
            )?;
            finite("scenario.temperature.reference_c", t.reference_c)?;
            drift("scenario.temperature.acc", &t.acc, t)?;
            drift("scenario.temperature.mag", &t.mag, t)?;
            if let Some(k) = t.steps {
                count("scenario.temperature.steps", k)?;
            }
            if let Some(l) = &t.lag {
                positive(
                    "scenario.temperature.lag.time_constant_s",
                    l.time_constant_s,
                )?;
                positive("scenario.temperature.lag.step_s", l.step_s)?;
            }
            if let Some(h) = &t.hysteresis {
                finite_all("scenario.temperature.hysteresis.acc", &h.acc)?;
                finite_all("scenario.temperature.hysteresis.mag", &h.mag)?;
            }
        }
        if let Some(i) = &self.interference {
            finite("scenario.interference.axial", i.axial)?;
        }
        if let Some(r) = &self.reference_error {
            non_negative("scenario.reference_error.inc_deg", r.inc_deg)?;
            non_negative("scenario.reference_error.az_deg", r.az_deg)?;
            non_negative("scenario.reference_error.tf_deg", r.tf_deg)?;
        }
        Ok(())
    }
}
