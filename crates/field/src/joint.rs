//! The joint refinement: every parameter at once by TRR on the physical residuals.
//!
//! Per shot: `|g| - 1`, `|m| - 1` and `g^ . m^ - sin(dip)`; per grouped shot, the chord
//! `w - d_k` between its world pointing direction `w` and its group's direction `d_k` (3
//! components; its length is `2 sin(angle / 2)`, the angle in radians to first order, and
//! it does not depend on any basis). As parameters, `d_k = a_k t1 + b_k t2 +
//! sqrt(1 - a_k^2 - b_k^2) d0_k` with `(t1, t2)` a fixed basis across the group's starting
//! direction `d0_k`; eliminated, `d_k` is the unit vector nearest the group's `w`.
//!
//! Calibrated vectors: `g = D_g^-1 A_g h_g(G' - O_g(T))`, `m = D_m^-1 A_m h_m(M'' -
//! O_m(T))` with `h_j(u) = u_j + sum_k c_kj phi_k(u_j)` per raw axis (the optional
//! non-linear terms of [`crate::terms`]; none by default; a ridge penalty row `rho c` per
//! coefficient when [`Data::ridge`] is positive) and the optional temperature terms
//! of the model crate's convention, `D = I + S1 t + S2 t^2`, `O(T) = O + O1 t + O2 t^2`
//! (diagonal per axis; `t` the scaled temperature of the shot; none by default). Raw
//! readings enter centred and scaled per sensor and temperatures centred and scaled (see
//! [`Data`]), so all parameters are of order one.

use crate::ellipsoid::sym_from;
use crate::frame::{coords_with_derivatives, partner_axes};
use crate::terms::{Basis, TermsSpec};
use model::{BodyAxis, SensorTemperature, TemperatureOrder};
use nalgebra::{Matrix3, RowVector3, Vector3};

/// Shots in the solver's coordinates.
#[derive(Debug, Clone)]
pub(crate) struct Data {
    /// Accelerometer readings, `(G' - c_g) / s_g`.
    pub g: Vec<Vector3<f64>>,
    /// Magnetometer readings, `(M'' - c_m) / s_m`.
    pub m: Vec<Vector3<f64>>,
    /// Dense group index of each shot.
    pub group: Vec<Option<usize>>,
    /// Per group: starting direction `d0` and the basis `t1`, `t2` across it (world frame).
    pub basis: Vec<[Vector3<f64>; 3]>,
    /// Weights of the `|g|`, `|m|`, dip and direction residuals (see [`weights`]).
    pub weights: [f64; 4],
    /// Per shot its scaled temperature `(T - T0) / t_scale` (empty: all zero, no
    /// temperature terms).
    pub dt: Vec<f64>,
    /// Ridge weight `rho` of the non-linear coefficients: one penalty row `rho c` each
    /// (0: none).
    pub ridge: f64,
    /// Scale of the Cauchy loss of the joint refinement, in weighted residual units (0:
    /// least squares).
    pub loss_scale: f64,
}

impl Data {
    /// The scaled temperature of shot `i`.
    #[inline]
    fn dt(&self, i: usize) -> f64 {
        self.dt.get(i).copied().unwrap_or(0.0)
    }
}

/// Residual weights `1 / s` from each residual's noise, in units of the per-component noise
/// `sigma` of a unit field, at dip `dip` (radians):
/// - a magnitude `|g| - 1`: `s = 1`;
/// - the dip `g^ . m^ - sin(dip)`: each field's noise across the other moves it by
///   `sigma cos(dip)`, so `s = sqrt(2) cos(dip)`;
/// - a direction component: gravity's noise tilts it by `sigma`, the field's noise across
///   the vertical plane turns east by `sigma / cos(dip)`; per component
///   `s = sqrt((1 + 1 / cos(dip)^2) / 2)`.
///
/// These make the joint fit a maximum-likelihood one to first order for noise of equal size
/// on both (unit) fields, and keep a device at a high dip from fitting its heading noise.
///
/// With the magnetometer's noise `rho` times the accelerometer's (`rho = 1` above), in
/// units of the accelerometer's: `|m| - 1` has `s = rho`, the dip `s = cos(dip) sqrt(1 +
/// rho^2)` and a direction component `s = sqrt((1 + rho^2 / cos(dip)^2) / 2)`. Returns the
/// weights of `|g|`, `|m|`, the dip and a direction component.
pub(crate) fn weights(dip: f64, rho: f64) -> [f64; 4] {
    // Floor cos(dip) at cos(85 deg): beyond it the fit is refused anyway.
    let c = dip.cos().abs().max(0.087);
    let r2 = rho * rho;
    [
        1.0,
        1.0 / rho,
        1.0 / (c * (1.0 + r2).sqrt()),
        1.0 / ((1.0 + r2 / (c * c)) / 2.0).sqrt(),
    ]
}

