"""incal: calibration of the accelerometer and magnetometer of a downhole inclinometer.

numpy float64 arrays in (readings of shape (N, 3), angles of shape (N,) in degrees),
frozen typed results out, the incal Rust engine inside (the GIL released during every
computation). The settings of :func:`calibrate` are the keys of an experiment file's
``[[methods]]`` table, and the parameter file it writes is the one ``incal calibrate``
writes for the same data and settings.

>>> import incal
>>> train = incal.simulate(role="train", set="tilt", seed=7, positions=100)
>>> fit = incal.calibrate(train, method="trr", objective="tilt", param="symmetric")
>>> fit.success, fit.params.Kg.shape
(True, (3, 3))
"""
from __future__ import annotations

from typing import Any, Optional

from . import _incal, field
from ._errors import CalibrationError, IncalError, InputError, NotConverged, NotDetermined
from ._experiment import (
    RunResult,
    SurveyResult,
    bound,
    read_table,
    run,
    simulate,
    simulate_shots,
    survey,
)
from ._result import CalibrationResult, Evaluation, Params, load
from ._types import Angles, Direction, ErrorStats, Identifiability

StandData = _incal.StandData
Shots = _incal.Shots
read_stand = _incal.read_stand
read_shots = _incal.read_shots

__version__: str = _incal.__version__


def calibrate(
    data: StandData,
    method: str = "trr",
    *,
    azimuth_data: Optional[StandData] = None,
    field_b: float = 1.0,
    dip_deg: float = 60.0,
    drop_near_vertical: bool = False,
    accept_degenerate: bool = False,
    identify: bool = True,
    **settings: Any,
) -> CalibrationResult:
    """Calibrate on stand data (``incal calibrate``).

    ``method``: ``"trr"`` (Method I, least squares), ``"sqp"`` (Method II, minimax),
    ``"rbf"``, ``"vector"``, ``"invariant"`` or ``"field"`` (reference-free, on the stand's
    readings). ``**settings``: the keys of an experiment's ``[[methods]]`` table, with the
    same names, values and defaults (``objective="tilt"``, ``param="symmetric"``,
    ``algorithm``, ``x_scale``, ``loss``, ``f_scale_deg``, ``tol``, ``max_nfev``,
    ``magnitude_weight``, ``dip_weight``, ``joint_weights=[1, 1]``,
    ``initial={"kg": 9.8, "km": 0.65}``, ``temperature="linear"``, ``row_weights``,
    ``sigma_g``, ``sigma_m``, ``constraints_on``, ``rbf_input``, ``spread``, ``cv``, ...);
    a setting of another method is an :class:`InputError` naming it.

    ``data`` serves as both training sets unless ``azimuth_data`` gives the azimuth
    positions (INC > 9 deg; ``drop_near_vertical=True`` leaves the others out instead of
    refusing them). ``field_b`` and ``dip_deg``: the stand's earth field, for the magnitude
    and dip rows.

    A fit that did not converge raises :class:`NotConverged`, one whose data leave more
    undetermined than the method's known gauges :class:`NotDetermined` (the CLI's exit
    status 2; the exception's ``result`` holds the fit), unless ``accept_degenerate``.
    ``identify=False`` skips the identifiability report (an SVD; ``result.identifiability``
    is then None and only convergence is judged), as the Monte-Carlo runner does.
    The GIL is released during the fit: threads may calibrate concurrently.
    """
    fit = _incal.calibrate(
        data, method, settings, azimuth_data, field_b, dip_deg, drop_near_vertical, identify
    )
    result = CalibrationResult(fit)
    rejection = fit.rejection
    if rejection is not None and not accept_degenerate:
        kind, text = rejection
        if kind == "not_converged":
            raise NotConverged(text, result)
        raise NotDetermined(text, result)
    return result


__all__ = [
    "Angles",
    "CalibrationError",
    "CalibrationResult",
    "Direction",
    "ErrorStats",
    "Evaluation",
    "Identifiability",
    "IncalError",
    "InputError",
    "NotConverged",
    "NotDetermined",
    "Params",
    "RunResult",
    "Shots",
    "StandData",
    "SurveyResult",
    "bound",
    "calibrate",
    "field",
    "load",
    "read_shots",
    "read_stand",
    "read_table",
    "run",
    "simulate",
    "simulate_shots",
    "survey",
]
