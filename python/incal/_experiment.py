"""Experiments: simulated stands and shots, Monte-Carlo runs, the Cramer-Rao bound."""
from __future__ import annotations

import csv
import os
import tempfile
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _incal

PathLike = Union[str, "os.PathLike[str]"]
# A table of results: a pandas DataFrame when pandas is installed (and as_frame allows),
# else a dict of column name -> numpy array.
Table = Any


def source_of(experiment: Optional[PathLike]) -> Tuple[Optional[str], bool]:
    """(path or TOML text, whether it is text) of an experiment argument: a path-like
    object or a str naming an existing file is a file; a str with a newline or ``=`` is
    TOML text."""
    if experiment is None:
        return None, False
    if isinstance(experiment, os.PathLike):
        return os.fspath(experiment), False
    if isinstance(experiment, str):
        if os.path.isfile(experiment):
            return experiment, False
        if "\n" in experiment or "=" in experiment:
            return experiment, True
        return experiment, False
    raise _input(
        f"experiment: expected a path or TOML text, got {type(experiment).__name__}"
    )


def _input(msg: str) -> Exception:
    from ._errors import InputError

    return InputError(msg)


def _column(values: List[str]) -> Any:
    """A CSV column as int64 (uint64 for seeds beyond it), float64 (empty cells NaN) or an
    object array of str."""
    try:
        ints = [int(v) for v in values]
    except ValueError:
        ints = None
    if ints is not None:
        for dtype in (np.int64, np.uint64):
            try:
                return np.array(ints, dtype=dtype)
            except OverflowError:
                pass
        return np.array(ints, dtype=object)
    try:
        return np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=object)


def _frame(columns: Dict[str, Any], as_frame: Optional[bool]) -> Table:
    if as_frame is False:
        return columns
    try:
        import pandas as pd
    except ImportError:
        if as_frame:
            raise
        return columns
    return pd.DataFrame(columns)


