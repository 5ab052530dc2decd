"""Calibration without a stand (``crates/field``): from shots alone, judged by
leave-one-out accuracy. ``incal calibrate-field`` and ``incal loo`` from Python.

Shots: :class:`incal.Shots` (``incal.read_shots``, ``incal.simulate_shots``). ``axis`` is
the body axis the device points along: ``"z"`` for a probe, ``"y"`` for a DistoX or SAP.
Settings as the CLI's flags: ``stage`` (``"ellipsoid"``, ``"aligned"``, ``"joint"``),
``nonlinear`` (``"off"``, ``"auto"`` (chosen by leave-one-out), ``1`` cubic, ``2`` cubic +
quintic), ``dip_deg`` (known dip; default estimated), ``temperature`` (``"none"``,
``"linear"``, ``"quadratic"``), ``t0_c``, and the joint refinement's ``tol`` and
``max_nfev``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union


from . import _incal
from ._types import Angles, FloatArray, IntArray, frozen_array

NonLinearSetting = Union[str, int]


@dataclass(frozen=True)
class GroupDirection:
    """A same-direction group's fitted direction: its id, shots, inc_deg and az_deg."""

    id: int
    shots: int
    inc_deg: float
    az_deg: float


@dataclass(frozen=True)
class LooResult:
    """Leave-one-out accuracy: each grouped shot held out, the device recalibrated on the
    rest, the angle (degrees) between that shot's pointing direction and the mean of the
    rest of its group. ``accuracy_deg`` is the mean over grouped shots (the figure DistoX
    users quote), ``rms_deg``, ``max_deg``; per held-out shot ``index``, ``group``,
    ``error_deg`` and ``fold`` (``"ok"``, ``"not_converged"``: the refit stopped on its
    budget, ``"no_reference"``: the rest of its group is copies of it; only ``"ok"`` folds
    count in the statistics); ``unconverged`` and ``no_reference``, the failed folds of
    each kind; ``duplicates``, the sets of shots with identical readings (a held-out
    shot's duplicates leave its fold with it); ``order`` the
    non-linear order used and ``nested`` (``nonlinear="auto"``: the field crate's nested
    leave-one-out, the selection repeated without each held-out shot, as a dict) or None.
    """

    accuracy_deg: float
    rms_deg: float
    max_deg: float
    index: IntArray
    group: IntArray
    error_deg: FloatArray
    fold: Tuple[str, ...]
    unconverged: int
    no_reference: int
    duplicates: Tuple[Tuple[int, ...], ...]
    iterations: int
    stage: str
    order: int
    nested: Optional[Dict[str, Any]]


def _loo(d: Dict[str, Any]) -> LooResult:
    return LooResult(
        accuracy_deg=float(d["accuracy_deg"]),
        rms_deg=float(d["rms_deg"]),
        max_deg=float(d["max_deg"]),
        index=d["index"],
        group=d["group"],
        error_deg=d["error_deg"],
        fold=tuple(str(f) for f in d["fold"]),
        unconverged=int(d["unconverged"]),
        no_reference=int(d["no_reference"]),
        duplicates=tuple(tuple(int(i) for i in s) for s in d["duplicates"]),
        iterations=int(d["iterations"]),
        stage=str(d["stage"]),
        order=int(d["order"]),
        nested=d["nested"],
    )


@dataclass(frozen=True)
class FieldEvaluation:
    """In-sample figures on shots: ``magnitude_uniformity`` (mean ``||g|-1| + ||m|-1|``),
    ``dip_mean_deg``, ``dip_std_deg``, ``group_spread_deg`` (mean angle of a grouped shot
    from its group's mean direction; optimistic, in-sample), ``group_spread_max_deg`` and
    per group (id, shots, mean_deg, max_deg)."""

    magnitude_uniformity: float
    dip_mean_deg: float
    dip_std_deg: float
    group_spread_deg: float
    group_spread_max_deg: float
    groups: Tuple[Tuple[int, int, float, float], ...]


