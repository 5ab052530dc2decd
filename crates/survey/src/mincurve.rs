//! Minimum-curvature positions and interpolation.
//!
//! Between stations 1 and 2 with unit tangents `t = (sin I cos A, sin I sin A, cos I)`, the
//! dogleg is `beta = 2 asin(|t2 - t1| / 2)` (the stable form of
//! `acos(cos(I2 - I1) - sin I1 sin I2 (1 - cos(A2 - A1)))`), the ratio factor
//! `RF = (2 / beta) tan(beta / 2)` (for `beta < 0.02` rad its series
//! `1 + beta^2/12 + beta^4/120 + 17 beta^6/20160`), and the position change
//! `dr = dMD / 2 RF (t1 + t2)`.

use crate::error::{Error, Result};
use crate::trajectory::{Station, Trajectory};
use nalgebra::Vector3;

/// A position on the well: north, east, TVD (down), in the trajectory's depth unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Measured depth.
    pub md: f64,
    /// Inclination, radians.
    pub inc: f64,
    /// Azimuth, radians, [0, 2 pi).
    pub az: f64,
    /// North, east, TVD.
    pub pos: Vector3<f64>,
}

/// Unit tangent `(sin I cos A, sin I sin A, cos I)`.
pub fn tangent(inc: f64, az: f64) -> Vector3<f64> {
    let (si, ci) = inc.sin_cos();
    let (sa, ca) = az.sin_cos();
    Vector3::new(si * ca, si * sa, ci)
}

/// Dogleg angle between two tangents, radians.
pub fn dogleg(t1: &Vector3<f64>, t2: &Vector3<f64>) -> f64 {
    2.0 * ((t2 - t1).norm() / 2.0).clamp(0.0, 1.0).asin()
}

/// Ratio factor `(2 / beta) tan(beta / 2)`, with the small-angle series below 0.02 rad.
pub fn ratio_factor(beta: f64) -> f64 {
    if beta < 0.02 {
        let b2 = beta * beta;
        1.0 + b2 / 12.0 + b2 * b2 / 120.0 + 17.0 * b2 * b2 * b2 / 20160.0
    } else {
        2.0 / beta * (beta / 2.0).tan()
    }
}

/// Position change of a leg of length `dmd` between tangents `t1` and `t2`.
pub fn leg(dmd: f64, t1: &Vector3<f64>, t2: &Vector3<f64>) -> Vector3<f64> {
    (t1 + t2) * (dmd / 2.0 * ratio_factor(dogleg(t1, t2)))
}

/// Minimum-curvature positions of every station, starting at `origin` (usually zero).
pub fn positions_from(stations: &[Station], origin: Vector3<f64>) -> Vec<Point> {
    let mut out = Vec::with_capacity(stations.len());
    let mut pos = origin;
    let mut prev: Option<(f64, Vector3<f64>)> = None;
    for s in stations {
        let t = tangent(s.inc, s.az);
        if let Some((md, tp)) = prev {
            pos += leg(s.md - md, &tp, &t);
        }
        out.push(Point {
            md: s.md,
            inc: s.inc,
            az: s.az,
            pos,
        });
        prev = Some((s.md, t));
    }
    out
}

impl Trajectory {
    /// Minimum-curvature positions of every station. The first station is at north =
    /// east = 0 and at its TVD from the file, or, without one, at TVD = its MD (a vertical
    /// hole above the tie-on), so TVD is measured from the depth reference as MD is.
    pub fn positions(&self) -> Vec<Point> {
        let first = &self.stations()[0];
        positions_from(
            self.stations(),
            Vector3::new(0.0, 0.0, first.tvd.unwrap_or(first.md)),
        )
    }

