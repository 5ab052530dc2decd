//! Experiments from Python: simulated stands and shots, Monte-Carlo runs on all cores
//! (interruptible by Ctrl-C), the Cramer-Rao bound. The experiment is a path or TOML text,
//! read by `harness::PlanBuilder` as the CLI reads it.

use crate::data::{Shots, StandData};
use crate::errors;
use formats::stand::StandRow;
use harness::runner::{PhaseTimes, Trials};
use harness::{AnyRun, Plan, PlanBuilder, RunOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use simulator::{Role, Set};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// The paper experiment (`experiments/paper.toml`), the default of `simulate` and `bound`.
pub const PAPER_TOML: &str = include_str!("../../../experiments/paper.toml");
/// The field experiment (`experiments/field.toml`), the default of `simulate_shots`.
pub const FIELD_TOML: &str = include_str!("../../../experiments/field.toml");

/// A plan from a file (`is_text = false`) or from TOML text, with the trials and seed
/// overridden when given.
fn plan_of(
    source: &str,
    is_text: bool,
    trials: Option<usize>,
    seed: Option<u64>,
) -> PyResult<Plan> {
    let b = if is_text {
        PlanBuilder::from_toml(source, "<experiment text>")
    } else {
        PlanBuilder::load(&PathBuf::from(source))
    };
    b.and_then(|b| b.trials(trials).seed(seed).build())
        .map_err(|e| errors::from_harness(&e))
}

/// The plan of an embedded default experiment, without its `[well]` (whose files are named
/// relative to the experiment file, which an installed package does not have; simulating
/// a stand or computing its bound does not need the well).
fn default_plan(text: &str, trials: Option<usize>) -> PyResult<Plan> {
    let mut doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        errors::calibration(format!("the default experiment: {e}"))
    })?;
    doc.remove("well");
    plan_of(&doc.to_string(), true, trials, None)
}

fn parse_role(s: &str) -> PyResult<Role> {
    match s {
        "train" => Ok(Role::Train),
        "test" => Ok(Role::Test),
        _ => Err(errors::input(format!(
            "role: unknown role `{s}`: expected train or test"
        ))),
    }
}

fn parse_set(s: &str) -> PyResult<Set> {
    match s {
        "tilt" => Ok(Set::Tilt),
        "azimuth" => Ok(Set::Azimuth),
        _ => Err(errors::input(format!(
            "set: unknown set `{s}`: expected tilt or azimuth"
        ))),
    }
}

/// Simulate a stand (the native call behind ``incal.simulate``): ``incal simulate``.
#[pyfunction]
#[pyo3(signature = (source, is_text, role, set, seed, positions, noiseless))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    source: Option<&str>,
    is_text: bool,
    role: &str,
    set: &str,
    seed: u64,
    positions: Option<usize>,
    noiseless: bool,
) -> PyResult<StandData> {
    let (role, set) = (parse_role(role)?, parse_set(set)?);
    let plan = match source {
        Some(s) => plan_of(s, is_text, None, None)?,
        None => default_plan(PAPER_TOML, None)?,
    };
    let n = positions.unwrap_or(match role {
        Role::Train => plan.scenario.train_positions,
        Role::Test => plan.scenario.test_positions,
    });
    if n == 0 {
        return Err(errors::input("positions: must be at least 1"));
    }
    if n > harness::plan::MAX_POSITIONS {
        return Err(errors::input(format!(
            "positions: {n} is more than the limit of {} (about 200 bytes per position in memory; a calibration stand has tens to hundreds)",
            harness::plan::MAX_POSITIONS
        )));
    }
    let stand = py
        .detach(|| {
            let sim = simulator::Simulator::new(&plan.scenario)?;
            sim.stand(set, role, n, seed, !noiseless)
        })
        .map_err(|e| errors::input(format!("[scenario]: {}", errors::chain(&e))))?;
    let rows = stand
        .positions
        .iter()
        .map(|p| StandRow {
            g: p.g_raw,
            m: p.m_raw,
            temp_c: p.temp_c,
            inc_deg: p.inc_ref_deg,
            az_deg: p.az_ref_deg,
            tf_deg: Some(p.tf_ref_deg),
        })
        .collect();
    Ok(StandData::from_rows(rows))
}

/// Simulate a device's shots (the native call behind ``incal.simulate_shots``):
/// ``incal simulate-shots``.
#[pyfunction]
#[pyo3(signature = (source, is_text, seed, noiseless))]
pub fn simulate_shots(
    py: Python<'_>,
    source: Option<&str>,
    is_text: bool,
    seed: u64,
    noiseless: bool,
) -> PyResult<Shots> {
    let plan = match source {
        Some(s) => plan_of(s, is_text, None, None)?,
        None => default_plan(FIELD_TOML, None)?,
    };
    let Some(sp) = plan.shots() else {
        return Err(errors::input(format!(
            "{}: not a shots experiment (it has no [shots] table)",
            plan.source
        )));
    };
    let mut scenario = plan.scenario.clone();
    if noiseless {
        scenario.noise.sigma_g = 0.0;
        scenario.noise.sigma_m = 0.0;
        scenario.quantisation = None;
    }
    let shots = py
        .detach(|| scenario.shots(&sp.pattern, seed))
        .map_err(|e| errors::input(format!("simulating the shots: {}", errors::chain(&e))))?;
    Ok(Shots { shots: shots.shots })
}

/// Run `work` on its own thread while this one waits with the GIL released, checking for
/// signals (Ctrl-C) every 20 ms; on a signal, `stop` is set (the work is expected to end
/// soon after) and the signal's exception is returned once the work has ended.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let h = s.spawn(work);
        let mut signal = None;
        while !h.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::Relaxed);
                signal = Some(e);
            }
        }
        let out = h
            .join()
            .map_err(|_| errors::calibration("the computation panicked"))?;
        match signal {
            Some(e) => Err(e),
            None => Ok(out),
        }
    })
}

