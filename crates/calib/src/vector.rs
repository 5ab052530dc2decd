//! Vector calibration: the stand's attitudes known (INC, AZ and TF recorded), each
//! sensor's K and O fitted to its readings by linear least squares (crates/bound). Under
//! the vector observation model with Gaussian noise this estimator attains the Cramer-Rao
//! bound (docs/MODEL.md section 7): it uses all three components of every reading, where
//! Method I's angle residuals use one of them for the inclination and two for the azimuth.

use crate::calibration::{Calibration, Fit, SensorCalibration};
use crate::covariance::{self, Estimator, ParameterCovariance};
use crate::error::{Error, Result};
use crate::method::{FitData, Method};
use crate::report::{FitReport, SolverReport};
use model::{
    EarthField, Parameterisation, SensorErrors, SensorTemperature, TemperatureModel,
    TemperatureOrder,
};
use nalgebra::Vector3;
use std::time::Instant;

/// The vector calibration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorMethod {
    /// Parameterisation of K (`axes` describes the same K as `full`, so both are fitted
    /// by the general linear fit).
    pub param: Parameterisation,
    /// The stand's earth field (B, DIP), which gives the reference field vectors.
    pub field: EarthField,
    /// Temperature terms (`none`: the readings' temperatures are ignored). With `linear`
    /// or `quadratic` each sensor's `K(T) = K0 D(T)`, `O(T)` (docs/MODEL.md section 8) is
    /// fitted to its raw readings by Levenberg-Marquardt, started from the closed-form fit
    /// without temperature terms; T0 is the mean recorded temperature.
    pub temperature: TemperatureOrder,
}

/// One sensor's raw-reading residuals `K0 D(dT_i) x_i + O(dT_i) - reading_i` with the
/// temperature terms (the maximum-likelihood objective under white Gaussian noise), for
/// trr; its Jacobian by finite differences (the model is nearly linear: a few iterations).
struct ThermalVectorProblem<'a> {
    param: Parameterisation,
    order: TemperatureOrder,
    x: &'a [Vector3<f64>],
    readings: &'a [Vector3<f64>],
    dts: &'a [f64],
}

impl ThermalVectorProblem<'_> {
    fn unpack(&self, p: &[f64]) -> (SensorErrors, SensorTemperature) {
        let ns = self.param.n_sensor();
        (
            self.param.unpack(&p[..ns]),
            SensorTemperature::unpack(self.order, &p[ns..]),
        )
    }
}

impl trr::Problem for ThermalVectorProblem<'_> {
    fn dims(&self) -> (usize, usize) {
        (
            3 * self.x.len(),
            self.param.n_sensor() + self.order.n_terms(),
        )
    }
    fn residuals(&mut self, p: &[f64], out: &mut [f64]) {
        let (base, temp) = self.unpack(p);
        for (i, ((x, y), dt)) in self.x.iter().zip(self.readings).zip(self.dts).enumerate() {
            let r = temp.errors_at(&base, *dt).apply(x) - y;
            out[3 * i..3 * i + 3].copy_from_slice(r.as_slice());
        }
    }
}