/// How the dip enters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum DipParam {
    /// A parameter (radians).
    Estimated,
    /// Known, radians.
    Known(f64),
}

/// Which columns the parameter vector has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    pub n_groups: usize,
    pub dip: DipParam,
    /// The non-linear terms.
    pub nl: TermsSpec,
    /// Temperature terms of each sensor (after the non-linear terms).
    pub temp: TemperatureOrder,
    pub axis: BodyAxis,
    /// `false`: the gauge-fixed solve parameters (symmetric `A_g`, two tilts of the pointing
    /// axis). `true`: the over-complete physical parameters (general `A_g`, a 3-component
    /// rotation of the pointing axis about its value `p0`), for the identifiability report.
    pub full: bool,
    /// `true`: the dip (when estimated) and the group directions are eliminated (variable
    /// projection): each is the mean of its residuals, which are centred instead. The same
    /// minimum with 1 + 2 x groups fewer columns; the solver runs this form.
    pub eliminate: bool,
}

impl Layout {
    fn n_ag(&self) -> usize {
        if self.full { 9 } else { 6 }
    }
    fn n_ax(&self) -> usize {
        if self.full { 3 } else { 2 }
    }
    pub fn og(&self) -> usize {
        self.n_ag()
    }
    pub fn am(&self) -> usize {
        self.og() + 3
    }
    pub fn om(&self) -> usize {
        self.am() + 9
    }
    pub fn ax(&self) -> usize {
        self.om() + 3
    }
    pub fn dip(&self) -> usize {
        self.ax() + self.n_ax()
    }
    fn n_dip(&self) -> usize {
        usize::from(self.dip == DipParam::Estimated && !self.eliminate)
    }
    /// Whether the dip is a column.
    pub fn dip_column(&self) -> bool {
        self.n_dip() == 1
    }
    pub fn nlg(&self) -> usize {
        self.dip() + self.n_dip()
    }
    pub fn nlm(&self) -> usize {
        self.nlg() + self.nl.n_acc()
    }
    /// The accelerometer's temperature terms (`s1`, `o1`, then `s2`, `o2`).
    pub fn tg(&self) -> usize {
        self.nlm() + self.nl.n_mag()
    }
    /// The magnetometer's temperature terms.
    pub fn tm(&self) -> usize {
        self.tg() + self.temp.n_terms()
    }
    pub fn grp(&self) -> usize {
        self.tm() + self.temp.n_terms()
    }
    pub fn n(&self) -> usize {
        self.grp() + if self.eliminate { 0 } else { 2 * self.n_groups }
    }

    /// This layout without elimination, and the map of its columns from `x` of this one
    /// (`None` for a column that was eliminated).
    pub fn explicit(&self) -> Layout {
        Layout {
            eliminate: false,
            ..*self
        }
    }

    /// Drop the eliminated columns of an explicit vector.
    pub fn reduce(&self, x_explicit: &[f64]) -> Vec<f64> {
        let e = self.explicit();
        let mut v = x_explicit[..e.dip()].to_vec();
        v.extend_from_slice(&x_explicit[e.nlg()..e.grp()]);
        v
    }