    /// The point at any MD between the first and last station: on the circular arc of
    /// its leg (direction by spherical interpolation of the tangents, position by
    /// minimum curvature from the leg's first station).
    pub fn interpolate(&self, md: f64) -> Result<Point> {
        let st = self.stations();
        let (first, last) = (st[0].md, st[st.len() - 1].md);
        if !(md.is_finite() && md >= first && md <= last) {
            return Err(Error::MdOutOfRange { md, first, last });
        }
        let pts = self.positions();
        let k = st.partition_point(|s| s.md <= md).clamp(1, st.len() - 1);
        let (a, b) = (&pts[k - 1], &pts[k]);
        let (t1, t2) = (tangent(a.inc, a.az), tangent(b.inc, b.az));
        let beta = dogleg(&t1, &t2);
        let f = (md - a.md) / (b.md - a.md);
        let t = if beta < 1e-12 {
            (t1 * (1.0 - f) + t2 * f).normalize()
        } else {
            (t1 * ((1.0 - f) * beta).sin() + t2 * (f * beta).sin()) / beta.sin()
        };
        let inc = t.z.clamp(-1.0, 1.0).acos();
        let az = if t.x.hypot(t.y) > 1e-15 {
            model::wrap_2pi(t.y.atan2(t.x))
        } else {
            a.az
        };
        Ok(Point {
            md,
            inc,
            az,
            pos: a.pos + leg(md - a.md, &t1, &t),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::site::DepthUnit;

    #[test]
    fn series_joins_the_closed_form() {
        for b in [1e-8, 1e-4, 0.0199999, 0.02] {
            let closed = 2.0 / b * (b / 2.0_f64).tan();
            assert!((ratio_factor(b) - closed).abs() < 1e-14, "{b}");
        }
        assert_eq!(ratio_factor(0.0), 1.0);
    }

    #[test]
    fn circular_arc_in_a_vertical_plane() {
        // Build from vertical at 3 deg / 30 m toward azimuth 40 deg: radius R, at
        // inclination I the horizontal departure is R (1 - cos I) and the TVD R sin I.
        let rate = 3f64.to_radians() / 30.0;
        let r = 1.0 / rate;
        let az = 40.0;
        let st: Vec<Station> = (0..=30)
            .map(|i| {
                let md = 30.0 * i as f64;
                Station::from_degrees(md, (md * rate).to_degrees(), az)
            })
            .collect();
        let tr = Trajectory::new(st, DepthUnit::Metre).unwrap();
        for p in tr.positions() {
            let h = r * (1.0 - p.inc.cos());
            let (sa, ca) = f64::to_radians(az).sin_cos();
            let want = Vector3::new(h * ca, h * sa, r * p.inc.sin());
            assert!(
                (p.pos - want).norm() < 1e-9 * r,
                "{} {:?}",
                p.md,
                p.pos - want
            );
        }
        // interpolation stays on the arc
        for md in [15.0, 100.0, 451.3, 899.0] {
            let p = tr.interpolate(md).unwrap();
            assert!((p.inc - md * rate).abs() < 1e-12);
            let h = r * (1.0 - p.inc.cos());
            let (sa, ca) = f64::to_radians(az).sin_cos();
            let want = Vector3::new(h * ca, h * sa, r * p.inc.sin());
            assert!((p.pos - want).norm() < 1e-9 * r);
        }
    }

    #[test]
    fn straight_hold() {
        let st = vec![
            Station::from_degrees(100.0, 35.0, 200.0),
            Station::from_degrees(250.0, 35.0, 200.0),
            Station::from_degrees(1000.0, 35.0, 200.0),
        ];
        let tr = Trajectory::new(st, DepthUnit::Foot).unwrap();
        let t = tangent(35f64.to_radians(), 200f64.to_radians());
        // no TVD given: the tie-on at TVD = MD (vertical above it)
        let o = Vector3::new(0.0, 0.0, 100.0);
        for p in tr.positions() {
            assert!((p.pos - o - t * (p.md - 100.0)).norm() < 1e-12);
        }
        let p = tr.interpolate(640.0).unwrap();
        assert!((p.pos - o - t * 540.0).norm() < 1e-12);
        assert!(tr.interpolate(99.0).is_err() && tr.interpolate(f64::NAN).is_err());
    }
}
