//! The version-1 document (`incal-params/1`), read only, the way earlier versions wrote it:
//! each K a flat array of 9 numbers in nalgebra's column-major order
//! (`[Kxx, Kyx, Kzx, Kxy, ...]`), offsets `o`, costs and the `axes` angles in the solvers'
//! radians, `parameters` as `[name, value]` pairs. Unknown keys are errors here too.

use super::v2::{EquioscillationV2, StatsV2, TerminationV2};
use model::Parameterisation;
use serde::Deserialize;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DocumentV1 {
    /// `incal-params/1`.
    pub format: String,
    pub calibration: CalibrationV1,
    pub report: ReportV1,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum KindV1 {
    Sensor,
    Rbf,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationV1 {
    pub kind: KindV1,
    #[serde(default)]
    pub parameterisation: Option<Parameterisation>,
    #[serde(default)]
    pub acc: Option<SensorV1>,
    #[serde(default)]
    pub mag: Option<SensorV1>,
    #[serde(default)]
    pub input: Option<super::v2::RbfInputV2>,
    #[serde(default)]
    pub network: Option<NetworkV1>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorV1 {
    /// Column-major.
    pub k: [f64; 9],
    pub o: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkV1 {
    pub n_inputs: usize,
    pub n_outputs: usize,
    pub centres: Vec<f64>,
    pub b: Vec<f64>,
    pub weights: Vec<f64>,
    pub bias: Vec<f64>,
    pub standardisation: Option<super::v2::StandardisationV2>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportV1 {
    pub method: String,
    pub objective: String,
    pub parameterisation: String,
    pub start: String,
    pub stages: Vec<StageV1>,
    pub parameters: Vec<(String, f64)>,
    pub identifiability: Option<IdentifiabilityV1>,
    pub train_inclination: Option<StatsV2>,
    pub train_azimuth: Option<StatsV2>,
    pub equioscillation: Option<EquioscillationV2>,
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageV1 {
    pub stage: String,
    pub solver: String,
    pub iterations: usize,
    pub nfev: usize,
    pub njev: usize,
    pub initial_cost: f64,
    pub final_cost: f64,
    pub optimality: f64,
    pub status: String,
    /// Not in the files of the first release; read when present.
    #[serde(default)]
    pub termination: Option<TerminationV2>,
    pub success: bool,
    pub time_s: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiabilityV1 {
    pub singular_values: Vec<f64>,
    pub rank: usize,
    pub n_params: usize,
    pub condition: Option<f64>,
    pub directions: Vec<DirectionV1>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionV1 {
    pub relative_singular_value: f64,
    pub unidentified: bool,
    pub components: Vec<(String, f64)>,
    pub inclination_rms_deg_per_unit: f64,
    pub azimuth_rms_deg_per_unit: Option<f64>,
    pub summary: String,
}

/// The termination reason of a version-1 stage, told from its status text (the words
/// `trr`, `sqp` and the RBF fit wrote).
pub fn termination_from_status(solver: &str, status: &str) -> Option<TerminationV2> {
    use TerminationV2 as T;
    if status.contains("kept the starting point") || status.starts_with("no progress") {
        return Some(T::WorseThanStart);
    }
    let table: &[(&str, T)] = match solver {
        "trr" | "lm" => &[
            ("max_nfev reached", T::MaxNfev),
            ("gtol satisfied", T::Gtol),
            ("ftol and xtol satisfied", T::FtolXtol),
            ("ftol satisfied", T::Ftol),
            ("xtol satisfied", T::Xtol),
            ("trust region collapsed", T::ZeroStep),
        ],
        "sqp" => &[
            ("converged: step", T::SmallStep),
            ("converged", T::Converged),
            ("infeasible", T::Infeasible),
            ("max iterations", T::MaxIterations),
            ("max evaluations", T::MaxEvaluations),
            ("line search failed", T::LineSearchFailed),
            ("stopped: QP subproblem failed", T::QpFailed),
            ("stopped:", T::NotFinite),
        ],
        "rbf" => return Some(T::Solved),
        _ => &[],
    };
    table
        .iter()
        .find(|(prefix, _)| status.starts_with(prefix))
        .map(|(_, t)| *t)
}