    /// Column names.
    pub fn names(&self, group_ids: &[u32]) -> Vec<String> {
        let xyz = ["x", "y", "z"];
        let mut v = Vec::with_capacity(self.n());
        if self.full {
            for r in xyz {
                for c in xyz {
                    v.push(format!("Ag_{r}{c}"));
                }
            }
        } else {
            for s in ["xx", "yy", "zz", "xy", "xz", "yz"] {
                v.push(format!("Ag_{s}"));
            }
        }
        for c in xyz {
            v.push(format!("Og_{c}"));
        }
        for r in xyz {
            for c in xyz {
                v.push(format!("Am_{r}{c}"));
            }
        }
        for c in xyz {
            v.push(format!("Om_{c}"));
        }
        if self.full {
            for c in xyz {
                v.push(format!("axis_rot_{c}"));
            }
        } else {
            let (u, w) = partner_axes(self.axis);
            let nm = |e: Vector3<f64>| xyz[e.iamax()];
            v.push(format!("axis_tilt_{}", nm(u)));
            v.push(format!("axis_tilt_{}", nm(w)));
        }
        if self.dip_column() {
            v.push("dip".to_string());
        }
        for (s, b) in [("g", self.nl.acc), ("m", self.nl.mag)] {
            let Some(b) = b else { continue };
            for k in 0..b.len() {
                for (j, c) in xyz.iter().enumerate() {
                    if self.nl.axes[j] {
                        v.push(format!("nl{s}_{}_{k}_{c}", b.name()));
                    }
                }
            }
        }
        v.extend(self.temp.names("Kg", "Og"));
        v.extend(self.temp.names("Km", "Om"));
        for id in group_ids
            .iter()
            .take(if self.eliminate { 0 } else { self.n_groups })
        {
            v.push(format!("group{id}_t1"));
            v.push(format!("group{id}_t2"));
        }
        v
    }
}

/// The per-axis terms `h(u)` (solver units) and their diagonal derivative.
#[inline]
pub(crate) fn terms(
    u: &Vector3<f64>,
    b: Option<Basis>,
    axes: &[bool; 3],
    c: &[[f64; 3]],
) -> (Vector3<f64>, Vector3<f64>) {
    let mut y = *u;
    let mut d = Vector3::new(1.0, 1.0, 1.0);
    let Some(b) = b else { return (y, d) };
    for j in (0..3).filter(|&j| axes[j]) {
        for (k, ck) in c.iter().enumerate() {
            let (p, dp) = b.eval(k, u[j]);
            y[j] += ck[j] * p;
            d[j] += ck[j] * dp;
        }
    }
    (y, d)
}

/// The parameters decoded from a vector.
pub(crate) struct Params {
    pub ag: Matrix3<f64>,
    pub og: Vector3<f64>,
    pub am: Matrix3<f64>,
    pub om: Vector3<f64>,
    /// Unit pointing vector and its derivative columns with respect to the axis parameters.
    pub p: Vector3<f64>,
    pub dp: [Vector3<f64>; 3],
    pub dip: f64,
    pub cg: Vec<[f64; 3]>,
    pub cm: Vec<[f64; 3]>,
    /// Temperature terms (in the scaled temperature).
    pub tg: SensorTemperature,
    pub tm: SensorTemperature,
}

pub(crate) fn v3(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

impl Layout {
    /// Decode `x`; `p0` is the reference pointing vector of the full layout.
    pub fn decode(&self, x: &[f64], p0: &Vector3<f64>) -> Params {
        let ag = if self.full {
            Matrix3::from_row_slice(&x[0..9])
        } else {
            sym_from(&x[0..6])
        };
        let og = v3(&x[self.og()..]);
        let am = Matrix3::from_row_slice(&x[self.am()..self.am() + 9]);
        let om = v3(&x[self.om()..]);
        let ax = self.ax();
        let (q, dq): (Vector3<f64>, [Vector3<f64>; 3]) = if self.full {
            let w = v3(&x[ax..]);
            // q = p0 + w x p0: column c of d q / d w is e_c x p0.
            let c = |e: Vector3<f64>| e.cross(p0);
            (
                p0 + w.cross(p0),
                [c(Vector3::x()), c(Vector3::y()), c(Vector3::z())],
            )
        } else {
            let (u, v) = partner_axes(self.axis);
            (
                self.axis.unit() + u * x[ax] + v * x[ax + 1],
                [u, v, Vector3::zeros()],
            )
        };
        let qn = q.norm();
        let p = q / qn;
        let proj = |d: Vector3<f64>| (d - p * p.dot(&d)) / qn;
        let dp = [proj(dq[0]), proj(dq[1]), proj(dq[2])];
        let dip = match self.dip {
            DipParam::Estimated if self.eliminate => 0.0,
            DipParam::Estimated => x[self.dip()],
            DipParam::Known(d) => d,
        };
        let nl = self.nl;
        let na = nl.n_axes();
        let read = |off: usize, b: Option<Basis>| -> Vec<[f64; 3]> {
            (0..b.map_or(0, |b| b.len()))
                .map(|k| {
                    let mut c = [0.0; 3];
                    for (j, cj) in c.iter_mut().enumerate() {
                        if let Some(s) = nl.axis_slot(j) {
                            *cj = x[off + na * k + s];
                        }
                    }
                    c
                })
                .collect()
        };
        Params {
            ag,
            og,
            am,
            om,
            p,
            dp,
            dip,
            cg: read(self.nlg(), nl.acc),
            cm: read(self.nlm(), nl.mag),
            tg: SensorTemperature::unpack(self.temp, &x[self.tg()..self.tm()]),
            tm: SensorTemperature::unpack(self.temp, &x[self.tm()..self.grp()]),
        }
    }
}

/// The joint problem for trr.
pub(crate) struct Joint<'a> {
    pub data: &'a Data,
    pub layout: Layout,
    /// Leave-one-out: these shots are left out (the held-out one and its exact duplicates).
    pub skip: Vec<usize>,
    /// Reference pointing vector of the full layout.
    pub p0: Vector3<f64>,
    m: usize,
}

