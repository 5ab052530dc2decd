"""The result of a stand calibration: scipy's ``OptimizeResult`` names plus incal's."""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _incal
from ._types import (
    Angles,
    ErrorStats,
    FloatArray,
    Identifiability,
    frozen_array,
)

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Params:
    """The fitted sensor model, raw units, as in the parameter file.

    ``Kg`` (3, 3) and ``Og`` (3,) of the accelerometer, ``Km``, ``Om`` of the magnetometer
    (None for a tilt-only fit), row-major as the file's ``k_row_major``; a raw reading is
    corrected with ``K^-1 (raw - O)``. ``kind`` is ``"sensor"`` (then ``parameterisation``
    is ``symmetric``, ``full`` or ``axes``) or ``"rbf"`` (an RBF network: no matrices).
    ``temperature`` is the file's temperature block (``t0_c`` and per sensor ``k1_per_c``,
    ``o1_per_c``, ...) or None.
    """

    kind: str
    parameterisation: Optional[str]
    Kg: Optional[FloatArray]
    Og: Optional[FloatArray]
    Km: Optional[FloatArray]
    Om: Optional[FloatArray]
    temperature: Optional[Dict[str, Any]]


@dataclass(frozen=True)
class Evaluation:
    """Errors of a calibration on stand data (what ``incal evaluate --json`` prints):
    statistics of |error| in degrees (azimuth wrapped to (-180, 180]; positions with a
    reference INC below 9 deg are left out of the azimuth) and the signed errors per
    position."""

    inclination: Optional[ErrorStats]
    azimuth: Optional[ErrorStats]
    azimuth_unwrapped: Optional[ErrorStats]
    positions: int
    azimuth_positions: int
    inc_errors_deg: FloatArray
    az_errors_deg: FloatArray


_SCIPY_KEYS = ("success", "status", "message", "nit", "nfev", "njev", "cost", "x")


