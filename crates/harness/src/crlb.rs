//! The Cramer-Rao bound beside every table: per cell and data set, the expected mean
//! |error| of an efficient calibration, averaged over the cell's simulated stands (the same
//! trial seeds as the methods, so the bound and the methods see the same stands).
//!
//! The bound is the vector-model bound of crates/bound with the dip known, in the paper's
//! `symmetric` parameterisation, with the stand's attitudes known (toolface recorded) and,
//! for both training sets, also with the toolface free (the stand records INC and AZ
//! only); the stand's reference-angle errors are ignored (they are zero in the paper
//! scenario).

use crate::error::{Error, Result};
use crate::plan::{Cell, Plan};
use bound::{Stand, Toolface};
use calib::Objective;
use model::{Attitude, EarthField, Parameterisation};
use rayon::prelude::*;
use simulator::Simulator;

/// The stands a cell's bound is averaged over at most. The bound is an expectation over
/// noise for a given stand; it varies from stand to stand by a few per cent (random
/// attitudes), so 200 stands put its Monte-Carlo error near 0.3 %, well below the trial
/// spread of any method, at a fraction of the cost of a 5,000-trial cell.
pub const MAX_STANDS: usize = 200;

/// Which training data a bound assumes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataSet {
    /// The tilt training set alone.
    Tilt,
    /// The azimuth training set alone.
    Azimuth,
    /// Both training sets.
    Both,
    /// Both training sets, the stand recording INC and AZ but not the toolface (one free
    /// toolface per position).
    BothToolfaceFree,
}

/// The bounds of a cell: one per [`DataSet`], in [`DataSet::ALL`]'s order.
pub type CellBounds = [SetBound; 4];

impl DataSet {
    /// All of them.
    pub const ALL: [DataSet; 4] = [
        Self::Tilt,
        Self::Azimuth,
        Self::Both,
        Self::BothToolfaceFree,
    ];

    /// The row label in tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::Tilt => "CRLB (tilt set)",
            Self::Azimuth => "CRLB (azimuth set)",
            Self::Both => "CRLB (both sets)",
            Self::BothToolfaceFree => "CRLB (both sets, toolface free)",
        }
    }

    /// Whether the stand's toolface is an unknown of this bound.
    pub fn toolface(self) -> Toolface {
        match self {
            Self::BothToolfaceFree => Toolface::Free,
            _ => Toolface::Known,
        }
    }

    /// The training data a method fits: tilt-only objectives the tilt set, azimuth-only and
    /// RBF (trained on the azimuth set) the azimuth set, joint, two-stage and the vector
    /// calibration both, the angle-and-invariant calibration both with the toolface free, and
    /// the reference-free calibration against that bound too (it assumes more than that
    /// method has: INC and AZ).
    pub fn of(spec: &calib::MethodSpec) -> DataSet {
        match spec {
            calib::MethodSpec::Vector(_) => return Self::Both,
            // the reference-free method sees even less (no INC and AZ): the toolface-free
            // bound is the nearest one computed, and an optimistic one for it
            calib::MethodSpec::Invariant(_) | calib::MethodSpec::Field(_) => {
                return Self::BothToolfaceFree;
            }
            _ => {}
        }
        match spec.objective() {
            Some(Objective::Tilt) => Self::Tilt,
            Some(Objective::Azimuth) | None => Self::Azimuth,
            Some(_) => Self::Both,
        }
    }
}

/// The bound of one data set in one cell, averaged over the trials: degrees, `None` where
/// the data determine no finite bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetBound {
    /// Which data.
    pub data: DataSet,
    /// Inclination, clean test set.
    pub inc_clean: Option<f64>,
    /// Inclination, noisy test set.
    pub inc_noisy: Option<f64>,
    /// Azimuth, clean test set.
    pub az_clean: Option<f64>,
    /// Azimuth, noisy test set.
    pub az_noisy: Option<f64>,
}

fn mean(v: &[Option<f64>]) -> Option<f64> {
    let mut s = 0.0;
    for x in v {
        s += (*x)?;
    }
    (!v.is_empty()).then(|| s / v.len() as f64)
}