impl<'a> Joint<'a> {
    pub fn new(data: &'a Data, layout: Layout, skip: &[usize], p0: Vector3<f64>) -> Self {
        let m = (0..data.g.len())
            .filter(|i| !skip.contains(i))
            .map(|i| if data.group[i].is_some() { 6 } else { 3 })
            .sum::<usize>()
            + Self::n_penalty(data, &layout);
        Self {
            data,
            layout,
            skip: skip.to_vec(),
            p0,
            m,
        }
    }

    /// The rms of the unweighted `|g| - 1` and `|m| - 1` residuals at `x`.
    pub fn magnitude_rms(&self, x: &[f64]) -> (f64, f64) {
        let mut r = vec![0.0; self.m];
        self.eval(x, &mut r, None);
        let [wg, wm, _, _] = self.data.weights;
        let (mut sg, mut sm, mut n, mut row) = (0.0, 0.0, 0usize, 0);
        for i in 0..self.data.g.len() {
            if self.skip.contains(&i) {
                continue;
            }
            sg += (r[row] / wg).powi(2);
            sm += (r[row + 1] / wm).powi(2);
            n += 1;
            row += if self.data.group[i].is_some() { 6 } else { 3 };
        }
        let n = n.max(1) as f64;
        ((sg / n).sqrt(), (sm / n).sqrt())
    }

    /// Ridge penalty rows: one per non-linear coefficient when the ridge is on.
    fn n_penalty(data: &Data, layout: &Layout) -> usize {
        if data.ridge > 0.0 { layout.nl.n() } else { 0 }
    }

    /// Residuals and, when `jac` is given, the row-major Jacobian.
    pub fn eval(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) {
        self.eval_means(x, r, jac);
    }

    /// The eliminated parameters at `x` (an eliminated layout): the dip (radians, when
    /// estimated) and each group's `(a, b)` (its direction in the group's basis).
    pub fn profile(&self, x: &[f64]) -> (Option<f64>, Vec<[f64; 2]>) {
        let mut r = vec![0.0; self.m];
        let (dip_mean, dirs) = self.eval_means(x, &mut r, None);
        let dip =
            (self.layout.dip == DipParam::Estimated).then(|| dip_mean.clamp(-1.0, 1.0).asin());
        let ab = dirs
            .iter()
            .zip(&self.data.basis)
            .map(|(d, [_, t1, t2])| [d.dot(t1), d.dot(t2)])
            .collect();
        (dip, ab)
    }

