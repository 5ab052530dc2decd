//! The ISCWSA error model along a well: every source of a [`ToolModel`] propagated to
//! every station (SPE 67616 appendix A, as the Rev5 example workbook computes it).
//!
//! Per source and station k, with magnitude `m` and weights `w_k`:
//! `e_k = m (A_k + B_k) w_k` (the error of station k's measurement on the two legs it
//! touches) and, at the station of interest, `e*_k = m A_k w_k`.
//! Random: `C_k = sum_{j<k} e_j e_j^T + e*_k e*_k^T`; systematic and global:
//! `C_k = s_k s_k^T`, `s_k = sum_{j<k} e_j + e*_k`. O(stations) per source: running sums.

use crate::covariance::{PositionCovariances, SourceCovariance};
use crate::geometry::Geometry;
use crate::site::Site;
use crate::tool_model::{Propagation, ToolModel};
use crate::trajectory::Trajectory;
use crate::weighting::Weighting;
use nalgebra::{Matrix3, Vector3};

/// The model's position covariances along a trajectory at a site.
pub fn position_covariances(
    traj: &Trajectory,
    site: &Site,
    model: &ToolModel,
) -> PositionCovariances {
    propagate(&Geometry::new(traj, site), model)
}

/// The model's position covariances on a precomputed [`Geometry`].
pub fn propagate(geom: &Geometry, model: &ToolModel) -> PositionCovariances {
    let n = geom.len();
    let mut total = vec![Matrix3::zeros(); n];
    let mut sources = Vec::with_capacity(model.sources.len());
    for src in &model.sources {
        let m = src.magnitude_internal();
        let mut nev = Vec::with_capacity(n);
        nev.push(Matrix3::zeros());
        let random = src.propagation == Propagation::Random;
        if src.weighting.is_course_length() {
            let mut acc = Matrix3::zeros();
            let mut sum = Vector3::zeros();
            for k in 1..n {
                // e = e*: a course-length error belongs to the leg ending at the station
                let e: Vector3<f64> = if src.weighting == Weighting::Xclh {
                    geom.hla[k].row(0).transpose() * (m * geom.xcl_h[k])
                } else {
                    geom.hla[k].row(1).transpose() * (m * geom.xcl_l[k])
                };
                if random {
                    acc += e * e.transpose();
                    nev.push(acc);
                } else {
                    sum += e;
                    nev.push(sum * sum.transpose());
                }
            }
        } else {
            let mut sum = Vector3::zeros();
            let mut outer = Matrix3::zeros();
            for k in 1..n {
                let w = src.weighting.weights(&geom.terms[k], &geom.field);
                let [ad, ai, aa] = &geom.a[k];
                let [bd, bi, ba] = &geom.b[k];
                let star = (ad * w[0] + ai * w[1] + aa * w[2]) * m;
                let e = star + (bd * w[0] + bi * w[1] + ba * w[2]) * m;
                if random {
                    nev.push(outer + star * star.transpose());
                    outer += e * e.transpose();
                } else {
                    let s = sum + star;
                    nev.push(s * s.transpose());
                    sum += e;
                }
            }
        }
        for (t, c) in total.iter_mut().zip(&nev) {
            *t += c;
        }
        sources.push(SourceCovariance {
            code: src.code.clone(),
            propagation: src.propagation,
            nev,
        });
    }
    PositionCovariances {
        points: geom.points.clone(),
        hla_rotation: geom.hla.clone(),
        sources,
        total,
    }
}