class FieldResult:
    """A field calibration (frozen): both sensors in one body frame, the pointing axis in
    it, the dip and the groups' directions.

    ``Kg``, ``Og``, ``Km``, ``Om`` (row-major (3, 3) and (3,), raw units; calibrated fields
    have mean norm 1), ``pointing_axis`` (unit body vector), ``axis``,
    ``axis_misalignment_deg``, ``dip_deg``, ``stage``, ``groups``, ``solve`` (the joint
    refinement's account, or None), ``success`` (the joint refinement converged; True for
    the earlier stages), ``selection`` (how ``nonlinear="auto"`` chose its terms).
    """

    __slots__ = ("_fit",)

    def __init__(self, fit: _incal.FieldFit) -> None:
        object.__setattr__(self, "_fit", fit)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"FieldResult is frozen: cannot set {name!r}")

    @property
    def Kg(self) -> FloatArray:
        """Accelerometer K, (3, 3) row-major."""
        return frozen_array(self._fit.Kg)

    @property
    def Og(self) -> FloatArray:
        """Accelerometer offset, (3,)."""
        return frozen_array(self._fit.Og)

    @property
    def Km(self) -> FloatArray:
        """Magnetometer K in the accelerometer's body frame, (3, 3) row-major."""
        return frozen_array(self._fit.Km)

    @property
    def Om(self) -> FloatArray:
        """Magnetometer offset, (3,)."""
        return frozen_array(self._fit.Om)

    @property
    def pointing_axis(self) -> FloatArray:
        """The fitted pointing axis, a unit body-frame vector."""
        return frozen_array(self._fit.pointing_axis)

    @property
    def axis(self) -> str:
        """The named body axis the device points along."""
        return self._fit.axis

    @property
    def axis_misalignment_deg(self) -> float:
        """Angle between the fitted pointing axis and the named axis, degrees."""
        return self._fit.axis_misalignment_deg

    @property
    def dip_deg(self) -> float:
        """The dip, degrees (given or estimated)."""
        return self._fit.dip_deg

    @property
    def stage(self) -> str:
        """The stage reached."""
        return self._fit.stage

    @property
    def selection(self) -> Optional[Dict[str, Any]]:
        """How ``nonlinear="auto"`` chose the non-linear terms (the field crate's selection
        report: the candidates' scores and the chosen one), else None."""
        s: Optional[Dict[str, Any]] = self._fit.selection()
        return s

    @property
    def groups(self) -> Tuple[GroupDirection, ...]:
        """The groups' fitted directions."""
        return tuple(GroupDirection(*g) for g in self._fit.groups)

    @property
    def solve(self) -> Optional[Dict[str, Any]]:
        """The joint refinement's account (status, converged, iterations, nfev,
        initial_cost, cost, optimality, rows, params), or None before the joint stage."""
        s: Optional[Dict[str, Any]] = self._fit.solve()
        return s

    @property
    def success(self) -> bool:
        """Whether the joint refinement converged (True for the earlier stages)."""
        s = self.solve
        return True if s is None else bool(s["converged"])

    def angles(self, shots: _incal.Shots) -> Angles:
        """Pointing angles of shots (inc, az from magnetic north, toolface), degrees."""
        inc, az, tf = self._fit.angles(shots)
        return Angles(inc, az, tf)

    def evaluate(self, shots: _incal.Shots) -> FieldEvaluation:
        """In-sample figures of this calibration on shots."""
        d = self._fit.evaluate(shots)
        return FieldEvaluation(
            magnitude_uniformity=float(d["magnitude_uniformity"]),
            dip_mean_deg=float(d["dip_mean_deg"]),
            dip_std_deg=float(d["dip_std_deg"]),
            group_spread_deg=float(d["group_spread_deg"]),
            group_spread_max_deg=float(d["group_spread_max_deg"]),
            groups=tuple(
                (int(g["id"]), int(g["shots"]), float(g["mean_deg"]), float(g["max_deg"]))
                for g in d["groups"]
            ),
        )

    def loo(self, shots: _incal.Shots) -> LooResult:
        """Leave-one-out accuracy on shots, each refit starting from this calibration."""
        return _loo(self._fit.loo(shots))

    def to_dict(self) -> Dict[str, Any]:
        """The calibration as plain data (the field crate's fields)."""
        d: Dict[str, Any] = self._fit.to_dict()
        return d

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the field parameter file (``incal-field/1``, JSON) that ``incal
        calibrate-field`` writes for the same shots and settings, atomically; read it back
        with :func:`load` (or ``incal angles-field --params``)."""
        self._fit.save(path)

    def __repr__(self) -> str:
        return (
            f"FieldResult(axis={self.axis!r}, stage={self.stage!r}, dip_deg={self.dip_deg:.4f}, "
            f"axis_misalignment_deg={self.axis_misalignment_deg:.4f}, groups={len(self.groups)})"
        )


class FieldParameters:
    """A field parameter file as read by :func:`load` (frozen): ``Kg``, ``Og``, ``Km``,
    ``Om`` (row-major (3, 3) and (3,), raw units), ``pointing_axis``, ``axis``,
    ``dip_deg``, ``stage``; :meth:`angles` gives the pointing angles of shots by it, as
    ``incal angles-field`` does."""

    __slots__ = ("_p",)

    def __init__(self, p: _incal.FieldParams) -> None:
        object.__setattr__(self, "_p", p)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"FieldParameters is frozen: cannot set {name!r}")

    @property
    def Kg(self) -> FloatArray:
        """Accelerometer K, (3, 3) row-major."""
        return frozen_array(self._p.Kg)

    @property
    def Og(self) -> FloatArray:
        """Accelerometer offset, (3,)."""
        return frozen_array(self._p.Og)

    @property
    def Km(self) -> FloatArray:
        """Magnetometer K in the accelerometer's body frame, (3, 3) row-major."""
        return frozen_array(self._p.Km)

    @property
    def Om(self) -> FloatArray:
        """Magnetometer offset, (3,)."""
        return frozen_array(self._p.Om)

    @property
    def pointing_axis(self) -> FloatArray:
        """The fitted pointing axis, a unit body-frame vector."""
        return frozen_array(self._p.pointing_axis)

    @property
    def axis(self) -> str:
        """The named body axis the device points along."""
        return self._p.axis

    @property
    def dip_deg(self) -> float:
        """The dip, degrees."""
        return self._p.dip_deg

    @property
    def stage(self) -> str:
        """The stage the calibration reached."""
        return self._p.stage

    def angles(self, shots: _incal.Shots) -> Angles:
        """Pointing angles of shots (inc, az from magnetic north, toolface), degrees."""
        inc, az, tf = self._p.angles(shots)
        return Angles(inc, az, tf)

    def to_dict(self) -> Dict[str, Any]:
        """The file's contents as plain data (its JSON)."""
        d: Dict[str, Any] = self._p.to_dict()
        return d

    def __repr__(self) -> str:
        return f"FieldParameters(axis={self.axis!r}, stage={self.stage!r}, dip_deg={self.dip_deg:.4f})"