/// The Gauss-Newton covariance of one sensor's vector fit (crate::covariance): the rows
/// are the raw reading components, whose white noise has one variance per sensor, so
/// `s^2 (J^T J)^+` with `s^2` from the residuals (`3 N - n` degrees of freedom). The
/// Jacobian is exact without temperature terms (the model `K x + O` is linear in the
/// `full` coordinates, carried to the parameterisation by `d(K, O)/dp`), by central
/// differences with them (bilinear in `K0` and the slopes: central differences are exact
/// up to rounding). The vector fit has no gauge: a null direction is an error.
fn sensor_covariance(
    param: Parameterisation,
    order: TemperatureOrder,
    base: &SensorErrors,
    temp: &SensorTemperature,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
    dts: Option<&[f64]>,
) -> Result<nalgebra::DMatrix<f64>> {
    let mut p = param.pack(base)?;
    temp.pack_into(order, &mut p);
    let n = p.len();
    let m = 3 * x.len();
    let zeros = vec![0.0; x.len()];
    let dts = dts.unwrap_or(&zeros);
    let mut problem = ThermalVectorProblem {
        param,
        order,
        x,
        readings,
        dts,
    };
    let mut r = vec![0.0; m];
    trr::Problem::residuals(&mut problem, &p, &mut r);
    let mut jac = vec![0.0; m * n];
    if order.is_some() {
        let (mut up, mut down) = (vec![0.0; m], vec![0.0; m]);
        let mut q = p.clone();
        for j in 0..n {
            let h = 1e-6 * p[j].abs().max(1.0);
            q[j] = p[j] + h;
            trr::Problem::residuals(&mut problem, &q, &mut up);
            q[j] = p[j] - h;
            trr::Problem::residuals(&mut problem, &q, &mut down);
            q[j] = p[j];
            for i in 0..m {
                jac[i * n + j] = (up[i] - down[i]) / (2.0 * h);
            }
        }
    } else {
        let dp = bound::param::full_jacobian(param, &p);
        for (i, xi) in x.iter().enumerate() {
            for row in 0..3 {
                // d(K x + O)_row / d(full coordinates): x along K's row, 1 at O_row
                let mut full = [0.0; 12];
                full[3 * row..3 * row + 3].copy_from_slice(xi.as_slice());
                full[9 + row] = 1.0;
                for j in 0..n {
                    jac[(3 * i + row) * n + j] = (0..12).map(|f| full[f] * dp[(f, j)]).sum();
                }
            }
        }
    }
    // columns equilibrated for the rank decision: the fit has no gauge to find
    let scales: Vec<f64> = (0..n)
        .map(|j| {
            let c = (0..m).map(|i| jac[i * n + j].powi(2)).sum::<f64>().sqrt();
            if c > 0.0 { 1.0 / c } else { 1.0 }
        })
        .collect();
    let lin = covariance::Linearised {
        jac: &jac,
        r: &r,
        n,
        scales: &scales,
        clusters: None,
    };
    let u = covariance::single(&lin, Estimator::GaussNewton)?;
    let (c, _) = covariance::fix_gauge(&u, &[], 0)?;
    Ok(c)
}

/// Fit one sensor with temperature terms from the plain fit `start`.
fn fit_thermal(
    param: Parameterisation,
    order: TemperatureOrder,
    start: &SensorErrors,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
    dts: &[f64],
    stage: &str,
) -> Result<(SensorErrors, SensorTemperature, SolverReport)> {
    let t0 = Instant::now();
    let mut x0 = param.pack(start)?;
    SensorTemperature::default().pack_into(order, &mut x0);
    let mut problem = ThermalVectorProblem {
        param,
        order,
        x,
        readings,
        dts,
    };
    let options = trr::Options::default().method(trr::Method::Auto);
    let rep = trr::least_squares(&mut problem, &x0, None, &options)?;
    let (base, temp) = problem.unpack(&rep.x);
    let report = SolverReport::from_trr(stage, &rep, t0.elapsed().as_secs_f64());
    Ok((base, temp, report))
}