/// A kind of trials that skips every trial not yet started once `stop` is set.
struct Stoppable<'a, T> {
    inner: T,
    stop: &'a AtomicBool,
}

impl<T: Trials> Trials for Stoppable<'_, T> {
    type Record = T::Record;
    type Buffers = T::Buffers;
    fn run_trial(
        &self,
        cell: usize,
        trial: usize,
        seed: u64,
        buf: &mut Self::Buffers,
        times: &mut PhaseTimes,
        per_row: &mut [f64],
    ) -> Vec<Self::Record> {
        if self.stop.load(Ordering::Relaxed) {
            return Vec::new();
        }
        self.inner.run_trial(cell, trial, seed, buf, times, per_row)
    }
}

fn run_plan(plan: &Plan, stop: &AtomicBool) -> harness::Result<AnyRun> {
    let opts = RunOptions::default();
    Ok(match plan.kind {
        harness::Kind::Stand => {
            let t = Stoppable {
                inner: harness::runner::StandTrials::new(plan)?,
                stop,
            };
            AnyRun::Stand(harness::runner::run_trials(plan, &t, &opts)?)
        }
        harness::Kind::Shots(_) => {
            let t = Stoppable {
                inner: harness::shots::ShotsTrials::new(plan)?,
                stop,
            };
            AnyRun::Shots(harness::runner::run_trials(plan, &t, &opts)?)
        }
    })
}

/// Run an experiment on all cores and write its files into `out` (the native call behind
/// ``incal.run``; ``incal sweep --out OUT``): a dict with ``name``, ``kind``, ``cells``,
/// ``trials``, ``rows``, ``records``, ``threads``, ``loop_s``, ``files``.
#[pyfunction]
#[pyo3(signature = (source, is_text, out, trials = None, seed = None))]
pub fn run<'py>(
    py: Python<'py>,
    source: &str,
    is_text: bool,
    out: PathBuf,
    trials: Option<usize>,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = plan_of(source, is_text, trials, seed)?;
    let stop = AtomicBool::new(false);
    let (run, exported) = interruptible(py, &stop, || {
        let run = run_plan(&plan, &stop)?;
        if stop.load(Ordering::Relaxed) {
            return Ok((run, None));
        }
        let exported = harness::export_any(&plan, &out, &run)?;
        Ok::<_, harness::Error>((run, Some(exported)))
    })?
    .map_err(|e| errors::from_harness(&e))?;
    let (loop_s, threads) = run.loop_and_threads();
    let d = PyDict::new(py);
    d.set_item("name", &plan.name)?;
    d.set_item(
        "kind",
        match plan.kind {
            harness::Kind::Stand => "stand",
            harness::Kind::Shots(_) => "shots",
        },
    )?;
    d.set_item("cells", plan.cells.len())?;
    d.set_item("trials", plan.trials)?;
    d.set_item("rows", plan.rows())?;
    d.set_item("records", run.len())?;
    d.set_item("threads", threads)?;
    d.set_item("loop_s", loop_s)?;
    d.set_item(
        "figures",
        exported.as_ref().map_or(0, harness::Exported::figures),
    )?;
    Ok(d)
}

/// The Cramer-Rao bound of every cell and training data set (the native call behind
/// ``incal.bound``; ``incal bound``): rows of (cell, cell description, data set, inc
/// clean, inc noisy, az clean, az noisy), mean |error| in degrees of an efficient
/// calibration, None where no finite bound exists.
#[pyfunction]
#[pyo3(signature = (source, is_text, trials))]
#[allow(clippy::type_complexity)]
pub fn bound(
    py: Python<'_>,
    source: Option<&str>,
    is_text: bool,
    trials: usize,
) -> PyResult<
    Vec<(
        usize,
        String,
        String,
        Option<f64>,
        Option<f64>,
        Option<f64>,
        Option<f64>,
    )>,
> {
    let plan = match source {
        Some(s) => plan_of(s, is_text, Some(trials), None)?,
        None => default_plan(PAPER_TOML, Some(trials))?,
    };
    let stop = AtomicBool::new(false);
    interruptible(py, &stop, || {
        let mut rows = Vec::new();
        for c in &plan.cells {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            for b in harness::crlb::cell_bounds(&plan, c, plan.trials)? {
                rows.push((
                    c.index,
                    c.describe(),
                    b.data.label().to_string(),
                    b.inc_clean,
                    b.inc_noisy,
                    b.az_clean,
                    b.az_noisy,
                ));
            }
        }
        Ok::<_, harness::Error>(rows)
    })?
    .map_err(|e| errors::from_harness(&e))
}

/// The position uncertainty of a well (the native call behind ``incal.survey``;
/// ``incal survey``): writes the survey's files into `out` and returns its summary at TD.
#[pyfunction]
#[pyo3(signature = (trajectory, site, out, tool_model = None, params = None, sigma = 1.0))]
pub fn survey<'py>(
    py: Python<'py>,
    trajectory: PathBuf,
    site: PathBuf,
    out: PathBuf,
    tool_model: Option<PathBuf>,
    params: Option<PathBuf>,
    sigma: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let opts = ::survey::SurveyOptions {
        trajectory,
        site,
        tool_model,
        params,
        sigma,
        out,
    };
    let stop = AtomicBool::new(false);
    // every survey error is about its files or their values (named in the text)
    let summary = interruptible(py, &stop, || ::survey::run(&opts))?
        .map_err(|e| errors::input(errors::chain(&e)))?;
    crate::convert::serde(py, &summary)
}
