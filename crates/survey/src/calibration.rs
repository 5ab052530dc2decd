//! A calibration's residual error as position uncertainty along a well.
//!
//! A calibration estimates the sensor parameters `theta` (the `model` crate's
//! parameterisations) with a covariance `Sigma`. Its residual error `theta_true -
//! theta_hat` is the same at every station of a survey: one systematic source. At station
//! k with attitude (INC, AZ, TF) the sensitivities `S_k = d(INC, AZ) / d(theta)` come from
//! the sensor model: the ideal probe vectors `g = C e_z`, `m = C [cos Dip, 0, sin Dip]`
//! (times the calibration's corrected norms), the raw readings `K v + O` of the sensor
//! whose true parameters differ from the calibration's, corrected with the calibration's,
//! differentiated by the `model` crate's adjoint form ([`model::PreparedSensor::gradient`]
//! with the inclination and azimuth gradients of eqs 19, 20). The position error is
//! `E_k = sum_{j<k} (A_j + B_j) S_j + A_k S_k` with the balanced-tangential derivatives of
//! [`crate::geometry`] and the covariance `C_k = E_k Sigma E_k^T`, exact to first order.
//!
//! Near vertical the azimuth sensitivity grows as `1 / sin I` while `dr/dAz` shrinks as
//! `sin I`; the product is evaluated at `max(I, 1e-12 rad)`, within about 1e-12 relative of its
//! limit.

use crate::covariance::{PositionCovariances, SourceCovariance};
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::site::Site;
use crate::tool_model::{Propagation, Source, ToolModel};
use crate::trajectory::Trajectory;
use crate::weighting::Weighting;
use model::residual::{azimuth_gradient, inclination_gradient};
use model::{Attitude, Free, Parameterisation, PreparedSensor, SensorErrors};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};

/// The smallest inclination at which sensitivities are evaluated (radians).
pub const MIN_INC: f64 = 1e-12;

/// The toolface at each station.
#[derive(Debug, Clone, PartialEq)]
pub enum Toolface {
    /// One toolface per station (radians), same length as the trajectory.
    PerStation(Vec<f64>),
    /// The trajectory's `toolface_deg` column (every station except the first needs one).
    FromTrajectory,
    /// The covariance averaged over a toolface uniform on [0, 2 pi) and common to all
    /// stations, by the 5-point equally spaced rule (exact: the covariance is a
    /// trigonometric polynomial of degree 4 in the toolface).
    Averaged,
}

/// A calibration: parameter layout, nominal values and covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Parameterisation of each sensor.
    pub param: Parameterisation,
    /// Which sensors `theta` holds (accelerometer first), as `model::AngleResiduals`.
    pub free: Free,
    /// Nominal parameters, the layout of `model::AngleResiduals::names` without
    /// temperature terms.
    pub theta: Vec<f64>,
    /// Their covariance, p x p, in the units of `theta`.
    pub covariance: DMatrix<f64>,
    /// Norm of the corrected gravity (incal's convention: 1).
    pub g_norm: f64,
    /// Norm of the corrected field (incal's convention: the calibration's B, 1 by default).
    pub b_norm: f64,
}

impl Calibration {
    /// A calibration from a row-major covariance (`p * p` entries), checked: lengths,
    /// finiteness, symmetry, positive norms (positive definiteness is checked where the
    /// covariance is factored, with an error naming the parameter).
    pub fn from_row_major(
        param: Parameterisation,
        free: Free,
        theta: Vec<f64>,
        covariance: &[f64],
        g_norm: f64,
        b_norm: f64,
    ) -> Result<Self> {
        let p = theta.len();
        if covariance.len() != p * p {
            return Err(Error::Calibration(format!(
                "the covariance has {} entries, theta has {p} (needs {})",
                covariance.len(),
                p * p
            )));
        }
        let cal = Self {
            param,
            free,
            theta,
            covariance: DMatrix::from_row_slice(p, p, covariance),
            g_norm,
            b_norm,
        };
        cal.check()?;
        Ok(cal)
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        match self.free {
            Free::Both => 2 * self.param.n_sensor(),
            Free::Acc | Free::Mag => self.param.n_sensor(),
        }
    }