    /// [`Joint::eval`], returning what the elimination computes: the mean of `g^ . m^`
    /// (the eliminated `sin(dip)`) and each group's direction.
    fn eval_means(
        &self,
        x: &[f64],
        r: &mut [f64],
        mut jac: Option<&mut [f64]>,
    ) -> (f64, Vec<Vector3<f64>>) {
        let l = &self.layout;
        let elim = l.eliminate;
        let n = l.n();
        let pr = l.decode(x, &self.p0);
        let (sd, cd) = pr.dip.sin_cos();
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let mut dip_rows = Vec::with_capacity(self.data.g.len());
        let mut members: Vec<Vec<(usize, Vector3<f64>)>> = vec![Vec::new(); l.n_groups];
        let mut row = 0;
        for i in 0..self.data.g.len() {
            if self.skip.contains(&i) {
                continue;
            }
            let dt = self.data.dt(i);
            let ug = self.data.g[i] - pr.og - pr.tg.offset_change(dt);
            let (hg, dhg) = terms(&ug, l.nl.acc, &l.nl.axes, &pr.cg);
            let dg = pr.tg.scale_factors(dt);
            let g = (pr.ag * hg).component_div(&dg);
            let um = self.data.m[i] - pr.om - pr.tm.offset_change(dt);
            let (hm, dhm) = terms(&um, l.nl.mag, &l.nl.axes, &pr.cm);
            let dm = pr.tm.scale_factors(dt);
            let m = (pr.am * hm).component_div(&dm);
            let (gn, mn) = (g.norm(), m.norm());
            let (gh, mh) = (g / gn, m / mn);
            let c = gh.dot(&mh);
            r[row] = gn - 1.0;
            r[row + 1] = mn - 1.0;
            r[row + 2] = if elim && l.dip == DipParam::Estimated {
                c
            } else {
                c - sd
            };
            dip_rows.push(row + 2);
            let grouped = self.data.group[i];
            let wd = grouped.and_then(|_| coords_with_derivatives(&g, &m, &pr.p));
            // Grouped rows hold `w` (and its Jacobian) until the group pass below.
            if let Some(k) = grouped {
                let w = wd.as_ref().map_or(Vector3::repeat(f64::NAN), |cw| cw.w);
                r[row + 3..row + 6].copy_from_slice(w.as_slice());
                members[k].push((row + 3, w));
            }
            if let Some(jac) = jac.as_deref_mut() {
                let ctx = Ctx {
                    ug: &ug,
                    hg: &hg,
                    xg: &g,
                    dhg: &dhg,
                    dg: &dg,
                    um: &um,
                    hm: &hm,
                    ym: &m,
                    dhm: &dhm,
                    dm: &dm,
                    dt,
                    pr: &pr,
                };
                let z = RowVector3::zeros();
                let rows = &mut jac[row * n..];
                self.fill(&mut rows[..n], &gh.transpose(), &z, &ctx);
                self.fill(&mut rows[n..2 * n], &z, &mh.transpose(), &ctx);
                let drg = (mh - gh * c).transpose() / gn;
                let drm = (gh - mh * c).transpose() / mn;
                self.fill(&mut rows[2 * n..3 * n], &drg, &drm, &ctx);
                if l.dip_column() {
                    rows[2 * n + l.dip()] = -cd;
                }
                if let Some(cw) = &wd {
                    for q in 0..3 {
                        let rr = &mut rows[(3 + q) * n..(4 + q) * n];
                        self.fill(
                            rr,
                            &cw.dg.row(q).into_owned(),
                            &cw.dm.row(q).into_owned(),
                            &ctx,
                        );
                        let drp = cw.dp.row(q);
                        for (a, dpa) in pr.dp.iter().enumerate().take(l.n_ax()) {
                            rr[l.ax() + a] = drp.dot(&dpa.transpose());
                        }
                    }
                }
            }
            row += if grouped.is_some() { 6 } else { 3 };
        }
        // Dip: eliminated, sin(dip) is the mean of g^ . m^ and those rows are centred.
        let mut dip_mean = 0.0;
        if elim && l.dip == DipParam::Estimated && !dip_rows.is_empty() {
            let k = dip_rows.len() as f64;
            dip_mean = dip_rows.iter().map(|&i| r[i]).sum::<f64>() / k;
            for &i in &dip_rows {
                r[i] -= dip_mean;
            }
            if let Some(j) = jac.as_deref_mut() {
                let mut mrow = vec![0.0; n];
                for &i in &dip_rows {
                    for (a, b) in mrow.iter_mut().zip(&j[i * n..(i + 1) * n]) {
                        *a += b / k;
                    }
                }
                for &i in &dip_rows {
                    for (a, b) in j[i * n..(i + 1) * n].iter_mut().zip(&mrow) {
                        *a -= b;
                    }
                }
            }
        }
        // Groups: residual w_i - d_k. Eliminated: d_k = S / |S|, S = sum of the group's w
        // (the unit vector nearest to them all), d r_i = d w_i - (I - d d^T) / |S| sum d w_j.
        // Explicit: d_k = a t1 + b t2 + sqrt(1 - a^2 - b^2) d0 from the parameters.
        let mut dirs = Vec::with_capacity(l.n_groups);
        for (k, mem) in members.iter().enumerate() {
            let [d0, t1, t2] = self.data.basis[k];
            let d = if elim {
                let sum: Vector3<f64> = mem.iter().map(|(_, w)| w).sum();
                let sn = sum.norm();
                let d = sum / sn;
                if let Some(j) = jac.as_deref_mut() {
                    let proj = (Matrix3::identity() - d * d.transpose()) / sn;
                    let mut sj = vec![0.0; 3 * n];
                    for &(ri, _) in mem {
                        for (a, b) in sj.iter_mut().zip(&j[ri * n..(ri + 3) * n]) {
                            *a += b;
                        }
                    }
                    for &(ri, _) in mem {
                        for q in 0..3 {
                            for c in 0..n {
                                let corr = proj[(q, 0)] * sj[c]
                                    + proj[(q, 1)] * sj[n + c]
                                    + proj[(q, 2)] * sj[2 * n + c];
                                j[(ri + q) * n + c] -= corr;
                            }
                        }
                    }
                }
                d
            } else {
                let (a, b) = (x[l.grp() + 2 * k], x[l.grp() + 2 * k + 1]);
                let z = (1.0 - a * a - b * b).sqrt();
                if let Some(j) = jac.as_deref_mut() {
                    let da = -(t1 - d0 * (a / z));
                    let db = -(t2 - d0 * (b / z));
                    for &(ri, _) in mem {
                        for q in 0..3 {
                            j[(ri + q) * n + l.grp() + 2 * k] = da[q];
                            j[(ri + q) * n + l.grp() + 2 * k + 1] = db[q];
                        }
                    }
                }
                t1 * a + t2 * b + d0 * z
            };
            for &(ri, w) in mem {
                r[ri..ri + 3].copy_from_slice((w - d).as_slice());
            }
            dirs.push(d);
        }
        // Weights, last (the group directions do not depend on them).
        let [wg, wm, wdip, wdir] = self.data.weights;
        if [wg, wm, wdip, wdir] != [1.0; 4] {
            let mut row = 0;
            for i in 0..self.data.g.len() {
                if self.skip.contains(&i) {
                    continue;
                }
                let nr = if self.data.group[i].is_some() { 6 } else { 3 };
                for q in 0..nr {
                    let w = [wg, wm, wdip, wdir, wdir, wdir][q];
                    r[row + q] *= w;
                    if let Some(j) = jac.as_deref_mut() {
                        for v in &mut j[(row + q) * n..(row + q + 1) * n] {
                            *v *= w;
                        }
                    }
                }
                row += nr;
            }
        }
        // Ridge penalty rows, after the data rows: `rho c` per non-linear coefficient.
        let np = Self::n_penalty(self.data, l);
        if np > 0 {
            let rho = self.data.ridge;
            let first = self.m - np;
            for q in 0..np {
                r[first + q] = rho * x[l.nlg() + q];
                if let Some(j) = jac.as_deref_mut() {
                    j[(first + q) * n + l.nlg() + q] = rho;
                }
            }
        }
        (dip_mean, dirs)
    }