class CalibrationResult:
    """A fitted calibration and how it was obtained (frozen).

    Shaped like scipy's ``OptimizeResult``: ``success``, ``status`` (why the solver
    stopped, as a name such as ``"gtol"``, not scipy's integer code), ``message``, ``nit``,
    ``nfev``, ``njev``, ``cost`` (the last stage's final cost: least squares
    ``0.5 * sum(r**2)`` with the residuals in radians, as scipy's ``least_squares``; a
    minimax fit's largest error, radians), ``x`` (the fitted parameter vector, names in
    ``x_names``). incal's own: ``params`` (:class:`Params`), ``covariance`` (the (n, n)
    covariance of the parameters ``covariance_names`` at the optimum, estimated as
    ``covariance_estimator`` says: ``"gauss-newton"`` or ``"sandwich"``; None for RBF),
    ``identifiability``
    (:class:`Identifiability` or None), ``warnings``, ``label``, ``report`` (the whole fit
    report as a dict). ``result["x"]`` works as on scipy's result.
    """

    __slots__ = ("_fit", "_cache")

    def __init__(self, fit: _incal.Fit) -> None:
        object.__setattr__(self, "_fit", fit)
        object.__setattr__(self, "_cache", {})

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"CalibrationResult is frozen: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"CalibrationResult is frozen: cannot delete {name!r}")

    def __getitem__(self, key: str) -> Any:
        """The attribute ``key`` (as scipy's dict-like result)."""
        if key.startswith("_") or not hasattr(self, key):
            raise KeyError(key)
        return getattr(self, key)

    # ------------------------------------------------------------ scipy's names

    @property
    def success(self) -> bool:
        """Whether every solver stage stopped on a convergence test."""
        return self._fit.success

    @property
    def status(self) -> str:
        """Why the solver stopped, as a name (``gtol``, ``ftol``, ``xtol``, ``max_nfev``,
        ``converged``, ``solved``, ...): the first stage that did not converge, else the
        last stage."""
        return self._fit.status

    @property
    def message(self) -> str:
        """Why the solver stopped, in words, every stage (``stage: status; ...``)."""
        return self._fit.message

    @property
    def nit(self) -> int:
        """Solver iterations over all stages."""
        return self._fit.totals[0]

    @property
    def nfev(self) -> int:
        """Function (residual) evaluations over all stages."""
        return self._fit.totals[1]

    @property
    def njev(self) -> int:
        """Jacobian evaluations over all stages."""
        return self._fit.totals[2]

    @property
    def cost(self) -> float:
        """The last stage's final cost (least squares: ``0.5 * sum(r**2)``, r in radians)."""
        return self._fit.cost

    def _parameters(self) -> Tuple[Tuple[str, ...], FloatArray]:
        c = self._cache
        if "x" not in c:
            names, values = self._fit.parameters()
            c["x_names"] = tuple(names)
            c["x"] = frozen_array(values)
        return c["x_names"], c["x"]

    @property
    def x(self) -> FloatArray:
        """The fitted parameter vector (read-only), in the order of ``x_names``."""
        return self._parameters()[1]

    @property
    def x_names(self) -> Tuple[str, ...]:
        """The names of the entries of ``x`` (``Kg_xx``, ``Og_x``, ...)."""
        return self._parameters()[0]

    # ------------------------------------------------------------ incal's

    @property
    def params(self) -> Params:
        """The fitted sensor model (:class:`Params`)."""
        c = self._cache
        if "params" not in c:
            d = self._fit.params()

            def arr(k: str) -> Optional[FloatArray]:
                v = d.get(k)
                return None if v is None else frozen_array(v)

            c["params"] = Params(
                kind=str(d["kind"]),
                parameterisation=d.get("parameterisation"),
                Kg=arr("Kg"),
                Og=arr("Og"),
                Km=arr("Km"),
                Om=arr("Om"),
                temperature=d.get("temperature"),
            )
        p: Params = c["params"]
        return p

    def _covariance(self) -> Optional[Tuple[str, Tuple[str, ...], FloatArray, float]]:
        c = self._cache
        if "covariance" not in c:
            v = self._fit.covariance()
            c["covariance"] = (
                None if v is None else (v[0], tuple(v[1]), frozen_array(v[2]), float(v[3]))
            )
        cov: Optional[Tuple[str, Tuple[str, ...], FloatArray, float]] = c["covariance"]
        return cov

    @property
    def covariance(self) -> Optional[FloatArray]:
        """The covariance of the fitted parameters at the optimum, (n, n), read-only: rows
        and columns in the order of :attr:`covariance_names` (the parameter file's
        ``report.covariance``; the ``axes`` angles in radians here, in degrees in the file),
        in the gauge the file's conventions fix (mean |G| = 1, mean |M| = B). None for an
        RBF network (no sensor parameters) or when the data do not determine the
        parameters (the warnings say why)."""
        c = self._covariance()
        return None if c is None else c[2]

    @property
    def covariance_names(self) -> Optional[Tuple[str, ...]]:
        """The parameters of :attr:`covariance`'s rows and columns (``Kg_xx``, ...), or
        None."""
        c = self._covariance()
        return None if c is None else c[1]

    @property
    def covariance_estimator(self) -> Optional[str]:
        """How :attr:`covariance` was estimated: ``"gauss-newton"`` (``s^2 (J^T J)^+`` with
        ``s^2`` from the residuals: the rows are weighted by their noise: the vector fit,
        noise-weighted Method I, the angle-and-invariant fit) or ``"sandwich"`` (the
        leverage-corrected, position-clustered sandwich: the paper's unweighted
        objectives, the two-stage fit, and Method II's least-squares linearisation), or
        None."""
        c = self._covariance()
        return None if c is None else c[0]

    @property
    def identifiability(self) -> Optional[Identifiability]:
        """The identifiability report (singular values, rank, condition, the weakly or not
        determined directions by name), or None for methods without one (RBF, vector)."""
        c = self._cache
        if "identifiability" not in c:
            c["identifiability"] = Identifiability.of(self._fit.identifiability())
        ident: Optional[Identifiability] = c["identifiability"]
        return ident

    @property
    def report(self) -> Dict[str, Any]:
        """The whole fit report as a dict (stages, parameters, training errors, ...)."""
        r: Dict[str, Any] = self._fit.report()
        return r

    @property
    def warnings(self) -> Tuple[str, ...]:
        """Things a user should know (dropped positions, weak directions, solver limits)."""
        return tuple(self.report["warnings"])

    @property
    def label(self) -> str:
        """The method's label (``trr tilt symmetric``); empty for a loaded file."""
        return self._fit.label

    @property
    def train_inclination(self) -> Optional[ErrorStats]:
        """|inclination error| on the training tilt set, degrees."""
        return ErrorStats.of(self.report["train_inclination"])

    @property
    def train_azimuth(self) -> Optional[ErrorStats]:
        """|azimuth error| on the training azimuth set, degrees (None for a tilt fit)."""
        return ErrorStats.of(self.report["train_azimuth"])

    # ------------------------------------------------------------ use

    def angles(self, data: Union[_incal.StandData, _incal.Shots]) -> Angles:
        """Corrected angles of the readings of ``data`` (stand data or shots), degrees,
        each reading at its own ``temp_c`` for a temperature calibration."""
        inc, az, tf = self._fit.angles(data)
        return Angles(inc, az, tf)

    def evaluate(self, data: _incal.StandData) -> Evaluation:
        """Error statistics against the reference angles of ``data`` (``incal evaluate``)."""
        d = self._fit.evaluate(data)
        return Evaluation(
            inclination=ErrorStats.of(d["inclination"]),
            azimuth=ErrorStats.of(d["azimuth"]),
            azimuth_unwrapped=ErrorStats.of(d["azimuth_unwrapped"]),
            positions=int(d["positions"]),
            azimuth_positions=int(d["azimuth_positions"]),
            inc_errors_deg=d["inc_errors_deg"],
            az_errors_deg=d["az_errors_deg"],
        )

    def to_json(self) -> str:
        """The parameter file's text (``incal-params/2`` JSON), as :meth:`save` writes it."""
        return self._fit.to_json()

    def save(self, path: PathLike) -> None:
        """Write the parameter file (``incal-params/2``, what ``incal calibrate --out``
        writes; ``incal evaluate --params`` and :func:`incal.load` read it), atomically."""
        self._fit.save(path)

    def to_dict(self) -> Dict[str, Any]:
        """Everything as plain data: scipy's keys, ``x_names``, ``params`` (arrays),
        ``covariance`` (with ``covariance_names`` and ``covariance_estimator``),
        ``identifiability``, ``label``, ``warnings`` and ``report``."""
        ident = self.identifiability
        p = self.params
        return {
            **{k: getattr(self, k) for k in _SCIPY_KEYS},
            "x_names": self.x_names,
            "params": {
                "kind": p.kind,
                "parameterisation": p.parameterisation,
                "Kg": p.Kg,
                "Og": p.Og,
                "Km": p.Km,
                "Om": p.Om,
                "temperature": p.temperature,
            },
            "covariance": self.covariance,
            "covariance_names": self.covariance_names,
            "covariance_estimator": self.covariance_estimator,
            "identifiability": None
            if ident is None
            else {
                "singular_values": ident.singular_values,
                "rank": ident.rank,
                "n_params": ident.n_params,
                "condition": ident.condition,
                "directions": [d.__dict__.copy() for d in ident.directions],
            },
            "label": self.label,
            "warnings": self.warnings,
            "report": self.report,
        }

    def __repr__(self) -> str:
        lines = [
            f"{k:>9}: {v!r}" if k != "x" else f"{k:>9}: {np.array2string(self.x, precision=6)}"
            for k, v in ((k, getattr(self, k)) for k in _SCIPY_KEYS)
        ]
        lines.insert(0, f"CalibrationResult({self.label!r})" if self.label else "CalibrationResult")
        return "\n".join(lines)


def load(path: PathLike) -> CalibrationResult:
    """Read a parameter file (``incal-params/2`` or 1, as ``incal calibrate`` writes it)."""
    return CalibrationResult(_incal.load(path))
