//! What the error propagation needs at every station, computed once per well: the
//! derivatives of the balanced-tangential leg displacements with respect to each
//! station's depth, inclination and azimuth (SPE 67616 appendix A), in metres.
//!
//! Leg k runs from station k-1 to station k:
//! `dr_k = dMD_k / 2 (t_{k-1} + t_k)`, `t = (sin I cos A, sin I sin A, cos I)`. For station
//! k, `A_k = d dr_k / d p_k` (the leg ending there) and `B_k = d dr_{k+1} / d p_k` (the leg
//! leaving it):
//!
//! - depth: `A = (t_{k-1} + t_k) / 2`, `B = -(t_k + t_{k+1}) / 2`;
//! - inclination: `A = dMD_k / 2 h_k`, `B = dMD_{k+1} / 2 h_k`, `h = (cos I cos A, cos I sin A, -sin I)`;
//! - azimuth, divided by `sin I_k`: `A = dMD_k / 2 l_k`, `B = dMD_{k+1} / 2 l_k`,
//!   `l = (-sin A, cos A, 0)`.
//!
//! The first leg's inclination and azimuth derivatives are doubled (the workbook's surface
//! tie-on, Rev 5.02); station 0 carries no error.

use crate::mincurve::Point;
use crate::site::Site;
use crate::trajectory::Trajectory;
use crate::weighting::{FieldTerms, StationTerms, XCL_TAU};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{PI, TAU};

/// The per-station derivatives of a well, metres and radians.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Minimum-curvature points, in the trajectory's depth unit.
    pub points: Vec<Point>,
    /// What the weighting functions read at each station.
    pub terms: Vec<StationTerms>,
    /// `A_k` columns: depth, inclination, azimuth / sin I.
    pub a: Vec<[Vector3<f64>; 3]>,
    /// `B_k` columns (zero at the last station).
    pub b: Vec<[Vector3<f64>; 3]>,
    /// `sin I_k` (to turn the azimuth column back into `dr/dAz`).
    pub sin_inc: Vec<f64>,
    /// NEV to HLA rotation per station (rows: high side, lateral, along hole; Williamson A-28).
    pub hla: Vec<Matrix3<f64>>,
    /// Course-length term on the high side: `dMD max(|dInc|, tau dMD)`, m.
    pub xcl_h: Vec<f64>,
    /// Course-length term laterally: `dMD max(|sin(Inc) dAz|, tau dMD)`, m.
    pub xcl_l: Vec<f64>,
    /// The site's field terms.
    pub field: FieldTerms,
}

/// Inclination below which a station counts as vertical (the workbook's 0.0001 degrees).
pub const VERTICAL_INC: f64 = 0.0001 * PI / 180.0;

impl Geometry {
    /// Precompute the derivatives of a trajectory at a site.
    pub fn new(traj: &Trajectory, site: &Site) -> Self {
        let st = traj.stations();
        let n = st.len();
        let to_m = traj.unit().to_metres();
        let points = traj.positions();
        let mut terms = Vec::with_capacity(n);
        let mut tang = Vec::with_capacity(n);
        let mut hs = Vec::with_capacity(n);
        let mut lat = Vec::with_capacity(n);
        let mut hla = Vec::with_capacity(n);
        let mut sin_inc = Vec::with_capacity(n);
        for (k, s) in st.iter().enumerate() {
            let (si, ci) = s.inc.sin_cos();
            let (sa, ca) = s.az.sin_cos();
            let (sat, cat) = site.true_azimuth(s.az).sin_cos();
            let (sam, cam) = site.magnetic_azimuth(s.az).sin_cos();
            let md = s.md * to_m;
            let tvd = s.tvd.unwrap_or(points[k].pos.z) * to_m;
            let dmd = if k > 0 {
                (s.md - st[k - 1].md) * to_m
            } else {
                0.0
            };
            terms.push(StationTerms {
                md,
                tvd,
                dmd,
                si,
                ci,
                sam,
                cam,
                sat,
                cat,
            });
            let t = Vector3::new(si * ca, si * sa, ci);
            let h = Vector3::new(ci * ca, ci * sa, -si);
            let l = Vector3::new(-sa, ca, 0.0);
            hla.push(Matrix3::from_rows(&[
                h.transpose(),
                l.transpose(),
                t.transpose(),
            ]));
            tang.push(t);
            hs.push(h);
            lat.push(l);
            sin_inc.push(si);
        }
        let z = Vector3::zeros();
        let mut a = vec![[z; 3]; n];
        let mut b = vec![[z; 3]; n];
        let mut xcl_h = vec![0.0; n];
        let mut xcl_l = vec![0.0; n];
        for k in 1..n {
            let d = terms[k].dmd;
            let tie = if k == 1 { 2.0 } else { 1.0 };
            a[k] = [
                (tang[k - 1] + tang[k]) * 0.5,
                hs[k] * (tie * d / 2.0),
                lat[k] * (tie * d / 2.0),
            ];
            if k + 1 < n {
                let d1 = terms[k + 1].dmd;
                b[k] = [
                    -(tang[k] + tang[k + 1]) * 0.5,
                    hs[k] * (d1 / 2.0),
                    lat[k] * (d1 / 2.0),
                ];
            }
            let dinc = (st[k].inc - st[k - 1].inc).abs();
            let daz = if st[k - 1].inc < VERTICAL_INC {
                0.0
            } else {
                // wrapped to [-pi, pi)
                (st[k].az - st[k - 1].az + PI).rem_euclid(TAU) - PI
            };
            xcl_h[k] = d * dinc.max(XCL_TAU * d);
            xcl_l[k] = d * (sin_inc[k] * daz).abs().max(XCL_TAU * d);
        }
        Self {
            points,
            terms,
            a,
            b,
            sin_inc,
            hla,
            xcl_h,
            xcl_l,
            field: FieldTerms {
                g: site.g,
                bh: site.b_nt * site.dip.cos(),
                tan_dip: site.dip.tan(),
            },
        }
    }

    /// Number of stations.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Never true (a trajectory has at least two stations).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }
}
