//! The expected cost of a trial's rows, for the shard split: relative weights from the
//! measured thread seconds of this harness's sweeps (absolute values only make `--plan`'s
//! table-based estimate plausible).

use crate::shots_plan::{ShotsPlan, stand_specs};
use calib::MethodSpec;
use calib::spec::{LossName, RbfDesign};
use field::{NonLinear, Stage};
use simulator::ShotsPattern;

/// Fitting cost of one trial of a method at 100 training positions per set, microseconds
/// of one core: the default table, from the measured thread seconds of this harness's
/// sweeps (Method I on `tilt` about 0.2 ms; `joint` fits both sensors on both sets,
/// 5x; `two-stage` two smaller solves, 2.3x; Method II a minimax SQP after its Method I
/// start; RBF one dense solve). Relative weights are what the split needs; absolute values
/// only make `--plan`'s table-based estimate plausible.
pub fn default_fit_cost(spec: &MethodSpec) -> f64 {
    use calib::Objective::*;
    let trr = |o: calib::Objective| match o {
        Tilt => 200.0,
        Azimuth => 300.0,
        Joint => 1000.0,
        TwoStage => 450.0,
    };
    let param = |p: model::Parameterisation| match p {
        model::Parameterisation::Symmetric => 1.0,
        model::Parameterisation::Full | model::Parameterisation::Axes => 1.4,
    };
    match spec {
        // a closed-form fit: about a tenth of a Method I tilt solve
        MethodSpec::Vector(_) => 0.1,
        MethodSpec::Trr(s) => {
            let loss = if s.loss == LossName::Linear { 1.0 } else { 1.5 };
            // noise weights: two passes
            let passes = if s.row_weights == calib::spec::RowWeights::Unit {
                1.0
            } else {
                2.0
            };
            trr(s.objective) * param(s.param) * loss * passes
        }
        // two passes of a joint-sized problem with five rows per position
        MethodSpec::Invariant(s) => 2.0 * trr(Joint) * param(s.param),
        // two ellipsoid fits, then a joint-sized problem over 24 + parameters
        MethodSpec::Field(s) => match s.stage {
            calib::FieldStage::Joint => 2.0 * trr(Joint),
            _ => 0.2,
        },
        MethodSpec::Sqp(s) => {
            let start = if s.start_spec().is_some() {
                trr(s.objective)
            } else {
                0.0
            };
            (start + 1.5 * trr(s.objective)) * param(s.param)
        }
        MethodSpec::Rbf(s) => {
            let base = match s.rbf_design {
                RbfDesign::Exact | RbfDesign::Ridge => 600.0,
                RbfDesign::Ols => 900.0,
            };
            // cross-validation: leave-one-out over every candidate spread (x lambda)
            let cv = if s.cv {
                let lambdas = if s.rbf_design == RbfDesign::Ols {
                    1
                } else {
                    calib::rbf_comp::CV_LAMBDAS.len()
                };
                (calib::rbf_comp::CV_SPREADS.len() * lambdas) as f64
            } else {
                1.0
            };
            base * cv
        }
    }
}

/// Expected cost of each row of one trial, microseconds of one core, for the shard split
/// (relative weights are what it needs): a method's leave-one-out is one refit per
/// grouped shot (a joint refit of 24 shots about 0.3 ms; the ellipsoid and alignment
/// stages a tenth of it; `auto` non-linear terms try three orders), the floor nothing,
/// a stand reference its stand fit (`n`: training positions / 100) on its named-axis row.
pub(crate) fn default_row_costs(sp: &ShotsPlan, pattern: &ShotsPattern, n: f64) -> Vec<f64> {
    let shots = pattern.len() as f64 / 24.0;
    let folds = (pattern.groups * pattern.per_group + 1) as f64;
    let mut v: Vec<f64> = sp
        .methods
        .iter()
        .map(|m| {
            let refit = match m.stage {
                Stage::Joint => 300.0,
                _ => 30.0,
            };
            let tries = match m.nonlinear {
                NonLinear::Auto { .. } => 3.0,
                _ => 1.0,
            };
            refit * shots * folds * tries
        })
        .collect();
    v.push(1.0);
    if sp.stand {
        for (_, spec) in stand_specs() {
            v.push(default_fit_cost(&spec) * 1.4 * n);
            v.push(1.0);
        }
    }
    v
}