    /// Parameter names (`Kg_xx`, ..., `Om_z`).
    pub fn names(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.free != Free::Mag {
            v.extend(self.param.sensor_names("Kg", "Og"));
        }
        if self.free != Free::Acc {
            v.extend(self.param.sensor_names("Km", "Om"));
        }
        v
    }

    fn check(&self) -> Result<()> {
        let p = self.n_params();
        if self.theta.len() != p {
            return Err(Error::Calibration(format!(
                "theta has {} entries, the {} parameterisation of {:?} needs {p}",
                self.theta.len(),
                self.param,
                self.free
            )));
        }
        if self.covariance.nrows() != p || self.covariance.ncols() != p {
            return Err(Error::Calibration(format!(
                "the covariance is {}x{}, theta has {p} entries",
                self.covariance.nrows(),
                self.covariance.ncols()
            )));
        }
        let names = self.names();
        for i in 0..p {
            for j in 0..p {
                let (a, b) = (self.covariance[(i, j)], self.covariance[(j, i)]);
                if !a.is_finite() {
                    return Err(Error::Calibration(format!(
                        "covariance entry ({}, {}) is not finite ({a})",
                        names[i], names[j]
                    )));
                }
                if (a - b).abs() > 1e-9 * (a.abs() + b.abs()) {
                    return Err(Error::Calibration(format!(
                        "the covariance is not symmetric at ({}, {}): {a} against {b}",
                        names[i], names[j]
                    )));
                }
            }
        }
        if !(self.g_norm.is_finite()
            && self.g_norm > 0.0
            && self.b_norm.is_finite()
            && self.b_norm > 0.0)
        {
            return Err(Error::Calibration(format!(
                "g_norm {} and b_norm {} must be positive",
                self.g_norm, self.b_norm
            )));
        }
        Ok(())
    }

