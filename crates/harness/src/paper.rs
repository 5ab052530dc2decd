//! The paper's published table (docs/MODEL.md section 4), as reference values only: printed beside
//! our figures, labelled "paper", never used as results.

use calib::spec::{LossName, RbfDesign};
use calib::{MethodKind, MethodSpec, Objective};
use model::Parameterisation;

/// A published row: mean, std, min, max of |tilt error| and |azimuth error|, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    /// The paper's figure number for this method's per-sample errors.
    pub figure: u32,
    /// Tilt (inclination) mean, std, min, max.
    pub tilt: [f64; 4],
    /// Azimuth mean, std, min, max (absent for the P_g rows).
    pub azimuth: Option<[f64; 4]>,
}

/// Xue & Zhang's table (docs/MODEL.md section 4).
const RBF: PaperRow = PaperRow {
    figure: 5,
    tilt: [2.09152, 2.59812, 0.04285, 10.29631],
    azimuth: Some([56.33606, 90.09415, 1.02702, 294.996762]),
};
const METHOD_I_PG: PaperRow = PaperRow {
    figure: 8,
    tilt: [0.03927, 0.04025, 0.00090, 0.11921],
    azimuth: None,
};
const METHOD_I_PM: PaperRow = PaperRow {
    figure: 9,
    tilt: [6.11278, 4.13938, 0.53819, 11.51701],
    azimuth: Some([0.02861, 0.01925, 0.00303, 0.06476]),
};
const METHOD_II_PG: PaperRow = PaperRow {
    figure: 10,
    tilt: [0.04940, 0.03260, 0.00116, 0.08969],
    azimuth: None,
};
const METHOD_II_PM: PaperRow = PaperRow {
    figure: 11,
    tilt: [0.20359, 0.09658, 0.05101, 0.41679],
    azimuth: Some([0.06388, 0.02807, 0.00416, 0.10039]),
};

/// The paper's row for a method, when the method is one of the paper's five: newrbe with
/// its default spread (no cross-validation), or Method I / II on eq (22)-(26) with the
/// paper's symmetric parameterisation and plain least squares.
pub fn reference(spec: &MethodSpec) -> Option<PaperRow> {
    match spec {
        MethodSpec::Rbf(r) => {
            (r.rbf_design == RbfDesign::Exact && !r.cv && r.spread.is_none_or(|s| s == 1.0))
                .then_some(RBF)
        }
        MethodSpec::Trr(t) => {
            if t.param != Parameterisation::Symmetric
                || t.loss != LossName::Linear
                || t.row_weights != calib::spec::RowWeights::Unit
            {
                return None;
            }
            match t.objective {
                Objective::Tilt => Some(METHOD_I_PG),
                Objective::Azimuth => Some(METHOD_I_PM),
                _ => None,
            }
        }
        MethodSpec::Vector(_) | MethodSpec::Invariant(_) | MethodSpec::Field(_) => None,
        MethodSpec::Sqp(q) => {
            if q.param != Parameterisation::Symmetric {
                return None;
            }
            match q.objective {
                Objective::Tilt => Some(METHOD_II_PG),
                Objective::Azimuth => Some(METHOD_II_PM),
                _ => None,
            }
        }
    }
}

/// The objective column of the tables: the paper's parameter set and equation.
pub fn objective_label(spec: &MethodSpec) -> String {
    match (spec.kind(), spec.objective()) {
        (MethodKind::Rbf, _) | (_, None) => "-".into(),
        (MethodKind::Trr, Some(Objective::Tilt)) => "P_g (22)".into(),
        (MethodKind::Trr, Some(Objective::Azimuth)) => "P_m (25)".into(),
        (MethodKind::Sqp, Some(Objective::Tilt)) => "P_g (23)".into(),
        (MethodKind::Sqp, Some(Objective::Azimuth)) => "P_m (26)".into(),
        (_, Some(o)) => format!("P_m, {o}"),
    }
}