def read_table(path: PathLike, as_frame: Optional[bool] = None) -> Table:
    """A CSV file of the engine (``trials.csv``, ``summary.csv``) as a table: a pandas
    DataFrame when pandas is installed (``as_frame=None``) or asked for (``True``), else
    a dict of column name -> numpy array (int64, float64 with NaN for empty cells, or
    object arrays of str)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return _frame({}, as_frame)
    head, body = rows[0], rows[1:]
    cols = {h: _column([r[i] if i < len(r) else "" for r in body]) for i, h in enumerate(head)}
    return _frame(cols, as_frame)


def simulate(
    experiment: Optional[PathLike] = None,
    role: str = "train",
    set: str = "tilt",
    seed: int = 0,
    positions: Optional[int] = None,
    noiseless: bool = False,
) -> _incal.StandData:
    """Simulate a calibration stand (``incal simulate``).

    ``experiment``: an experiment file (path) or its TOML text, whose ``[scenario]``
    describes the stand and the true errors; None is the paper's (``experiments/paper.toml``).
    ``role``: ``"train"`` or ``"test"`` (independent streams); ``set``: ``"tilt"`` or
    ``"azimuth"`` (INC > 9 deg); ``positions``: default the scenario's ``train_positions``
    (or ``test_positions``); ``noiseless``: the clean twin of the same seed. The same seed
    gives the same stand as ``incal simulate --seed``.
    """
    src, is_text = source_of(experiment)
    return _incal.simulate(src, is_text, role, set, int(seed), positions, bool(noiseless))


def simulate_shots(
    experiment: Optional[PathLike] = None, seed: int = 0, noiseless: bool = False
) -> _incal.Shots:
    """Simulate a device's shots (``incal simulate-shots``): ``experiment`` a shots
    experiment (path or TOML text; None is ``experiments/field.toml``: 8 free shots and
    2 groups of 8 on a simulated low-cost MEMS device)."""
    src, is_text = source_of(experiment)
    return _incal.simulate_shots(src, is_text, int(seed), bool(noiseless))


@dataclass(frozen=True)
class RunResult:
    """A finished experiment run: ``records`` (one row per trial and method: the
    ``trials.csv`` of ``incal sweep``, axis columns first) and ``summary`` (per cell and
    method: ``summary.csv``), each a pandas DataFrame when pandas is installed, else a dict
    of numpy arrays; ``name``, ``kind`` (``stand`` or ``shots``), ``cells``, ``trials``,
    ``rows`` (method labels), ``threads`` and ``loop_s`` (wall seconds of the Monte-Carlo
    loop); ``out`` the folder holding the files, or None when they were temporary."""

    name: str
    kind: str
    cells: int
    trials: int
    rows: Tuple[str, ...]
    records: Table
    summary: Table
    threads: int
    loop_s: float
    out: Optional[str]


def run(
    plan: PathLike,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    out: Optional[PathLike] = None,
    as_frame: Optional[bool] = None,
) -> RunResult:
    """Run an experiment (a path or TOML text, stand or shots kind) on all cores
    (``incal sweep``): every (cell, trial) simulated, calibrated by every method and
    evaluated, byte-identical for any thread count. ``trials`` and ``seed`` override the
    experiment's. ``out``: a folder for the files ``incal sweep --out`` writes (tables,
    figures); default a temporary one, removed after reading. The GIL is released; Ctrl-C
    stops the run (the trials not yet started are skipped) and raises KeyboardInterrupt.
    """
    src, is_text = source_of(plan)
    if src is None:
        raise _input("plan: expected an experiment file or its TOML text")
    if trials is not None and trials < 1:
        raise _input(f"trials: {trials}: expected at least 1")
    with tempfile.TemporaryDirectory(prefix="incal-run-") as tmp:
        folder = os.fspath(out) if out is not None else tmp
        info = _incal.run(src, is_text, folder, trials, seed)
        records = read_table(os.path.join(folder, "trials.csv"), as_frame)
        summary = read_table(os.path.join(folder, "summary.csv"), as_frame)
    return RunResult(
        name=str(info["name"]),
        kind=str(info["kind"]),
        cells=int(info["cells"]),
        trials=int(info["trials"]),
        rows=tuple(info["rows"]),
        records=records,
        summary=summary,
        threads=int(info["threads"]),
        loop_s=float(info["loop_s"]),
        out=None if out is None else os.fspath(out),
    )


def bound(
    experiment: Optional[PathLike] = None, trials: int = 50, as_frame: Optional[bool] = None
) -> Table:
    """The Cramer-Rao bound of every cell of an experiment and training data set
    (``incal bound``): the expected mean |error|, degrees, of an efficient calibration,
    averaged over ``trials`` simulated stands (vector model, dip known, symmetric
    parameterisation; stand attitudes known, or the toolface free where the data set says
    so). Columns ``cell``, ``cell_description``, ``data``, ``inc_clean_deg``,
    ``inc_noisy_deg``, ``az_clean_deg``, ``az_noisy_deg`` (NaN: no finite bound). The GIL
    is released; Ctrl-C stops it after the cell being computed."""
    if trials < 1:
        raise _input(f"trials: {trials}: expected at least 1")
    src, is_text = source_of(experiment)
    rows = _incal.bound(src, is_text, int(trials))
    names = ["cell", "cell_description", "data", "inc_clean_deg", "inc_noisy_deg",
             "az_clean_deg", "az_noisy_deg"]
    cols: Dict[str, Any] = {
        "cell": np.array([r[0] for r in rows], dtype=np.int64),
        "cell_description": np.array([r[1] for r in rows], dtype=object),
        "data": np.array([r[2] for r in rows], dtype=object),
    }
    for i, n in enumerate(names[3:], start=3):
        cols[n] = np.array([np.nan if r[i] is None else r[i] for r in rows], dtype=np.float64)
    return _frame(cols, as_frame)


@dataclass(frozen=True)
class SurveyResult:
    """The position uncertainty of a well (``incal survey``): ``summary`` at TD (tool
    model, stations, MD, ``semi_axes_hla_m``, ``principal_semi_axes_m``,
    ``horizontal_ellipse``, the largest ``contributors``, ...; the survey's
    ``summary.json``), and ``tables``: every CSV file the survey wrote (``stations``: per
    station MD, north, east, TVD and the NEV and HLA covariances in m^2; ``sources``: per
    station and error source), by file name without ``.csv``."""

    summary: Dict[str, Any]
    tables: Dict[str, Table]
    out: Optional[str]


def survey(
    trajectory: PathLike,
    site: PathLike,
    tool_model: Optional[PathLike] = None,
    params: Optional[PathLike] = None,
    sigma: float = 1.0,
    out: Optional[PathLike] = None,
    as_frame: Optional[bool] = None,
) -> SurveyResult:
    """Wellbore position uncertainty along a trajectory (``incal survey``): minimum
    curvature positions and the ISCWSA MWD Rev5 error model (or ``tool_model``, a TOML or
    JSON file), with a calibration's parameter file (``params``: ``incal-params/2`` with its
    covariance, as :meth:`CalibrationResult.save` writes it) replacing its sensor terms;
    semi-axes at ``sigma`` standard deviations. ``trajectory``: CSV
    ``md,inc_deg,az_deg[,tvd,toolface_deg]``; ``site``: the site TOML (gravity, field, dip,
    declination, convergence, azimuth reference, depth unit). ``out``: a folder for the
    files (default a temporary one, removed after reading). The GIL is released; a
    Ctrl-C raises KeyboardInterrupt when the survey returns."""
    opt = None if tool_model is None else os.fspath(tool_model)
    par = None if params is None else os.fspath(params)
    with tempfile.TemporaryDirectory(prefix="incal-survey-") as tmp:
        folder = os.fspath(out) if out is not None else tmp
        summary = _incal.survey(
            os.fspath(trajectory), os.fspath(site), folder, opt, par, float(sigma)
        )
        tables = {
            name[:-4]: read_table(os.path.join(folder, name), as_frame)
            for name in sorted(os.listdir(folder))
            if name.endswith(".csv")
        }
    return SurveyResult(
        summary=summary, tables=tables, out=None if out is None else os.fspath(out)
    )