    /// The lower Cholesky factor of the covariance; singular or indefinite is an error
    /// naming the pivot's parameter.
    pub fn cholesky(&self) -> Result<DMatrix<f64>> {
        self.check()?;
        let c = &self.covariance;
        let p = c.nrows();
        let mut l = DMatrix::zeros(p, p);
        for j in 0..p {
            let mut d = c[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            // singular: the pivot lost all but 1e-12 of the parameter's own variance
            if d.is_nan() || d <= 1e-12 * c[(j, j)] || d <= 0.0 {
                return Err(Error::SingularCovariance {
                    pivot: j,
                    name: self.names()[j].clone(),
                    value: d,
                });
            }
            let d = d.sqrt();
            l[(j, j)] = d;
            for i in j + 1..p {
                let mut s = c[(i, j)];
                for k in 0..j {
                    s -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = s / d;
            }
        }
        Ok(l)
    }

    /// A factor `F` (p x r) with `F F^T` the covariance: the Cholesky factor when the
    /// covariance is positive definite, else, for a positive semi-definite one (a
    /// calibration whose gauges its file's convention fixes has zero variance along the
    /// constraints), the eigenvectors of its positive eigenvalues times their square roots.
    /// An eigenvalue below `-1e-9` of the largest (a symmetric eigensolver's rounding is
    /// about `p eps` of it) is an error naming the parameters that lead its direction.
    pub fn factor(&self) -> Result<DMatrix<f64>> {
        match self.cholesky() {
            Ok(l) => Ok(l),
            Err(Error::SingularCovariance { .. }) => self.semidefinite_factor(),
            Err(e) => Err(e),
        }
    }

    fn semidefinite_factor(&self) -> Result<DMatrix<f64>> {
        let eig = SymmetricEigen::new(self.covariance.clone());
        let top = eig.eigenvalues.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let names = self.names();
        let mut cols = Vec::new();
        for (i, &l) in eig.eigenvalues.iter().enumerate() {
            let v = eig.eigenvectors.column(i);
            if l < -1e-9 * top || top.is_nan() || top <= 0.0 {
                let mut lead: Vec<(usize, f64)> = v.iter().copied().enumerate().collect();
                lead.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
                return Err(Error::NotSemiDefinite {
                    value: l,
                    direction: lead
                        .iter()
                        .take(2)
                        .map(|(j, c)| format!("{c:+.3} {}", names[*j]))
                        .collect::<Vec<_>>()
                        .join(" "),
                });
            }
            if l > 1e-12 * top {
                cols.push(v * l.sqrt());
            }
        }
        Ok(DMatrix::from_columns(&cols))
    }

    /// The prepared sensors; a sensor not in `theta` is ideal (its error is not part of
    /// the calibration, and the sensitivities never read it).
    fn prepared(&self) -> Result<(PreparedSensor, PreparedSensor)> {
        let ns = self.param.n_sensor();
        let ideal = |name| PreparedSensor::fixed(self.param, &SensorErrors::ideal(1.0), name);
        let acc = match self.free {
            Free::Mag => ideal("Kg")?,
            _ => self.param.prepare(&self.theta[..ns], "Kg")?,
        };
        let mag = match self.free {
            Free::Acc => ideal("Km")?,
            Free::Mag => self.param.prepare(&self.theta[..ns], "Km")?,
            Free::Both => self.param.prepare(&self.theta[ns..], "Km")?,
        };
        Ok((acc, mag))
    }
}

/// Per-station sensitivities of a calibration, `d INC / d theta` and
/// `sin(I) d AZ / d theta`.
#[derive(Debug, Clone)]
pub struct Sensitivities {
    acc: PreparedSensor,
    mag: PreparedSensor,
    free: Free,
    ns: usize,
    p: usize,
    field: Vector3<f64>,
    g_norm: f64,
}

impl Sensitivities {
    /// Prepare a calibration's sensors at a site (its dip).
    pub fn new(cal: &Calibration, site: &Site) -> Result<Self> {
        cal.check()?;
        let (acc, mag) = cal.prepared()?;
        Ok(Self {
            acc,
            mag,
            free: cal.free,
            ns: cal.param.n_sensor(),
            p: cal.n_params(),
            field: Vector3::new(site.dip.cos(), 0.0, site.dip.sin()) * cal.b_norm,
            g_norm: cal.g_norm,
        })
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.p
    }

    /// At inclination `inc`, magnetic azimuth `azm` and toolface `tf` (radians): writes
    /// `d INC / d theta` into `s_inc` and `d AZ / d theta` into `s_az` (length p): the
    /// change of the measured angles when the sensor's true parameters exceed the
    /// calibration's by one unit.
    pub fn at(&self, inc: f64, azm: f64, tf: f64, s_inc: &mut [f64], s_az: &mut [f64]) {
        let c = Attitude { inc, az: azm, tf }.rotation();
        let g = c * Vector3::new(0.0, 0.0, self.g_norm);
        let m = c * self.field;
        self.at_vectors(&g, &m, s_inc, s_az);
    }

    /// The probe vectors at toolface zero for inclination `inc` and magnetic azimuth
    /// `azm`: `Ry(INC) Rz(AZ) (g_norm e_z)` and `Ry(INC) Rz(AZ) field`. Rotating both by
    /// `Rz(TF)` gives the vectors at toolface TF.
    pub fn vectors_at_zero_toolface(&self, inc: f64, azm: f64) -> (Vector3<f64>, Vector3<f64>) {
        let c = Attitude {
            inc,
            az: azm,
            tf: 0.0,
        }
        .rotation();
        (c * Vector3::new(0.0, 0.0, self.g_norm), c * self.field)
    }

    /// As [`Self::at`], from the ideal probe-frame vectors `g` and `m`.
    pub fn at_vectors(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        s_inc: &mut [f64],
        s_az: &mut [f64],
    ) {
        let wi = inclination_gradient(g);
        let (wg, wm) = azimuth_gradient(g, m);
        self.from_gradients(&[*g, *m, wi, wg, wm], s_inc, s_az);
    }

    /// The angle gradients at the probe vectors: `[g, m, dINC/dg, dAZ/dg, dAZ/dm]`. Under
    /// a toolface rotation `Rz(TF)` all five rotate together (INC and AZ do not change
    /// when g and m turn about the probe axis), so they are computed once per station and
    /// rotated for each toolface.
    pub fn gradients(g: &Vector3<f64>, m: &Vector3<f64>) -> [Vector3<f64>; 5] {
        let wi = inclination_gradient(g);
        let (wg, wm) = azimuth_gradient(g, m);
        [*g, *m, wi, wg, wm]
    }

    /// As [`Self::at_vectors`], from [`Self::gradients`].
    pub fn from_gradients(&self, v: &[Vector3<f64>; 5], s_inc: &mut [f64], s_az: &mut [f64]) {
        let [g, m, wi, wg, wm] = v;
        s_inc.fill(0.0);
        s_az.fill(0.0);
        let ns = self.ns;
        match self.free {
            Free::Acc => {
                self.acc.gradient(wi, g, -1.0, &mut s_inc[..ns]);
                self.acc.gradient(wg, g, -1.0, &mut s_az[..ns]);
            }
            Free::Mag => {
                self.mag.gradient(wm, m, -1.0, &mut s_az[..ns]);
            }
            Free::Both => {
                self.acc.gradient(wi, g, -1.0, &mut s_inc[..ns]);
                self.acc.gradient(wg, g, -1.0, &mut s_az[..ns]);
                self.mag.gradient(wm, m, -1.0, &mut s_az[ns..]);
            }
        }
    }
}

/// The toolface of every station for one pass: a list of passes (one, or five for
/// [`Toolface::Averaged`]).
fn toolface_passes(tf: &Toolface, traj: &Trajectory) -> Result<Vec<Vec<f64>>> {
    let n = traj.len();
    match tf {
        Toolface::PerStation(v) => {
            if v.len() != n {
                return Err(Error::Calibration(format!(
                    "{} toolfaces for {n} stations",
                    v.len()
                )));
            }
            if let Some(i) = v.iter().position(|t| !t.is_finite()) {
                return Err(Error::Station {
                    index: i,
                    message: format!("toolface {} is not finite", v[i]),
                });
            }
            Ok(vec![v.clone()])
        }
        Toolface::FromTrajectory => {
            let mut v = Vec::with_capacity(n);
            for (i, s) in traj.stations().iter().enumerate() {
                match s.toolface {
                    Some(t) => v.push(t),
                    None if i == 0 => v.push(0.0),
                    None => {
                        return Err(Error::Station {
                            index: i,
                            message: "no toolface (column `toolface_deg`): give every station's toolface or average over toolface".into(),
                        });
                    }
                }
            }
            Ok(vec![v])
        }
        Toolface::Averaged => Ok((0..5)
            .map(|q| vec![std::f64::consts::TAU * q as f64 / 5.0; n])
            .collect()),
    }
}

/// Propagate a factor `F` (p x r, `Sigma = F F^T`): the total NEV covariance at every
/// station and, when `per_column`, each column's.
///
/// Per station: the sensitivities (2 x p), `t = F^T s` (2 x r), the rank-2 update of the
/// running 3 x r error matrix, and `Q Q^T`: O(p r) per station, flat arrays.
fn propagate_factor(
    geom: &Geometry,
    sens: &Sensitivities,
    site: &Site,
    traj: &Trajectory,
    passes: &[Vec<f64>],
    f: &DMatrix<f64>,
    per_column: bool,
) -> (Vec<Matrix3<f64>>, Vec<Vec<Matrix3<f64>>>) {
    let lower = (0..f.nrows()).all(|i| (i + 1..f.ncols()).all(|j| f[(i, j)] == 0.0));
    let n = geom.len();
    let p = sens.n_params();
    let r = f.ncols();
    let w = 1.0 / passes.len() as f64;
    let mut total = vec![Matrix3::zeros(); n];
    let mut cols = if per_column {
        vec![vec![Matrix3::zeros(); n]; r]
    } else {
        Vec::new()
    };
    // F row-major (row j: parameter j's loadings on the r columns), so that `t = F^T s`
    // is a sum of axpys over j, which vectorises (a dot product's reduction does not)
    let fr: Vec<f64> = (0..p)
        .flat_map(|j| f.row(j).iter().copied().collect::<Vec<_>>())
        .collect();
    let (mut si, mut sa) = (vec![0.0; p], vec![0.0; p]);
    let (mut ti, mut ta) = (vec![0.0; r], vec![0.0; r]);
    // running sums of the error vectors, by axis (N, E, V), and the station's own
    let mut sum = [vec![0.0; r], vec![0.0; r], vec![0.0; r]];
    let mut star = [vec![0.0; r], vec![0.0; r], vec![0.0; r]];
    let st = traj.stations();
    // per station: the vectors at toolface zero and sin I (the same in every pass)
    // per station: the vectors and angle gradients at toolface zero, and sin I (the same
    // in every pass; a toolface rotates all five vectors)
    let base: Vec<([Vector3<f64>; 5], f64)> = (0..n)
        .map(|k| {
            let inc = st[k].inc.max(MIN_INC);
            let (g, m) = sens.vectors_at_zero_toolface(inc, site.magnetic_azimuth(st[k].az));
            (Sensitivities::gradients(&g, &m), inc.sin())
        })
        .collect();
    for tfs in passes {
        sum.iter_mut().for_each(|v| v.fill(0.0));
        let mut rz_of = (f64::NAN, Matrix3::identity());
        for k in 1..n {
            let (v0, sin_i) = &base[k];
            if tfs[k] != rz_of.0 {
                rz_of = (tfs[k], model::attitude::rz(tfs[k]));
            }
            let rz = &rz_of.1;
            let v = [rz * v0[0], rz * v0[1], rz * v0[2], rz * v0[3], rz * v0[4]];
            sens.from_gradients(&v, &mut si, &mut sa);
            ti.fill(0.0);
            ta.fill(0.0);
            for (j, ((row, &x), &y)) in fr.chunks_exact(r).zip(&si).zip(&sa).enumerate() {
                // a lower-triangular factor has row j zero beyond column j; the
                // inclination never depends on the magnetometer (x = 0 there)
                let row = if lower { &row[..=j.min(r - 1)] } else { row };
                if x != 0.0 {
                    for (a, fv) in ti.iter_mut().zip(row) {
                        *a += fv * x;
                    }
                }
                if y != 0.0 {
                    let y = y * sin_i;
                    for (b, fv) in ta.iter_mut().zip(row) {
                        *b += fv * y;
                    }
                }
            }
            let [_, ai, aa] = &geom.a[k];
            let [_, bi, ba] = &geom.b[k];
            for d in 0..3 {
                let (ad, aad, bd, bad) = (ai[d], aa[d], bi[d], ba[d]);
                for (((s, q), x), y) in sum[d].iter_mut().zip(star[d].iter_mut()).zip(&ti).zip(&ta)
                {
                    *q = *s + ad * x + aad * y;
                    *s = *q + bd * x + bad * y;
                }
            }
            // the six entries of Q Q^T in one sweep (six independent accumulators)
            let (mut nn, mut ee, mut vv, mut ne, mut nv, mut ev) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for ((x, y), z) in star[0].iter().zip(&star[1]).zip(&star[2]) {
                nn += x * x;
                ee += y * y;
                vv += z * z;
                ne += x * y;
                nv += x * z;
                ev += y * z;
            }
            total[k] += Matrix3::new(nn, ne, nv, ne, ee, ev, nv, ev, vv) * w;
            if per_column {
                for (c, col) in cols.iter_mut().enumerate() {
                    let v = Vector3::new(star[0][c], star[1][c], star[2][c]);
                    col[k] += v * v.transpose() * w;
                }
            }
        }
    }
    (total, cols)
}

/// The position covariance of a calibration along a well: one systematic source `CAL`.
pub fn calibration_covariance(
    traj: &Trajectory,
    site: &Site,
    cal: &Calibration,
    toolface: &Toolface,
) -> Result<PositionCovariances> {
    let geom = Geometry::new(traj, site);
    calibration_covariance_on(&geom, traj, site, cal, toolface)
}

/// [`calibration_covariance`] on a precomputed [`Geometry`] of the same trajectory and site.
pub fn calibration_covariance_on(
    geom: &Geometry,
    traj: &Trajectory,
    site: &Site,
    cal: &Calibration,
    toolface: &Toolface,
) -> Result<PositionCovariances> {
    let l = cal.factor()?;
    let sens = Sensitivities::new(cal, site)?;
    let passes = toolface_passes(toolface, traj)?;
    let (total, _) = propagate_factor(geom, &sens, site, traj, &passes, &l, false);
    Ok(PositionCovariances {
        points: geom.points.clone(),
        hla_rotation: geom.hla.clone(),
        sources: vec![SourceCovariance {
            code: "CAL".into(),
            propagation: Propagation::Systematic,
            nev: total.clone(),
        }],
        total,
    })
}

/// [`calibration_covariance_on`] with the covariance given by a factor `F` (p x r,
/// `Sigma = F F^T`): for a positive semi-definite covariance with no Cholesky factor, such
/// as a Cramer-Rao bound's generalised inverse whose gauge directions have zero variance.
/// `cal.covariance` is not read.
pub fn calibration_covariance_factored(
    geom: &Geometry,
    traj: &Trajectory,
    site: &Site,
    cal: &Calibration,
    factor: &DMatrix<f64>,
    toolface: &Toolface,
) -> Result<PositionCovariances> {
    if factor.nrows() != cal.n_params() || factor.iter().any(|x| !x.is_finite()) {
        return Err(Error::Calibration(format!(
            "the covariance factor is {}x{} (finite entries expected), the calibration has {} parameters",
            factor.nrows(),
            factor.ncols(),
            cal.n_params()
        )));
    }
    let sens = Sensitivities::new(cal, site)?;
    let passes = toolface_passes(toolface, traj)?;
    let (total, _) = propagate_factor(geom, &sens, site, traj, &passes, factor, false);
    Ok(PositionCovariances {
        points: geom.points.clone(),
        hla_rotation: geom.hla.clone(),
        sources: vec![SourceCovariance {
            code: "CAL".into(),
            propagation: Propagation::Systematic,
            nev: total.clone(),
        }],
        total,
    })
}

/// One systematic term per eigenvector of the calibration covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenTerm {
    /// `CAL-E1`, `CAL-E2`, ... (largest eigenvalue first).
    pub code: String,
    /// 1-sigma magnitude: the square root of the eigenvalue.
    pub sigma: f64,
    /// The unit eigenvector, in the layout of `theta`.
    pub direction: Vec<f64>,
}

/// Export (a): the calibration as one systematic term per eigenvector of its covariance,
/// with each term's position covariance along the well. Exact: the terms' covariances sum
/// to [`calibration_covariance`]'s, correlations kept.
pub fn eigen_terms(
    traj: &Trajectory,
    site: &Site,
    cal: &Calibration,
    toolface: &Toolface,
) -> Result<(Vec<EigenTerm>, PositionCovariances)> {
    cal.factor()?; // the same checks and errors as the total
    let eig = SymmetricEigen::new(cal.covariance.clone());
    let p = cal.n_params();
    let mut order: Vec<usize> = (0..p).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut f = DMatrix::zeros(p, p);
    let mut terms = Vec::with_capacity(p);
    for (c, &i) in order.iter().enumerate() {
        let sigma = eig.eigenvalues[i].max(0.0).sqrt();
        let v = eig.eigenvectors.column(i);
        f.set_column(c, &(v * sigma));
        terms.push(EigenTerm {
            code: format!("CAL-E{}", c + 1),
            sigma,
            direction: v.iter().copied().collect(),
        });
    }
    let geom = Geometry::new(traj, site);
    let sens = Sensitivities::new(cal, site)?;
    let passes = toolface_passes(toolface, traj)?;
    let (total, cols) = propagate_factor(&geom, &sens, site, traj, &passes, &f, true);
    let sources = terms
        .iter()
        .zip(cols)
        .map(|(t, nev)| SourceCovariance {
            code: t.code.clone(),
            propagation: Propagation::Systematic,
            nev,
        })
        .collect();
    Ok((
        terms,
        PositionCovariances {
            points: geom.points.clone(),
            hla_rotation: geom.hla.clone(),
            sources,
            total,
        },
    ))
}

/// Export (b): an ISCWSA-compatible summary of the calibration's magnitudes (ABXY, ABZ,
/// ASXY, ASZ, MBXY, MBZ, MSXY, MSZ, XYM) as a tool model of the shipped format, from the
/// covariance's diagonal. What it loses against [`eigen_terms`] is in the crate README.
pub fn iscwsa_summary(cal: &Calibration, site: &Site) -> Result<ToolModel> {
    cal.check()?;
    let (acc, mag) = cal.prepared()?;
    let names = cal.names();
    let var = |name: String| -> f64 {
        names
            .iter()
            .position(|n| *n == name)
            .map_or(0.0, |i| cal.covariance[(i, i)].max(0.0))
    };
    let param = cal.param;
    // per sensor: bias per axis (in corrected units), scale per axis, z-axis tilt
    let sensor = |k: &str, o: &str, s: &PreparedSensor, norm: f64| -> ([f64; 3], [f64; 3], f64) {
        let kk = &s.errors.k;
        let mut bias = [0.0; 3];
        let mut scale = [0.0; 3];
        const AX: [&str; 3] = ["x", "y", "z"];
        for r in 0..3 {
            let row = kk.row(r).norm();
            bias[r] = var(format!("{o}_{}", AX[r])).sqrt() / (row * norm);
            scale[r] = match param {
                Parameterisation::Axes => var(format!("{k}_scale_{}", AX[r])).sqrt() / row,
                _ => var(format!("{k}_{}{}", AX[r], AX[r])).sqrt() / kk[(r, r)].abs(),
            };
        }
        let kzz = kk[(2, 2)].abs();
        let tilt = match param {
            Parameterisation::Symmetric => {
                ((var(format!("{k}_xz")) + var(format!("{k}_yz"))) / 2.0).sqrt() / kzz
            }
            Parameterisation::Full => {
                ((var(format!("{k}_zx")) + var(format!("{k}_zy"))) / 2.0).sqrt() / kzz
            }
            Parameterisation::Axes => {
                ((var(format!("{k}_mis_zx")) + var(format!("{k}_mis_zy"))) / 2.0).sqrt()
            }
        };
        (bias, scale, tilt)
    };
    let rms2 = |a: [f64; 3]| ((a[0] * a[0] + a[1] * a[1]) / 2.0).sqrt();
    let mut sources = Vec::new();
    let mut push = |code: &str, w: Weighting, m: f64| {
        sources.push(Source {
            code: code.to_string(),
            weighting: w,
            magnitude: m,
            unit: w.unit().to_string(),
            propagation: Propagation::Systematic,
            description: "calibration residual (summary of its covariance's diagonal)".into(),
        })
    };
    let mut tilt = Vec::new();
    if cal.free != Free::Mag {
        let (b, s, t) = sensor("Kg", "Og", &acc, cal.g_norm);
        let abxy = rms2(b) * site.g;
        push("ABXY-TI1S", Weighting::AbxyTi1, abxy);
        push("ABXY-TI2S", Weighting::AbxyTi2, abxy);
        push("ABZ", Weighting::Abz, b[2] * site.g);
        let asxy = rms2(s);
        push("ASXY-TI1S", Weighting::AsxyTi1, asxy);
        push("ASXY-TI2S", Weighting::AsxyTi2, asxy);
        push("ASXY-TI3S", Weighting::AsxyTi3, asxy);
        push("ASZ", Weighting::Asz, s[2]);
        tilt.push(t);
    }
    if cal.free != Free::Acc {
        let (b, s, t) = sensor("Km", "Om", &mag, cal.b_norm);
        let mbxy = rms2(b) * site.b_nt;
        push("MBXY-TI1S", Weighting::MbxyTi1, mbxy);
        push("MBXY-TI2S", Weighting::MbxyTi2, mbxy);
        push("MBZ", Weighting::Mbz, b[2] * site.b_nt);
        let msxy = rms2(s);
        push("MSXY-TI1S", Weighting::MsxyTi1, msxy);
        push("MSXY-TI2S", Weighting::MsxyTi2, msxy);
        push("MSXY-TI3S", Weighting::MsxyTi3, msxy);
        push("MSZ", Weighting::Msz, s[2]);
        tilt.push(t);
    }
    let xym = (tilt.iter().map(|t| t * t).sum::<f64>() / tilt.len() as f64)
        .sqrt()
        .to_degrees();
    push("XYM1", Weighting::Xym1, xym);
    push("XYM2", Weighting::Xym2, xym);
    Ok(ToolModel {
        name: "calibration summary".into(),
        sources,
    })
}