    /// Fill the sensor columns of one row from `d r / d g` and `d r / d m`.
    ///
    /// With `x = D^-1 A h(u)`, `u = v - O - O1 t - O2 t^2` and `q = d r / d x`, `p = (q ./
    /// d)^T A`: `d r / d A_ab = (q_a / d_a) h_b`, `d r / d O = -p .* h'(u)` (times `t`,
    /// `t^2` for `O1`, `O2`), `d r / d s1_a = -(q_a / d_a) x_a t` (times `t^2` for `s2`),
    /// `d r / d c_kj = p_j phi_k(u_j)`.
    fn fill(&self, row: &mut [f64], drg: &RowVector3<f64>, drm: &RowVector3<f64>, c: &Ctx<'_>) {
        let l = &self.layout;
        let q = drg.component_div(&c.dg.transpose());
        let u = c.hg;
        if l.full {
            for a in 0..3 {
                for b in 0..3 {
                    row[3 * a + b] = q[a] * u[b];
                }
            }
        } else {
            row[0] = q[0] * u[0];
            row[1] = q[1] * u[1];
            row[2] = q[2] * u[2];
            row[3] = q[0] * u[1] + q[1] * u[0];
            row[4] = q[0] * u[2] + q[2] * u[0];
            row[5] = q[1] * u[2] + q[2] * u[1];
        }
        let pg = q * c.pr.ag;
        let dog = -pg.component_mul(&c.dhg.transpose());
        row[l.og()..l.og() + 3].copy_from_slice(dog.as_slice());
        let qm = drm.component_div(&c.dm.transpose());
        let am = l.am();
        for a in 0..3 {
            for b in 0..3 {
                row[am + 3 * a + b] = qm[a] * c.hm[b];
            }
        }
        let pm = qm * c.pr.am;
        let dom = -pm.component_mul(&c.dhm.transpose());
        row[l.om()..l.om() + 3].copy_from_slice(dom.as_slice());
        if l.temp.is_some() {
            let t = c.dt;
            let quad = l.temp == TemperatureOrder::Quadratic;
            for (off, qq, x, dof) in [(l.tg(), &q, c.xg, &dog), (l.tm(), &qm, c.ym, &dom)] {
                for a in 0..3 {
                    let ds = -qq[a] * x[a];
                    row[off + a] = ds * t;
                    row[off + 3 + a] = dof[a] * t;
                    if quad {
                        row[off + 6 + a] = ds * t * t;
                        row[off + 9 + a] = dof[a] * t * t;
                    }
                }
            }
        }
        let na = l.nl.n_axes();
        for (off, b, p, u) in [
            (l.nlg(), l.nl.acc, &pg, c.ug),
            (l.nlm(), l.nl.mag, &pm, c.um),
        ] {
            let Some(b) = b else { continue };
            for j in 0..3 {
                let Some(s) = l.nl.axis_slot(j) else { continue };
                for k in 0..b.len() {
                    row[off + na * k + s] = p[j] * b.eval(k, u[j]).0;
                }
            }
        }
    }
}

