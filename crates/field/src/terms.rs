//! Non-linear terms of a sensor: a function of each of its own (raw) axes, applied before
//! the linear correction.
//!
//! A reading `v` is corrected as `D^-1 A h(v - O(T))` with `h_j(u) = u_j + s sum_k c_kj
//! phi_k(u_j / s)` per raw axis `j` (`s` the sensor's scale, so that `u_j / s` runs over
//! about [-1, 1]): the distortion of a real sensor is a function of what one of its axes
//! sees (a magnetometer axis's gain changing near its zero crossing), so it is modelled in
//! the sensor's own frame, before the calibration mixes its axes.
//!
//! Bases `phi_k`:
//! - [`Basis::Odd`]: `x^3, x^5` (an odd polynomial, order 1 or 2);
//! - [`Basis::Gaussian`]: `exp(-((x - c_k) / eps)^2)` with `n` centres `c_k` evenly over
//!   [-1, 1] and `eps = 1.5 / n` (one centre: 0 and 0.5), as mag_cal's radial-basis terms;
//! - [`Basis::Quadratic`]: `x^2`, an even term (the non-linear accelerometer term of Beat
//!   Heeb's DistoX calibration).

use model::SensorTemperature;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A family of per-axis basis functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Basis {
    /// `x^3` (order 1), `x^3, x^5` (order 2).
    Odd {
        /// Number of odd terms, 1 or 2.
        order: usize,
    },
    /// Gaussian radial-basis functions with `centres` centres evenly over [-1, 1].
    Gaussian {
        /// Number of centres (1 to 9).
        centres: usize,
    },
    /// `x^2`.
    Quadratic,
}

impl Basis {
    /// Number of functions (coefficients per axis).
    pub fn len(&self) -> usize {
        match *self {
            Basis::Odd { order } => order,
            Basis::Gaussian { centres } => centres,
            Basis::Quadratic => 1,
        }
    }

    /// Whether the basis is empty (never for a valid basis).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Function `k` and its derivative at `x`.
    #[inline]
    pub fn eval(&self, k: usize, x: f64) -> (f64, f64) {
        match *self {
            Basis::Odd { .. } => {
                let p = 2 * k as i32 + 3;
                (x.powi(p), f64::from(p) * x.powi(p - 1))
            }
            Basis::Gaussian { centres } => {
                let (c, eps) = gaussian_centre(k, centres);
                let d = (x - c) / eps;
                let e = (-d * d).exp();
                (e, -2.0 * d / eps * e)
            }
            Basis::Quadratic => (x * x, 2.0 * x),
        }
    }

    /// A short name: `odd3`, `odd3+5`, `gauss3`, `quad`.
    pub fn name(&self) -> String {
        match *self {
            Basis::Odd { order: 1 } => "odd3".into(),
            Basis::Odd { order } => format!("odd3..{}", 2 * order + 1),
            Basis::Gaussian { centres } => format!("gauss{centres}"),
            Basis::Quadratic => "quad".into(),
        }
    }

    /// Whether the basis is one this crate fits (odd order 1-2, 1-9 centres).
    pub fn valid(&self) -> bool {
        match *self {
            Basis::Odd { order } => (1..=2).contains(&order),
            Basis::Gaussian { centres } => (1..=9).contains(&centres),
            Basis::Quadratic => true,
        }
    }
}

/// Centre and width of Gaussian `k` of `n`.
fn gaussian_centre(k: usize, n: usize) -> (f64, f64) {
    if n <= 1 {
        (0.0, 0.5)
    } else {
        (-1.0 + 2.0 * k as f64 / (n - 1) as f64, 1.5 / n as f64)
    }
}

/// The non-linear terms of one sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorTerms {
    /// The basis.
    pub basis: Basis,
    /// The raw axes that carry terms (the two across the pointing axis: see the README).
    pub axes: [bool; 3],
    /// The sensor's scale `s`, raw units: the basis is evaluated at `u_j / s`.
    pub scale: f64,
    /// Coefficients `c_kj` per basis function `k` and raw axis `j` (zero on an axis
    /// without terms), in units of the scale.
    pub coefficients: Vec<[f64; 3]>,
}