/// The bounds of a cell, per data set, averaged over `trials` stands.
pub fn cell_bounds(plan: &Plan, cell: &Cell, trials: usize) -> Result<CellBounds> {
    let sc = &cell.scenario;
    let sim = Simulator::new(sc).map_err(|cause| Error::Simulator {
        context: format!("{}: {}", plan.source, cell.describe()),
        cause,
    })?;
    let field = EarthField::from_degrees(sc.b, sc.dip_deg);
    let att =
        |s: &simulator::Stand| -> Vec<Attitude> { s.positions.iter().map(|p| p.truth).collect() };
    let per_trial: Vec<[[Option<f64>; 4]; 4]> = (0..trials)
        .into_par_iter()
        .map(|t| {
            let tr = sim.trial(plan.trial_seed(t));
            let stand = |s| Stand::new(att(s), sc.noise.sigma_g, sc.noise.sigma_m, field);
            let (test_tilt, test_az) = (att(&tr.test_tilt), att(&tr.test_azimuth));
            DataSet::ALL.map(|d| {
                let s = match d {
                    DataSet::Tilt => stand(&tr.train_tilt),
                    DataSet::Azimuth => stand(&tr.train_azimuth),
                    DataSet::Both | DataSet::BothToolfaceFree => {
                        stand(&tr.train_tilt).concat(&stand(&tr.train_azimuth))
                    }
                };
                let Ok(f) = bound::fisher(
                    &s,
                    &tr.truth,
                    Parameterisation::Symmetric,
                    d.toolface(),
                    false,
                ) else {
                    return [None; 4];
                };
                let bi = f.angle_bound(&test_tilt).ok();
                let ba = f.angle_bound(&test_az).ok();
                [
                    bi.as_ref().and_then(|b| b.inc_clean_deg()),
                    bi.as_ref().and_then(|b| b.inc_noisy_deg()),
                    ba.as_ref().and_then(|b| b.az_clean_deg()),
                    ba.as_ref().and_then(|b| b.az_noisy_deg()),
                ]
            })
        })
        .collect();
    Ok(DataSet::ALL.map(|d| {
        let k = DataSet::ALL.iter().position(|x| *x == d).unwrap_or(0);
        let col = |i: usize| mean(&per_trial.iter().map(|t| t[k][i]).collect::<Vec<_>>());
        SetBound {
            data: d,
            inc_clean: col(0),
            inc_noisy: col(1),
            az_clean: col(2),
            az_noisy: col(3),
        }
    }))
}

/// The Cramer-Rao bound's position error at the TD of `well`, per cell: for the data sets
/// `Both` and `BothToolfaceFree` (the vector and the angle-and-invariant calibrations'),
/// the RMS over the cell's first `trials` stands of the expected high side, lateral and
/// along-hole error (the square root of the mean propagated variance), metres.
pub fn td_bounds(
    plan: &Plan,
    cell: &Cell,
    trials: usize,
    well: &crate::well::Well,
) -> Result<[(DataSet, Option<[f64; 3]>); 2]> {
    let sc = &cell.scenario;
    let sim = Simulator::new(sc).map_err(|cause| Error::Simulator {
        context: format!("{}: {}", plan.source, cell.describe()),
        cause,
    })?;
    let field = EarthField::from_degrees(sc.b, sc.dip_deg);
    let att =
        |s: &simulator::Stand| -> Vec<Attitude> { s.positions.iter().map(|p| p.truth).collect() };
    let sets = [DataSet::Both, DataSet::BothToolfaceFree];
    let per_trial: Vec<[Option<[f64; 3]>; 2]> = (0..trials)
        .into_par_iter()
        .map(|t| {
            let tr = sim.trial(plan.trial_seed(t));
            let stand = |s| Stand::new(att(s), sc.noise.sigma_g, sc.noise.sigma_m, field);
            let both = stand(&tr.train_tilt).concat(&stand(&tr.train_azimuth));
            sets.map(|d| {
                let f = bound::fisher(
                    &both,
                    &tr.truth,
                    Parameterisation::Symmetric,
                    d.toolface(),
                    false,
                )
                .ok()?;
                well.td_variance(
                    &tr.truth,
                    Parameterisation::Symmetric,
                    &f.covariance(),
                    sc.b,
                )
            })
        })
        .collect();
    Ok([0, 1].map(|k| {
        let v: Option<Vec<[f64; 3]>> = per_trial.iter().map(|t| t[k]).collect();
        let v = v.filter(|v| !v.is_empty());
        (
            sets[k],
            v.map(|v| {
                let n = v.len() as f64;
                [0, 1, 2].map(|a| (v.iter().map(|x| x[a]).sum::<f64>() / n).max(0.0).sqrt())
            }),
        )
    }))
}

impl SetBound {
    /// The bound for one of the summary test sets.
    pub fn of(&self, set: crate::record::TestSet) -> Option<f64> {
        use crate::record::TestSet::*;
        match set {
            IncNoisy => self.inc_noisy,
            IncClean => self.inc_clean,
            AzNoisy | AzUnwrappedNoisy => self.az_noisy,
            AzClean | AzUnwrappedClean => self.az_clean,
        }
    }
}