struct Ctx<'a> {
    ug: &'a Vector3<f64>,
    hg: &'a Vector3<f64>,
    xg: &'a Vector3<f64>,
    dhg: &'a Vector3<f64>,
    dg: &'a Vector3<f64>,
    um: &'a Vector3<f64>,
    hm: &'a Vector3<f64>,
    ym: &'a Vector3<f64>,
    dhm: &'a Vector3<f64>,
    dm: &'a Vector3<f64>,
    dt: f64,
    pr: &'a Params,
}

impl trr::Problem for Joint<'_> {
    fn dims(&self) -> (usize, usize) {
        (self.m, self.layout.n())
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        self.eval(x, out, None);
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool {
        let mut r = vec![0.0; self.m];
        self.eval(x, &mut r, Some(jac));
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random shots in solver coordinates (vectors of norm ~1 in all directions), two
    /// groups, and a parameter vector near a realistic solution.
    fn problem(seed: u64, layout: Layout) -> (Data, Vec<f64>, Vector3<f64>) {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        let v = |r: &mut ChaCha8Rng| {
            Vector3::new(
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
            )
        };
        let n = 14;
        let g: Vec<_> = (0..n).map(|_| v(&mut r).normalize()).collect();
        let m: Vec<_> = (0..n).map(|_| v(&mut r).normalize()).collect();
        let group = (0..n)
            .map(|i| match i % 3 {
                0 => None,
                1 => Some(0),
                _ => Some(layout.n_groups - 1),
            })
            .collect();
        let basis = (0..layout.n_groups)
            .map(|_| {
                let d = v(&mut r).normalize();
                let t1 = d.cross(&v(&mut r)).normalize();
                [d, t1, d.cross(&t1)]
            })
            .collect();
        let mut x: Vec<f64> = (0..layout.n())
            .map(|_| r.random_range(-0.05..0.05))
            .collect();
        let diag = if layout.full { [0, 4, 8] } else { [0, 1, 2] };
        for i in diag {
            x[i] += 1.0;
        }
        for i in [0, 4, 8] {
            x[layout.am() + i] += 1.0;
        }
        if layout.dip_column() {
            x[layout.dip()] = r.random_range(0.3..1.3);
        }
        let p0 = (layout.axis.unit() + v(&mut r) * 0.02).normalize();
        (
            Data {
                g,
                m,
                group,
                basis,
                weights: weights(0.9, 1.3),
                // Scaled temperatures: order one, as the calibration makes them.
                dt: (0..n).map(|_| r.random_range(-1.5..1.5)).collect(),
                ridge: if seed.is_multiple_of(2) { 0.0 } else { 0.3 },
                loss_scale: 0.0,
            },
            x,
            p0,
        )
    }

    /// Non-linear specs of the Jacobian test: none, and each basis on one or both sensors.
    fn spec(i: usize, axis: BodyAxis) -> TermsSpec {
        let axes = crate::terms::across_axes(axis);
        let (acc, mag) = match i {
            0 => (None, None),
            1 => (Some(Basis::Odd { order: 1 }), Some(Basis::Odd { order: 1 })),
            2 => (Some(Basis::Odd { order: 2 }), Some(Basis::Odd { order: 2 })),
            3 => (None, Some(Basis::Gaussian { centres: 3 })),
            _ => (Some(Basis::Quadratic), Some(Basis::Gaussian { centres: 5 })),
        };
        TermsSpec { acc, mag, axes }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The analytic Jacobian equals central differences. Step 1e-6 on parameters of
        /// order one: truncation error ~h^2 * |r'''| ~ 1e-12 and round-off ~eps / h ~ 1e-10,
        /// so 1e-7 absolute (relative to entries of order one) leaves a wide margin.
        #[test]
        fn jacobian_matches_central_differences(
            seed in 0u64..1_000_000,
            full in any::<bool>(),
            order in 0usize..5,
            estimated in any::<bool>(),
            axis in 0usize..3,
            skip in proptest::option::of(0usize..14),
            eliminate in any::<bool>(),
            temp in 0usize..3,
        ) {
            let layout = Layout {
                eliminate,
                n_groups: 2,
                dip: if estimated { DipParam::Estimated } else { DipParam::Known(0.9) },
                nl: spec(order, BodyAxis::ALL[axis]),
                temp: TemperatureOrder::ALL[temp],
                axis: BodyAxis::ALL[axis],
                full,
            };
            let (data, x, p0) = problem(seed, layout);
            let prob = Joint::new(&data, layout, skip.as_slice(), p0);
            let (m, n) = trr::Problem::dims(&prob);
            let mut r = vec![0.0; m];
            let mut jac = vec![0.0; m * n];
            prob.eval(&x, &mut r, Some(&mut jac));
            let h = 1e-6;
            let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
            for c in 0..n {
                let mut xp = x.clone();
                xp[c] += h;
                let mut xm = x.clone();
                xm[c] -= h;
                prob.eval(&xp, &mut rp, None);
                prob.eval(&xm, &mut rm, None);
                for i in 0..m {
                    let fd = (rp[i] - rm[i]) / (2.0 * h);
                    let an = jac[i * n + c];
                    prop_assert!((fd - an).abs() < 1e-7 * (1.0 + an.abs()),
                        "row {i} col {c} ({}): analytic {an} vs fd {fd}", layout.names(&[0, 1])[c]);
                }
            }
        }
    }

    #[test]
    fn names_match_columns() {
        for full in [false, true] {
            for (order, temp) in (0..3).zip(TemperatureOrder::ALL) {
                let l = Layout {
                    eliminate: false,
                    n_groups: 3,
                    dip: DipParam::Estimated,
                    nl: spec(order, BodyAxis::Y),
                    temp,
                    axis: BodyAxis::Y,
                    full,
                };
                let names = l.names(&[4, 7, 9]);
                assert_eq!(names.len(), l.n());
                assert_eq!(names[l.og()], "Og_x");
                assert_eq!(names[l.am()], "Am_xx");
                assert_eq!(names[l.om() + 2], "Om_z");
                assert_eq!(names[l.dip()], "dip");
                assert_eq!(names[l.grp() + 5], "group9_t2");
                if temp.is_some() {
                    assert_eq!(names[l.tg()], "Kg_s1_x");
                    assert_eq!(names[l.tg() + 5], "Og_o1_z");
                    assert_eq!(names[l.tm() + 1], "Km_s1_y");
                    assert_eq!(names[l.tm() + 3], "Om_o1_x");
                }
                if temp == TemperatureOrder::Quadratic {
                    assert_eq!(names[l.tm() + 8], "Km_s2_z");
                    assert_eq!(names[l.tm() + 11], "Om_o2_z");
                }
                if !full {
                    // y axis: its tilts are towards z and x.
                    assert_eq!(names[l.ax()], "axis_tilt_z");
                    assert_eq!(names[l.ax() + 1], "axis_tilt_x");
                }
            }
        }
    }
}