impl SensorTerms {
    /// `h(u)` for a raw, offset-free reading `u` (raw units).
    pub fn apply(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let s = self.scale;
        let mut h = *u;
        if !(s.is_finite() && s > 0.0) {
            return h;
        }
        for j in (0..3).filter(|&j| self.axes[j]) {
            let x = u[j] / s;
            for (k, c) in self.coefficients.iter().enumerate() {
                h[j] += s * c[j] * self.basis.eval(k, x).0;
            }
        }
        h
    }

    /// The largest change the terms make over `|x| <= 1` on any axis, as a fraction of the
    /// scale (on a grid of 201 points).
    pub fn max_effect(&self) -> f64 {
        let mut m = 0.0_f64;
        for j in (0..3).filter(|&j| self.axes[j]) {
            for i in 0..=200 {
                let x = -1.0 + 0.01 * f64::from(i);
                let v: f64 = self
                    .coefficients
                    .iter()
                    .enumerate()
                    .map(|(k, c)| c[j] * self.basis.eval(k, x).0)
                    .sum();
                m = m.max(v.abs());
            }
        }
        m
    }
}

/// The calibrated vector of one raw reading `v`: `D^-1 A h(v - O - O1 dT - O2 dT^2)`,
/// `D = I + S1 dT + S2 dT^2` (`a = K^-1`, raw units; `terms` optional; `dT` zero without
/// temperature terms). The one implementation of a field sensor's correction.
pub fn correct_sensor(
    a: &Matrix3<f64>,
    o: &Vector3<f64>,
    terms: Option<&SensorTerms>,
    t: &SensorTemperature,
    v: &Vector3<f64>,
    dt: f64,
) -> Vector3<f64> {
    let u = v - o - t.offset_change(dt);
    let h = terms.map_or(u, |tr| tr.apply(&u));
    (a * h).component_div(&t.scale_factors(dt))
}

/// Which non-linear terms a calibration fits, per sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TermsSpec {
    /// Accelerometer basis (`None`: linear).
    pub acc: Option<Basis>,
    /// Magnetometer basis.
    pub mag: Option<Basis>,
    /// The raw axes with terms.
    pub axes: [bool; 3],
}

impl TermsSpec {
    /// No terms.
    pub const NONE: TermsSpec = TermsSpec {
        acc: None,
        mag: None,
        axes: [false; 3],
    };
    /// Active axes.
    pub fn n_axes(&self) -> usize {
        self.axes.iter().filter(|a| **a).count()
    }
    /// Coefficients of the accelerometer.
    pub fn n_acc(&self) -> usize {
        self.acc.map_or(0, |b| b.len()) * self.n_axes()
    }
    /// Coefficients of the magnetometer.
    pub fn n_mag(&self) -> usize {
        self.mag.map_or(0, |b| b.len()) * self.n_axes()
    }
    /// All coefficients.
    pub fn n(&self) -> usize {
        self.n_acc() + self.n_mag()
    }
    /// Position of axis `j` among the active axes.
    pub fn axis_slot(&self, j: usize) -> Option<usize> {
        self.axes[j].then(|| self.axes[..j].iter().filter(|a| **a).count())
    }
}

/// One candidate model of the honest selection: linear, or one family of terms with a
/// prior size `tau` of each coefficient (the ridge shrinkage).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Candidate {
    /// The terms (none for the linear model).
    pub spec: TermsSpec,
    /// Prior standard deviation of each coefficient, as a fraction of the field: the
    /// penalty row of a coefficient `c` is `(sigma / tau) c`, `sigma` the per-component
    /// noise of a unit field estimated from the fold's linear fit (a Gaussian prior
    /// `c ~ N(0, tau^2)`: the fit is its maximum a posteriori). `0` for the linear model.
    pub tau: f64,
}

impl Candidate {
    /// The linear model.
    pub const LINEAR: Candidate = Candidate {
        spec: TermsSpec::NONE,
        tau: 0.0,
    };
    /// Whether this is the linear model.
    pub fn is_linear(&self) -> bool {
        self.spec.n() == 0
    }
    /// Number of non-linear coefficients.
    pub fn n_coefficients(&self) -> usize {
        self.spec.n()
    }
    /// The family (`None` for the linear model).
    pub fn family(&self) -> Option<Family> {
        match (self.spec.acc, self.spec.mag) {
            (None, None) => None,
            (_, Some(Basis::Gaussian { .. })) => Some(Family::Gaussian),
            (Some(Basis::Quadratic), _) => Some(Family::Quadratic),
            _ => Some(Family::Odd),
        }
    }
}

