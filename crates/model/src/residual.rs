//! The angle-error residuals the calibration methods minimise, with analytic Jacobians.
//!
//! - Tilt (eq 22 / 23): `T_i(p) - T0_i`, `T` by eq (19) from `G = Kg^-1 (G' - Og)` (eq 17).
//! - Azimuth (eq 25 / 26): `wrap(A_i(p) - A0_i)`, `A` by eq (20) from G and
//!   `M = Km^-1 (M'' - Om)` (eq 18).
//!
//! Residuals are radians. The Jacobian is row-major (row i = d r_i / d p) and is computed by
//! the adjoint form of [`PreparedSensor::gradient`]: O(parameters) per position, no
//! allocation per residual.

use crate::attitude::{azimuth_error, azimuth_terms};
use crate::error::{Error, Result};
use crate::param::{Parameterisation, PreparedSensor};
use crate::sensor::ProbeErrors;
use crate::temperature::{
    ProbeTemperature, SensorTemperature, TemperatureModel, ThermalPoint, ThermalSensor,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One static stand position: raw outputs and the stand's reference angles (radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Raw accelerometer output `G'`.
    pub g: Vector3<f64>,
    /// Raw magnetometer output `M''`.
    pub m: Vector3<f64>,
    /// Reference inclination `T0`, radians.
    pub inc: f64,
    /// Reference azimuth `A0`, radians.
    pub az: f64,
    /// Reference toolface, radians, when the stand records it (the vector calibration and
    /// the toolface-known bound need it; the angle methods do not).
    #[serde(default)]
    pub tf: Option<f64>,
    /// Temperature of the reading, degC, when recorded (temperature-compensated fits need
    /// it; the others ignore it).
    #[serde(default)]
    pub temp_c: Option<f64>,
}

impl Observation {
    /// Raw outputs and reference INC and AZ (radians), no toolface or temperature.
    pub fn new(g: Vector3<f64>, m: Vector3<f64>, inc: f64, az: f64) -> Self {
        Self {
            g,
            m,
            inc,
            az,
            tf: None,
            temp_c: None,
        }
    }
}

/// Which sensors' parameters are free in a fit; the others stay at their fixed values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Free {
    /// `P_g = (Kg, Og)`.
    Acc,
    /// `(Km, Om)` only (stage two of a two-stage fit).
    Mag,
    /// `P_m = (Kg, Og, Km, Om)`.
    Both,
}

/// Derivative of the inclination (eq 19) with respect to the corrected gravity `g`.
///
/// `T = atan2(h, gz)`, `h = sqrt(gx^2 + gy^2)`: `dT/dgx = gz gx / (h |g|^2)`,
/// `dT/dgy = gz gy / (h |g|^2)`, `dT/dgz = -h / |g|^2`. At `h = 0` (exactly vertical) the
/// direction of the gradient is undefined; the radial part is taken as zero there.
#[inline]
pub fn inclination_gradient(g: &Vector3<f64>) -> Vector3<f64> {
    // sqrt rather than hypot: corrected readings are of order one, far from overflow, and
    // hypot's guarding costs about a third of a tilt residual
    let h2 = g.x * g.x + g.y * g.y;
    let h = h2.sqrt();
    let n2 = h2 + g.z * g.z;
    let c = if h > 0.0 { g.z / (h * n2) } else { 0.0 };
    Vector3::new(c * g.x, c * g.y, -h / n2)
}

/// Derivatives of the azimuth (eq 20) with respect to the corrected `g` and `m`.
#[inline]
pub fn azimuth_gradient(g: &Vector3<f64>, m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let gn = g.norm();
    let (num, den) = azimuth_terms(g, m);
    let q = num * num + den * den;
    let (a, b) = (den / q, -num / q);
    let cross = m.y * g.x - m.x * g.y;
    let dnum_dg = Vector3::new(m.y, -m.x, 0.0) * gn + g * (cross / gn);
    let dnum_dm = Vector3::new(-g.y * gn, g.x * gn, 0.0);
    let dden_dg = Vector3::new(
        2.0 * m.z * g.x - m.x * g.z,
        2.0 * m.z * g.y - m.y * g.z,
        -m.x * g.x - m.y * g.y,
    );
    let dden_dm = Vector3::new(-g.x * g.z, -g.y * g.z, g.x * g.x + g.y * g.y);
    (dnum_dg * a + dden_dg * b, dnum_dm * a + dden_dm * b)
}

/// The angle-error residuals of a fit: tilt rows first, then azimuth rows.
///
/// Columns: the free sensors' parameters, accelerometer first. Rows may be weighted.
#[derive(Debug, Clone, Copy)]
pub struct AngleResiduals<'a> {
    /// The parameterisation of each sensor.
    pub param: Parameterisation,
    /// Which sensors are free.
    pub free: Free,
    /// Values of the sensors that are not free.
    pub fixed: ProbeErrors,
    /// Positions contributing an inclination residual.
    pub tilt: &'a [Observation],
    /// Positions contributing an azimuth residual.
    pub azimuth: &'a [Observation],
    /// Weight of the tilt rows.
    pub w_tilt: f64,
    /// Weight of the azimuth rows.
    pub w_azimuth: f64,
    /// Optional physical constraints as extra residual rows (magnitude and dip).
    pub physics: Option<Physics>,
    /// Optional temperature model (`None`: the readings' temperatures are ignored). Its
    /// order adds the temperature terms of every free sensor as columns after that
    /// sensor's `(K0, O0)`; its coefficients are those of the sensors that are not free.
    /// Every position then needs its `temp_c`.
    pub temperature: Option<TemperatureModel>,
    /// Which positions carry the physics rows (default: the azimuth set).
    pub physics_on: PhysicsOn,
    /// A weight per residual row (length [`Self::n_residuals`]), multiplying the row after
    /// `w_tilt`, `w_azimuth` and the physics weights (`None`: all 1). Per-row weights from
    /// the sensor noise make each row's standard deviation one (calib's row weights).
    pub row_weights: Option<&'a [f64]>,
}

/// Which positions carry the physics rows of an [`AngleResiduals`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhysicsOn {
    /// The azimuth set (the tilt set when there is no azimuth set): the default.
    #[default]
    Azimuth,
    /// The tilt set only.
    Tilt,
    /// Both sets (tilt positions first; once when the two are the same slice).
    Both,
}

/// The quantity a residual row measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RowKind {
    /// `T - T0`, radians.
    Inclination,
    /// `wrap(A - A0)`, radians.
    Azimuth,
    /// `|G| - 1`.
    GravityMagnitude,
    /// `(|M| - B) / B`.
    FieldMagnitude,
    /// `asin(G.M / (|G| |M|)) - DIP`, radians.
    Dip,
    /// A temperature gauge row (not a measurement).
    TemperatureGauge,
}

/// Which training set a row's position is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RowSet {
    /// The tilt set.
    Tilt,
    /// The azimuth set.
    Azimuth,
}

/// One residual row: what it measures, whose position, and its own weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The quantity.
    pub kind: RowKind,
    /// The set of its position.
    pub set: RowSet,
    /// The index of its position in that set (of the gauge row, for gauge rows).
    pub index: usize,
    /// The row's weight before any per-row weight (`w_tilt`, `w_azimuth`, `w_magnitude`,
    /// `w_dip`; the field-magnitude row's `1 / B` is part of its quantity).
    pub weight: f64,
}

/// Physical constraints a fit may add as residual rows, one set per position of the
/// azimuth set (or of the tilt set when there is no azimuth set):
/// `w_magnitude (|G| - 1)` (unit gravity), and when the magnetometer is free
/// `w_magnitude (|M| - B) / B` and `w_dip (asin(G.M / (|G| |M|)) - DIP)`.
/// They fix the scales the angles ignore and the axial-offset valley the azimuth cannot
/// see (docs/MODEL.md section 2): the dot-product invariant `g . m = B sin DIP` pins it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Physics {
    /// Field magnitude B.
    pub b: f64,
    /// Dip, radians.
    pub dip: f64,
    /// Weight of the magnitude rows (0: none).
    pub w_magnitude: f64,
    /// Weight of the dip rows (0: none).
    pub w_dip: f64,
}

impl<'a> AngleResiduals<'a> {
    /// Inclination residuals (eq 22) on `P_g`.
    pub fn tilt(param: Parameterisation, tilt: &'a [Observation]) -> Self {
        Self {
            param,
            free: Free::Acc,
            fixed: default_fixed(),
            tilt,
            azimuth: &[],
            w_tilt: 1.0,
            w_azimuth: 1.0,
            physics: None,
            temperature: None,
            physics_on: PhysicsOn::Azimuth,
            row_weights: None,
        }
    }

    /// Azimuth residuals (eq 25) on `P_m`.
    pub fn azimuth(param: Parameterisation, azimuth: &'a [Observation]) -> Self {
        Self {
            param,
            free: Free::Both,
            fixed: default_fixed(),
            tilt: &[],
            azimuth,
            w_tilt: 1.0,
            w_azimuth: 1.0,
            physics: None,
            temperature: None,
            physics_on: PhysicsOn::Azimuth,
            row_weights: None,
        }
    }

    /// Tilt and azimuth residuals together on `P_m`.
    pub fn joint(
        param: Parameterisation,
        tilt: &'a [Observation],
        azimuth: &'a [Observation],
    ) -> Self {
        Self {
            free: Free::Both,
            tilt,
            azimuth,
            ..Self::tilt(param, &[])
        }
    }

    /// Number of columns per free sensor: its `(K0, O0)` and its temperature terms.
    pub fn sensor_width(&self) -> usize {
        self.param.n_sensor() + self.temperature.map_or(0, |t| t.order.n_terms())
    }

    /// Number of free parameters.
    pub fn n_params(&self) -> usize {
        match self.free {
            Free::Both => 2 * self.sensor_width(),
            Free::Acc | Free::Mag => self.sensor_width(),
        }
    }

    /// Number of residuals.
    pub fn n_residuals(&self) -> usize {
        self.tilt.len()
            + self.azimuth.len()
            + self.physics_rows() * self.n_physics_positions()
            + self.gauge_rows()
    }

    /// Gauge rows of a temperature model: the angles do not see a common scale change of a
    /// sensor with temperature (`s1 = c (1, 1, 1)` scales the corrected vector at every
    /// position), so unless magnitude rows determine it, each free sensor gets, per order
    /// n, the row `spread^n mean(s_n)` (`spread`: [`Self::temperature_spread`]), which
    /// holds the common part of its scale slopes at zero. The slopes a fit reports are then
    /// the differences between the axes, the part the angles see.
    pub fn gauge_rows(&self) -> usize {
        let per = self.temperature.map_or(0, |t| t.order.n_terms() / 6);
        if per == 0 || self.physics.is_some_and(|ph| ph.w_magnitude != 0.0) {
            return 0;
        }
        per * if self.free == Free::Both { 2 } else { 1 }
    }

    /// Positions that carry the physics rows, as [`Self::physics_on`] says (the tilt set
    /// when there is no azimuth set; tilt positions first).
    fn physics_positions(&self) -> (&'a [Observation], &'a [Observation]) {
        let same = std::ptr::eq(self.tilt, self.azimuth);
        match self.physics_on {
            _ if self.azimuth.is_empty() => (&[], self.tilt),
            PhysicsOn::Tilt => (self.tilt, &[]),
            PhysicsOn::Both if !same => (self.tilt, self.azimuth),
            PhysicsOn::Azimuth | PhysicsOn::Both => (&[], self.azimuth),
        }
    }

    /// Number of positions carrying physics rows.
    fn n_physics_positions(&self) -> usize {
        let (a, b) = self.physics_positions();
        a.len() + b.len()
    }

    /// Physics rows per position: |G| (when the accelerometer is free), |M| and dip (when
    /// the magnetometer is free), each only when its weight is non-zero.
    pub fn physics_rows(&self) -> usize {
        match &self.physics {
            None => 0,
            Some(ph) => {
                let acc = self.free != Free::Mag && ph.w_magnitude != 0.0;
                let mag = self.free != Free::Acc;
                usize::from(acc)
                    + usize::from(mag && ph.w_magnitude != 0.0)
                    + usize::from(mag && ph.w_dip != 0.0)
            }
        }
    }

    /// What each residual row is, in row order: the quantity, the position it belongs to
    /// and the row's own weight (`w_tilt`, `w_azimuth`, or the physics weight). Calib
    /// computes each row's standard deviation from the sensor noise with it.
    pub fn rows(&self) -> Vec<Row> {
        let mut v = Vec::with_capacity(self.n_residuals());
        v.extend((0..self.tilt.len()).map(|i| Row {
            kind: RowKind::Inclination,
            set: RowSet::Tilt,
            index: i,
            weight: self.w_tilt,
        }));
        v.extend((0..self.azimuth.len()).map(|i| Row {
            kind: RowKind::Azimuth,
            set: RowSet::Azimuth,
            index: i,
            weight: self.w_azimuth,
        }));
        if let Some(ph) = self.physics {
            let use_acc = self.free != Free::Mag && ph.w_magnitude != 0.0;
            let use_mag = self.free != Free::Acc && ph.w_magnitude != 0.0;
            let use_dip = self.free != Free::Acc && ph.w_dip != 0.0;
            let (first, second) = self.physics_positions();
            let second_set = if self.azimuth.is_empty() {
                RowSet::Tilt
            } else {
                RowSet::Azimuth
            };
            // (with `physics_on = tilt` the rows are all in `first`, `second` is empty)
            let positions = (0..first.len())
                .map(|i| (RowSet::Tilt, i))
                .chain((0..second.len()).map(|i| (second_set, i)));
            for (set, index) in positions {
                for (on, kind, weight) in [
                    (use_acc, RowKind::GravityMagnitude, ph.w_magnitude),
                    (use_mag, RowKind::FieldMagnitude, ph.w_magnitude),
                    (use_dip, RowKind::Dip, ph.w_dip),
                ] {
                    if on {
                        v.push(Row {
                            kind,
                            set,
                            index,
                            weight,
                        });
                    }
                }
            }
        }
        v.extend((0..self.gauge_rows()).map(|i| Row {
            kind: RowKind::TemperatureGauge,
            set: RowSet::Tilt,
            index: i,
            weight: 1.0,
        }));
        v
    }

    /// The observation a row (of [`Self::rows`]) belongs to (`None` for a gauge row).
    pub fn row_position(&self, row: &Row) -> Option<&'a Observation> {
        if row.kind == RowKind::TemperatureGauge {
            return None;
        }
        match row.set {
            RowSet::Tilt => self.tilt.get(row.index),
            RowSet::Azimuth => self.azimuth.get(row.index),
        }
    }

    /// Names of the free parameters, in vector order.
    pub fn names(&self) -> Vec<String> {
        let order = self.temperature.map(|t| t.order).unwrap_or_default();
        let mut v = Vec::new();
        if self.free != Free::Mag {
            v.extend(self.param.sensor_names("Kg", "Og"));
            v.extend(order.names("Kg", "Og"));
        }
        if self.free != Free::Acc {
            v.extend(self.param.sensor_names("Km", "Om"));
            v.extend(order.names("Km", "Om"));
        }
        v
    }

    /// The free parameter vector of `probe` (with a temperature model, each free sensor's
    /// temperature terms from [`Self::temperature`]'s coefficients).
    pub fn pack(&self, probe: &ProbeErrors) -> Result<Vec<f64>> {
        let temps = self.temperature.map(|t| (t.order, t.coefficients));
        let mut v = Vec::with_capacity(self.n_params());
        if self.free != Free::Mag {
            v.extend(self.param.pack(&probe.acc)?);
            if let Some((order, c)) = temps {
                c.acc.pack_into(order, &mut v);
            }
        }
        if self.free != Free::Acc {
            v.extend(self.param.pack(&probe.mag)?);
            if let Some((order, c)) = temps {
                c.mag.pack_into(order, &mut v);
            }
        }
        Ok(v)
    }

    /// The probe errors `(K0, O0)` for parameter vector `p` (the fixed sensors from
    /// `self.fixed`).
    pub fn unpack(&self, p: &[f64]) -> Result<ProbeErrors> {
        self.check_len(p)?;
        let (ns, nw) = (self.param.n_sensor(), self.sensor_width());
        let mut probe = self.fixed;
        match self.free {
            Free::Acc => probe.acc = self.param.unpack(&p[..ns]),
            Free::Mag => probe.mag = self.param.unpack(&p[..ns]),
            Free::Both => {
                probe.acc = self.param.unpack(&p[..ns]);
                probe.mag = self.param.unpack(&p[nw..nw + ns]);
            }
        }
        Ok(probe)
    }

    /// The temperature model for parameter vector `p`: the free sensors' coefficients from
    /// `p`, the others from [`Self::temperature`] (`None` without a temperature model).
    pub fn unpack_temperature(&self, p: &[f64]) -> Result<Option<TemperatureModel>> {
        self.check_len(p)?;
        let Some(mut t) = self.temperature else {
            return Ok(None);
        };
        let (ns, nw) = (self.param.n_sensor(), self.sensor_width());
        let of = |c: usize| SensorTemperature::unpack(t.order, &p[c + ns..c + nw]);
        match self.free {
            Free::Acc => t.coefficients.acc = of(0),
            Free::Mag => t.coefficients.mag = of(0),
            Free::Both => {
                t.coefficients.acc = of(0);
                t.coefficients.mag = of(nw);
            }
        }
        Ok(Some(t))
    }

    /// RMS of `T - T0` over the positions that carry a temperature (`None` without a
    /// temperature model or without any temperature): the spread that determines the
    /// temperature terms.
    pub fn temperature_spread(&self) -> Option<f64> {
        let t = self.temperature?;
        let dts: Vec<f64> = self
            .tilt
            .iter()
            .chain(self.azimuth)
            .filter_map(|o| o.temp_c)
            .filter(|v| v.is_finite())
            .map(|v| v - t.t0_c)
            .collect();
        (!dts.is_empty())
            .then(|| (dts.iter().map(|d| d * d).sum::<f64>() / dts.len() as f64).sqrt())
    }

    fn check_len(&self, p: &[f64]) -> Result<()> {
        if p.len() != self.n_params() {
            return Err(Error::ParamLength {
                param: self.param.name(),
                what: match self.free {
                    Free::Acc => "P_g",
                    Free::Mag => "(Km, Om)",
                    Free::Both => "P_m",
                },
                expected: self.n_params(),
                got: p.len(),
            });
        }
        Ok(())
    }

    fn prepare(&self, p: &[f64]) -> Result<(PreparedSensor, PreparedSensor)> {
        self.check_len(p)?;
        let (ns, nw) = (self.param.n_sensor(), self.sensor_width());
        // A sensor that is not free only corrects readings: no parameter vector, no
        // derivative data (and no allocation in this per-evaluation path).
        let fixed =
            |s: &crate::sensor::SensorErrors, name| PreparedSensor::fixed(self.param, s, name);
        Ok(match self.free {
            Free::Acc => (
                self.param.prepare(&p[..ns], "Kg")?,
                fixed(&self.fixed.mag, "Km")?,
            ),
            Free::Mag => (
                fixed(&self.fixed.acc, "Kg")?,
                self.param.prepare(&p[..ns], "Km")?,
            ),
            Free::Both => (
                self.param.prepare(&p[..ns], "Kg")?,
                self.param.prepare(&p[nw..nw + ns], "Km")?,
            ),
        })
    }

    /// Both sensors with their temperature terms (the free ones' from `p`).
    fn prepare_thermal(
        &self,
        p: &[f64],
        t: &TemperatureModel,
    ) -> Result<(ThermalSensor, ThermalSensor)> {
        let (acc, mag) = self.prepare(p)?;
        let coefficients: ProbeTemperature = match self.unpack_temperature(p)? {
            Some(m) => m.coefficients,
            None => t.coefficients,
        };
        let order = t.order;
        Ok((
            ThermalSensor {
                base: acc,
                coefficients: coefficients.acc,
                order,
            },
            ThermalSensor {
                base: mag,
                coefficients: coefficients.mag,
                order,
            },
        ))
    }

    /// Every position of the problem has a finite temperature (else an error naming it).
    fn check_temperatures(&self, t: &TemperatureModel) -> Result<()> {
        for (set, obs) in [("tilt", self.tilt), ("azimuth", self.azimuth)] {
            for (i, o) in obs.iter().enumerate() {
                t.dt(o.temp_c, || format!("{set} position {i}"))?;
            }
        }
        Ok(())
    }

    /// Residuals at `p` into `r` (length [`Self::n_residuals`]).
    pub fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<()> {
        self.evaluate(p, r, None)
    }

    /// Residuals and the row-major Jacobian (`n_residuals x n_params`) at `p`.
    pub fn residuals_jacobian(&self, p: &[f64], r: &mut [f64], jac: &mut [f64]) -> Result<()> {
        self.evaluate(p, r, Some(jac))
    }

    fn evaluate(&self, p: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) -> Result<()> {
        let (m, n) = (self.n_residuals(), self.n_params());
        if r.len() != m {
            return Err(Error::BufferLength {
                what: "residual",
                expected: m,
                got: r.len(),
            });
        }
        if let Some(j) = jac.as_deref()
            && j.len() != m * n
        {
            return Err(Error::BufferLength {
                what: "Jacobian",
                expected: m * n,
                got: j.len(),
            });
        }
        match self.temperature {
            // the plain path: temperatures are never read
            None => {
                let (acc, mag) = self.prepare(p)?;
                self.evaluate_with(&acc, &mag, |_| 0.0, r, jac)
            }
            Some(t) => {
                self.check_temperatures(&t)?;
                let (acc, mag) = self.prepare_thermal(p, &t)?;
                self.write_gauge_rows(p, r, jac.as_deref_mut());
                let t0 = t.t0_c;
                // checked above: every position has a finite temperature
                let dt = move |o: &Observation| o.temp_c.map_or(f64::NAN, |v| v - t0);
                self.evaluate_with(&acc, &mag, dt, r, jac)
            }
        }
    }

    /// The gauge rows (the last [`Self::gauge_rows`] rows) at `p`.
    fn write_gauge_rows(&self, p: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) {
        let rows = self.gauge_rows();
        if rows == 0 {
            return;
        }
        let (m, n) = (r.len(), self.n_params());
        let (ns, nw) = (self.param.n_sensor(), self.sensor_width());
        let per = (nw - ns) / 6;
        let spread = self
            .temperature_spread()
            .filter(|s| *s > 0.0)
            .unwrap_or(1.0);
        for k in 0..rows {
            let (sensor, order) = (k / per, k % per);
            let c = sensor * nw + ns + 6 * order;
            let w = spread.powi(order as i32 + 1) / 3.0;
            let i = m - rows + k;
            r[i] = w * (p[c] + p[c + 1] + p[c + 2]);
            if let Some(j) = jac.as_deref_mut() {
                let row = &mut j[i * n..(i + 1) * n];
                row.fill(0.0);
                row[c..c + 3].fill(w);
            }
        }
    }

    /// The residual loop, for plain and thermal sensors alike (`dt` gives `T - T0` of a
    /// position; the plain sensors ignore it).
    fn evaluate_with<A: SensorEval, M: SensorEval>(
        &self,
        acc: &A,
        mag: &M,
        dt: impl Fn(&Observation) -> f64,
        r: &mut [f64],
        mut jac: Option<&mut [f64]>,
    ) -> Result<()> {
        let n = self.n_params();
        let ns = self.sensor_width();
        // Column offsets of the accelerometer and magnetometer blocks (None: not free).
        let (acc_col, mag_col) = match self.free {
            Free::Acc => (Some(0), None),
            Free::Mag => (None, Some(0)),
            Free::Both => (Some(0), Some(ns)),
        };
        let nt = self.tilt.len();
        for (i, o) in self.tilt.iter().enumerate() {
            let (g, gp) = acc.at(&o.g, dt(o));
            let t = (g.x * g.x + g.y * g.y).sqrt().atan2(g.z);
            r[i] = self.w_tilt * (t - o.inc);
            if let Some(j) = jac.as_deref_mut() {
                let row = &mut j[i * n..(i + 1) * n];
                row.fill(0.0);
                if let Some(c) = acc_col {
                    let w = inclination_gradient(&g);
                    acc.grad(&w, &g, &gp, self.w_tilt, &mut row[c..c + ns]);
                }
            }
        }
        for (k, o) in self.azimuth.iter().enumerate() {
            let i = nt + k;
            let d = dt(o);
            let (g, gp) = acc.at(&o.g, d);
            let (mm, mp) = mag.at(&o.m, d);
            let (num, den) = azimuth_terms(&g, &mm);
            r[i] = self.w_azimuth * azimuth_error(num.atan2(den), o.az);
            if let Some(j) = jac.as_deref_mut() {
                let row = &mut j[i * n..(i + 1) * n];
                let (wg, wm) = azimuth_gradient(&g, &mm);
                if let Some(c) = acc_col {
                    acc.grad(&wg, &g, &gp, self.w_azimuth, &mut row[c..c + ns]);
                }
                if let Some(c) = mag_col {
                    mag.grad(&wm, &mm, &mp, self.w_azimuth, &mut row[c..c + ns]);
                }
            }
        }
        if let Some(ph) = self.physics {
            let per = self.physics_rows();
            let base = nt + self.azimuth.len();
            let use_acc = self.free != Free::Mag && ph.w_magnitude != 0.0;
            let use_mag = self.free != Free::Acc && ph.w_magnitude != 0.0;
            let use_dip = self.free != Free::Acc && ph.w_dip != 0.0;
            let (first, second) = self.physics_positions();
            for (k, o) in first.iter().chain(second).enumerate() {
                let d = dt(o);
                let (g, gp) = acc.at(&o.g, d);
                let (mm, mp) = mag.at(&o.m, d);
                let (gn, mn) = (g.norm(), mm.norm());
                // (value, d value / d G, d value / d M) of each physics row
                let mut rows: [(f64, Vector3<f64>, Vector3<f64>); 3] =
                    [(0.0, Vector3::zeros(), Vector3::zeros()); 3];
                let mut nr = 0;
                if use_acc {
                    rows[nr] = (
                        ph.w_magnitude * (gn - 1.0),
                        g * (ph.w_magnitude / gn),
                        Vector3::zeros(),
                    );
                    nr += 1;
                }
                if use_mag {
                    let w = ph.w_magnitude / ph.b;
                    rows[nr] = (w * (mn - ph.b), Vector3::zeros(), mm * (w / mn));
                    nr += 1;
                }
                if use_dip {
                    let sdip = (g.dot(&mm) / (gn * mn)).clamp(-1.0, 1.0);
                    let c = ph.w_dip / (1.0 - sdip * sdip).sqrt().max(1e-12);
                    let ds_dg = (mm / (gn * mn) - g * (sdip / (gn * gn))) * c;
                    let ds_dm = (g / (gn * mn) - mm * (sdip / (mn * mn))) * c;
                    rows[nr] = (ph.w_dip * (sdip.asin() - ph.dip), ds_dg, ds_dm);
                    nr += 1;
                }
                for (i, (val, wg, wm)) in (base + k * per..).zip(&rows[..nr]) {
                    r[i] = *val;
                    if let Some(j) = jac.as_deref_mut() {
                        let row = &mut j[i * n..(i + 1) * n];
                        row.fill(0.0);
                        if let Some(c) = acc_col {
                            acc.grad(wg, &g, &gp, 1.0, &mut row[c..c + ns]);
                        }
                        if let Some(c) = mag_col {
                            mag.grad(wm, &mm, &mp, 1.0, &mut row[c..c + ns]);
                        }
                    }
                }
            }
        }
        if let Some(w) = self.row_weights {
            if w.len() != r.len() {
                return Err(Error::BufferLength {
                    what: "row weight",
                    expected: r.len(),
                    got: w.len(),
                });
            }
            for (i, wi) in w.iter().enumerate() {
                r[i] *= wi;
                if let Some(j) = jac.as_deref_mut() {
                    j[i * n..(i + 1) * n].iter_mut().for_each(|x| *x *= wi);
                }
            }
        }
        if let Some(bad) = r.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("residual {bad}"),
                value: r[bad],
            });
        }
        Ok(())
    }
}

/// One sensor as the residual loop sees it: a correction of a raw reading at `dT` and the
/// gradient through it. Plain sensors ignore `dT` and evaluate exactly as before the
/// temperature model existed.
trait SensorEval {
    /// What the gradient needs from the correction.
    type Point: Copy;
    fn at(&self, raw: &Vector3<f64>, dt: f64) -> (Vector3<f64>, Self::Point);
    fn grad(
        &self,
        w: &Vector3<f64>,
        v: &Vector3<f64>,
        pt: &Self::Point,
        scale: f64,
        out: &mut [f64],
    );
}

impl SensorEval for PreparedSensor {
    type Point = ();
    #[inline(always)]
    fn at(&self, raw: &Vector3<f64>, _dt: f64) -> (Vector3<f64>, ()) {
        (self.correct(raw), ())
    }
    #[inline(always)]
    fn grad(&self, w: &Vector3<f64>, v: &Vector3<f64>, _: &(), scale: f64, out: &mut [f64]) {
        self.gradient(w, v, scale, out)
    }
}

impl SensorEval for ThermalSensor {
    type Point = ThermalPoint;
    #[inline(always)]
    fn at(&self, raw: &Vector3<f64>, dt: f64) -> (Vector3<f64>, ThermalPoint) {
        self.correct(raw, dt)
    }
    #[inline(always)]
    fn grad(
        &self,
        w: &Vector3<f64>,
        v: &Vector3<f64>,
        pt: &ThermalPoint,
        scale: f64,
        out: &mut [f64],
    ) {
        self.gradient(w, v, pt, scale, out)
    }
}

fn default_fixed() -> ProbeErrors {
    ProbeErrors {
        acc: crate::sensor::SensorErrors::ideal(1.0),
        mag: crate::sensor::SensorErrors::ideal(1.0),
    }
}

/// A per-position helper: the corrected inclination (radians) of one raw reading.
pub fn corrected_inclination(acc: &PreparedSensor, g_raw: &Vector3<f64>) -> f64 {
    let g = acc.correct(g_raw);
    g.x.hypot(g.y).atan2(g.z)
}
