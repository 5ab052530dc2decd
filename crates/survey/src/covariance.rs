//! Position covariances along a well: per source and total, in NEV and HLA axes, their
//! semi-axes and error ellipses.

use crate::error::{Error, Result};
use crate::mincurve::Point;
use crate::tool_model::Propagation;
use nalgebra::{Matrix2, Matrix3, SymmetricEigen};

/// One source's NEV covariance (m^2) at every station.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceCovariance {
    /// The source's code.
    pub code: String,
    /// Its propagation.
    pub propagation: Propagation,
    /// NEV covariance at every station, m^2.
    pub nev: Vec<Matrix3<f64>>,
}

/// Position covariances along a well.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionCovariances {
    /// The stations' minimum-curvature points (MD and positions in the trajectory's depth unit).
    pub points: Vec<Point>,
    /// NEV to HLA rotation per station (rows: high side, lateral, along hole).
    pub hla_rotation: Vec<Matrix3<f64>>,
    /// Per source.
    pub sources: Vec<SourceCovariance>,
    /// The sum over sources, NEV, m^2.
    pub total: Vec<Matrix3<f64>>,
}

/// An error ellipse: semi-axes at a confidence level and the major axis' direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Semi-major axis, m.
    pub major: f64,
    /// Semi-minor axis, m.
    pub minor: f64,
    /// Direction of the major axis: for the horizontal (NE) ellipse, clockwise from north;
    /// for the HL ellipse, from high side toward lateral. Radians, [0, pi).
    pub orientation: f64,
    /// The factor applied to the 1-sigma axes: `sqrt(-2 ln(1 - confidence))`.
    pub scale: f64,
}

/// `sqrt(chi2_2 quantile)`: the radius factor of a 2-D Gaussian's confidence ellipse.
pub fn ellipse_scale(confidence: f64) -> Result<f64> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(Error::Confidence(confidence));
    }
    Ok((-2.0 * (1.0 - confidence).ln()).sqrt())
}

/// The ellipse of a 2x2 covariance at a given scale factor.
pub fn ellipse2(c: &Matrix2<f64>, scale: f64) -> Ellipse {
    let (a, b, d) = (c[(0, 0)], 0.5 * (c[(0, 1)] + c[(1, 0)]), c[(1, 1)]);
    let mean = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (mean + r, (mean - r).max(0.0));
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    Ellipse {
        major: l1.sqrt() * scale,
        minor: l2.sqrt() * scale,
        orientation: theta.rem_euclid(std::f64::consts::PI),
        scale,
    }
}

/// Upper triangle in the order `xx, yy, zz, xy, xz, yz` (NEV: nn, ee, vv, ne, nv, ev).
pub fn six(c: &Matrix3<f64>) -> [f64; 6] {
    [
        c[(0, 0)],
        c[(1, 1)],
        c[(2, 2)],
        c[(0, 1)],
        c[(0, 2)],
        c[(1, 2)],
    ]
}

impl PositionCovariances {
    /// Number of stations.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Never true.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The total covariance at station k in HLA axes (high side, lateral, along hole), m^2.
    pub fn hla(&self, k: usize) -> Matrix3<f64> {
        let r = &self.hla_rotation[k];
        r * self.total[k] * r.transpose()
    }

    /// 1-sigma semi-axes along high side, lateral and along hole: `sqrt(hh, ll, aa)`, m.
    pub fn hla_sigmas(&self, k: usize) -> [f64; 3] {
        let h = self.hla(k);
        [h[(0, 0)].sqrt(), h[(1, 1)].sqrt(), h[(2, 2)].sqrt()]
    }

    /// The principal 1-sigma semi-axes of the 3-D ellipsoid at station k, largest first, m.
    pub fn principal_sigmas(&self, k: usize) -> [f64; 3] {
        let e = SymmetricEigen::new(self.total[k]).eigenvalues;
        let mut v = [
            e[0].max(0.0).sqrt(),
            e[1].max(0.0).sqrt(),
            e[2].max(0.0).sqrt(),
        ];
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    /// The horizontal (north-east) ellipse at station k and a confidence in (0, 1).
    pub fn horizontal_ellipse(&self, k: usize, confidence: f64) -> Result<Ellipse> {
        let c = self.total[k].fixed_view::<2, 2>(0, 0).into_owned();
        Ok(ellipse2(&c, ellipse_scale(confidence)?))
    }

    /// The ellipse in the plane across the hole (high side, lateral) at station k.
    pub fn hl_ellipse(&self, k: usize, confidence: f64) -> Result<Ellipse> {
        let c = self.hla(k).fixed_view::<2, 2>(0, 0).into_owned();
        Ok(ellipse2(&c, ellipse_scale(confidence)?))
    }

    /// The sources ranked by their share of the total's trace at station k, largest first:
    /// `(code, trace share in [0, 1])`.
    pub fn contributors(&self, k: usize) -> Vec<(String, f64)> {
        let tot = self.total[k].trace();
        let mut v: Vec<(String, f64)> = self
            .sources
            .iter()
            .map(|s| {
                let t = s.nev[k].trace();
                (s.code.clone(), if tot > 0.0 { t / tot } else { 0.0 })
            })
            .collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_of_a_rotated_covariance() {
        let th = 0.3f64;
        let r = Matrix2::new(th.cos(), -th.sin(), th.sin(), th.cos());
        let c = r * Matrix2::new(9.0, 0.0, 0.0, 4.0) * r.transpose();
        let e = ellipse2(&c, 1.0);
        assert!((e.major - 3.0).abs() < 1e-12 && (e.minor - 2.0).abs() < 1e-12);
        assert!((e.orientation - th).abs() < 1e-12);
        assert!((ellipse_scale(0.3934693402873666).unwrap() - 1.0).abs() < 1e-12);
        assert!(ellipse_scale(1.0).is_err());
    }
}