impl fmt::Display for Candidate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_linear() {
            return write!(f, "linear");
        }
        let mut parts = Vec::new();
        if let Some(b) = self.spec.acc {
            parts.push(format!("acc {}", b.name()));
        }
        if let Some(b) = self.spec.mag {
            parts.push(format!("mag {}", b.name()));
        }
        write!(f, "{} (tau {}%)", parts.join(" + "), self.tau * 100.0)
    }
}

/// A family of candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Odd polynomials on both sensors (orders 1 and 2).
    Odd,
    /// Gaussian radial-basis terms on the magnetometer (3 and 5 centres).
    Gaussian,
    /// A quadratic term on the accelerometer.
    Quadratic,
}

impl Family {
    /// All families.
    pub const ALL: [Family; 3] = [Family::Odd, Family::Gaussian, Family::Quadratic];

    /// Its name: `odd`, `gaussian`, `quadratic`.
    pub fn name(&self) -> &'static str {
        match self {
            Family::Odd => "odd",
            Family::Gaussian => "gaussian",
            Family::Quadratic => "quadratic",
        }
    }
}

impl std::str::FromStr for Family {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "odd" => Ok(Family::Odd),
            "gaussian" | "rbf" => Ok(Family::Gaussian),
            "quadratic" => Ok(Family::Quadratic),
            _ => Err(format!(
                "unknown non-linear family `{s}`: use odd, gaussian or quadratic"
            )),
        }
    }
}

/// The prior sizes tried for every family, fractions of the field: 0.5 % and 2 % (a real
/// magnetometer axis deviates from linear by up to a few per cent).
pub const TAUS: [f64; 2] = [0.005, 0.02];

/// The raw axes across the pointing axis `axis` (the two that the rolls of a group sweep).
pub fn across_axes(axis: model::BodyAxis) -> [bool; 3] {
    let mut a = [true; 3];
    a[axis.unit().iamax()] = false;
    a
}

/// The candidates of `families` (odd orders up to `max_order`), linear first, then by
/// number of coefficients and, at equal count, the stronger shrinkage first: the order of
/// simplicity the selection's tie rule uses.
pub fn candidates(families: &[Family], max_order: usize, axis: model::BodyAxis) -> Vec<Candidate> {
    let axes = across_axes(axis);
    let mut specs = Vec::new();
    for f in families {
        match f {
            Family::Odd => {
                for order in 1..=max_order.min(2) {
                    let b = Some(Basis::Odd { order });
                    specs.push(TermsSpec {
                        acc: b,
                        mag: b,
                        axes,
                    });
                }
            }
            Family::Gaussian => {
                for centres in [3, 5] {
                    specs.push(TermsSpec {
                        acc: None,
                        mag: Some(Basis::Gaussian { centres }),
                        axes,
                    });
                }
            }
            Family::Quadratic => specs.push(TermsSpec {
                acc: Some(Basis::Quadratic),
                mag: None,
                axes,
            }),
        }
    }
    let mut out = vec![Candidate::LINEAR];
    for spec in specs {
        for tau in TAUS {
            out.push(Candidate { spec, tau });
        }
    }
    out.sort_by(|a, b| {
        a.n_coefficients()
            .cmp(&b.n_coefficients())
            .then(a.tau.total_cmp(&b.tau))
    });
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_derivatives_match_differences() {
        for b in [
            Basis::Odd { order: 2 },
            Basis::Gaussian { centres: 5 },
            Basis::Gaussian { centres: 1 },
            Basis::Quadratic,
        ] {
            for k in 0..b.len() {
                for x in [-0.9, -0.3, 0.0, 0.2, 0.7] {
                    let h = 1e-6;
                    let fd = (b.eval(k, x + h).0 - b.eval(k, x - h).0) / (2.0 * h);
                    assert!((fd - b.eval(k, x).1).abs() < 1e-7, "{b:?} {k} {x}");
                }
            }
        }
    }

    #[test]
    fn candidates_start_linear_and_grow() {
        let c = candidates(&Family::ALL, 2, model::BodyAxis::Y);
        assert!(c[0].is_linear());
        assert_eq!(c.len(), 1 + 5 * TAUS.len());
        assert!(
            c.windows(2)
                .all(|w| w[0].n_coefficients() <= w[1].n_coefficients())
        );
        // y is the pointing axis: terms on x and z only.
        assert_eq!(c[1].spec.axes, [true, false, true]);
    }
}