/// The distinct recorded temperatures a temperature fit of `order` needs at the least: one
/// more than the polynomial's degree (two for a slope, three for a curvature).
fn check_temperature_spread(order: TemperatureOrder, temps: &[f64]) -> Result<()> {
    let needed = match order {
        TemperatureOrder::None => return Ok(()),
        TemperatureOrder::Linear => 2,
        TemperatureOrder::Quadratic => 3,
    };
    let mut distinct: Vec<f64> = temps.to_vec();
    distinct.sort_by(f64::total_cmp);
    // readings within 0.01 degC count as one temperature (a stand's thermometer resolution)
    distinct.dedup_by(|a, b| (*a - *b).abs() < 0.01);
    if distinct.len() < needed {
        return Err(Error::Invalid(format!(
            "a {order} temperature fit needs positions at {needed} or more distinct temperatures (the stand has {}: {}); its temperature terms are not determined",
            distinct.len(),
            distinct
                .iter()
                .map(|t| format!("{t} degC"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(())
}

impl Method for VectorMethod {
    fn label(&self) -> String {
        format!("vector {}", self.param)
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        let t0 = Instant::now();
        let obs = data.positions();
        if obs.is_empty() {
            return Err(Error::MissingData {
                objective: "vector".into(),
                what: "training positions".into(),
            });
        }
        let probe = bound::fit_probe(self.param, &obs, &self.field)
            .map_err(|e| Error::Invalid(format!("vector calibration: {e}")))?;
        let mut stages = Vec::new();
        let (probe, temperature) = if self.temperature.is_some() {
            let t0_c = model::temperature::mean_temperature([("training", obs.as_slice())])?;
            let at = TemperatureModel::zero(self.temperature, t0_c);
            let dts = obs
                .iter()
                .enumerate()
                .map(|(i, o)| at.dt(o.temp_c, || format!("training position {i}")))
                .collect::<std::result::Result<Vec<f64>, _>>()?;
            check_temperature_spread(
                self.temperature,
                &dts.iter().map(|d| d + t0_c).collect::<Vec<_>>(),
            )?;
            let (u, v) = bound::reference_vectors(&obs, &self.field)
                .map_err(|e| Error::Invalid(format!("vector calibration: {e}")))?;
            let g: Vec<_> = obs.iter().map(|o| o.g).collect();
            let m: Vec<_> = obs.iter().map(|o| o.m).collect();
            let order = self.temperature;
            let (acc, tacc, ra) = fit_thermal(
                self.param,
                order,
                &probe.acc,
                &u,
                &g,
                &dts,
                "accelerometer with temperature terms",
            )?;
            let (mag, tmag, rm) = fit_thermal(
                self.param,
                order,
                &probe.mag,
                &v,
                &m,
                &dts,
                "magnetometer with temperature terms",
            )?;
            stages.extend([ra, rm]);
            (
                model::ProbeErrors { acc, mag },
                Some(TemperatureModel {
                    order,
                    t0_c,
                    coefficients: model::ProbeTemperature {
                        acc: tacc,
                        mag: tmag,
                    },
                }),
            )
        } else {
            (probe, None)
        };
        let calibration = Calibration::Sensor(SensorCalibration {
            parameterisation: self.param,
            acc: probe.acc,
            mag: Some(probe.mag),
            temperature,
        });
        let (az, _) = crate::method::drop_near_vertical(data.azimuth);
        let ev = calibration.evaluate(data.tilt, &az)?;
        let (u, v) = bound::reference_vectors(&obs, &self.field)
            .map_err(|e| Error::Invalid(format!("vector calibration: {e}")))?;
        let g: Vec<_> = obs.iter().map(|o| o.g).collect();
        let m: Vec<_> = obs.iter().map(|o| o.m).collect();
        let sg = bound::fit::residual_sigma(&probe.acc, self.param, "Kg", &u, &g).ok();
        let sm = bound::fit::residual_sigma(&probe.mag, self.param, "Km", &v, &m).ok();
        let mut warnings = Vec::new();
        if temperature.is_none()
            && let (Some(sg), Some(sm)) = (sg, sm)
        {
            warnings.push(format!(
                "noise estimated from the fit residuals: sigma_g = {sg:.3e}, sigma_m = {sm:.3e} (raw units per component)"
            ));
        }
        let dts_all = match &temperature {
            Some(t) => Some(
                obs.iter()
                    .enumerate()
                    .map(|(i, o)| t.dt(o.temp_c, || format!("training position {i}")))
                    .collect::<std::result::Result<Vec<f64>, _>>()?,
            ),
            None => None,
        };
        let coefficients = temperature.map(|t| t.coefficients).unwrap_or_default();
        let order = temperature.map_or(TemperatureOrder::None, |t| t.order);
        let per_sensor = [
            (&probe.acc, &coefficients.acc, &u, &g),
            (&probe.mag, &coefficients.mag, &v, &m),
        ]
        .map(|(base, temp, x, y)| {
            sensor_covariance(self.param, order, base, temp, x, y, dts_all.as_deref())
        });
        let covariance = match per_sensor {
            [Ok(a), Ok(b)] => {
                let (na, nb) = (a.nrows(), b.nrows());
                let mut c = nalgebra::DMatrix::zeros(na + nb, na + nb);
                c.view_mut((0, 0), (na, na)).copy_from(&a);
                c.view_mut((na, na), (nb, nb)).copy_from(&b);
                let mut names = self.param.sensor_names("Kg", "Og");
                names.extend(order.names("Kg", "Og"));
                names.extend(self.param.sensor_names("Km", "Om"));
                names.extend(order.names("Km", "Om"));
                Some(ParameterCovariance::new(
                    Estimator::GaussNewton,
                    names,
                    &c,
                    self.field.b,
                ))
            }
            [Err(e), _] | [_, Err(e)] => {
                warnings.push(format!("no parameter covariance: {e}"));
                None
            }
        };
        let stage = SolverReport::closed_form(
            "vector least squares",
            "linear least squares (QR)",
            obs.len(),
            t0.elapsed().as_secs_f64(),
        );
        stages.insert(0, stage);
        Ok(Fit {
            calibration,
            report: FitReport {
                method: "vector".into(),
                objective: "vector".into(),
                parameterisation: self.param.name().into(),
                start: if temperature.is_some() {
                    "the closed-form fit without temperature terms".into()
                } else {
                    "none (closed form)".into()
                },
                stages,
                parameters: Vec::new(),
                identifiability: None,
                train_inclination: ev.inclination,
                train_azimuth: ev.azimuth,
                equioscillation: None,
                covariance,
                warnings,
            },
        })
    }
}