def load(path: Union[str, "os.PathLike[str]"]) -> FieldParameters:
    """Read a field parameter file (``incal-field/1``, from ``incal calibrate-field`` or
    :meth:`FieldResult.save`), every value checked; a bad file raises
    :class:`incal.InputError` naming the file and the key."""
    return FieldParameters(_incal.field_load(path))


def _settings(
    stage: str, nonlinear: NonLinearSetting, temperature: str
) -> Tuple[str, str, str]:
    return str(stage), str(nonlinear), str(temperature)


def calibrate(
    shots: _incal.Shots,
    axis: str,
    *,
    stage: str = "joint",
    nonlinear: NonLinearSetting = "off",
    dip_deg: Optional[float] = None,
    temperature: str = "none",
    t0_c: Optional[float] = None,
    tol: Optional[float] = None,
    max_nfev: Optional[int] = None,
) -> FieldResult:
    """Calibrate a device from its shots alone (``incal calibrate-field``): ellipsoid per
    sensor, alignment from the constant dip, pointing axis from the same-direction groups,
    joint refinement. The GIL is released; a Ctrl-C during the call raises
    KeyboardInterrupt when the calibration returns (milliseconds: it is not cut short)."""
    s, n, t = _settings(stage, nonlinear, temperature)
    return FieldResult(
        _incal.field_calibrate(shots, str(axis), s, n, dip_deg, t, t0_c, tol, max_nfev)
    )


def loo(
    shots: _incal.Shots,
    axis: str,
    *,
    stage: str = "joint",
    nonlinear: NonLinearSetting = "off",
    dip_deg: Optional[float] = None,
    temperature: str = "none",
    t0_c: Optional[float] = None,
    tol: Optional[float] = None,
    max_nfev: Optional[int] = None,
) -> LooResult:
    """Leave-one-out accuracy of a field calibration of ``shots`` (``incal loo``): each
    grouped shot held out and the device recalibrated on the rest. The GIL is released;
    a Ctrl-C during the call raises KeyboardInterrupt when it returns (it is not cut short)."""
    s, n, t = _settings(stage, nonlinear, temperature)
    return _loo(_incal.field_loo(shots, str(axis), s, n, dip_deg, t, t0_c, tol, max_nfev))


__all__ = [
    "FieldEvaluation",
    "FieldParameters",
    "FieldResult",
    "GroupDirection",
    "LooResult",
    "calibrate",
    "load",
    "loo",
]

