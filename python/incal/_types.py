"""Small frozen result types shared by the stand and field calibrations."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Mapping, NamedTuple, Optional, Tuple

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def num(v: Any) -> float:
    """A number of the engine's dicts as a float (JSON has no NaN: None reads as NaN)."""
    return float("nan") if v is None else float(v)


def frozen_array(a: Any) -> FloatArray:
    """``a`` as a float64 array that cannot be written (results are immutable)."""
    arr = np.array(a, dtype=np.float64)
    arr.flags.writeable = False
    return arr


class Angles(NamedTuple):
    """Corrected angles of a set of readings, degrees, one value per reading.

    ``inc_deg`` from vertical down; ``az_deg`` in [0, 360) (None for a calibration without
    azimuth, e.g. a tilt-only fit); ``tf_deg`` the gravity toolface in [0, 360) (None where
    the calibration gives none, e.g. an RBF network).
    """

    inc_deg: FloatArray
    az_deg: Optional[FloatArray]
    tf_deg: Optional[FloatArray]


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of absolute angle errors, degrees: mean, standard deviation (n - 1),
    min, max, RMS, 95th percentile (numpy's linear interpolation) and the count."""

    mean: float
    std: float
    min: float
    max: float
    rms: float
    p95: float
    n: int

    @staticmethod
    def of(d: Optional[Mapping[str, Any]]) -> Optional["ErrorStats"]:
        """From the engine's dict (None stays None)."""
        if d is None:
            return None
        return ErrorStats(
            mean=num(d["mean"]),
            std=num(d["std"]),
            min=num(d["min"]),
            max=num(d["max"]),
            rms=num(d["rms"]),
            p95=num(d["p95"]),
            n=int(d["n"]),
        )


@dataclass(frozen=True)
class Direction:
    """One poorly determined parameter combination of a fit.

    ``components`` maps parameter names (``Og_z``, ``Om_z``, ...) to coefficients in raw
    parameter units, scaled so the largest is 1; ``unidentified`` is True below the rank
    threshold (not determined at all, to first order); the ``*_rms_deg_per_unit`` figures
    say how much a unit step along it moves the inclination and azimuth at the training
    positions.
    """

    relative_singular_value: float
    unidentified: bool
    components: Dict[str, float]
    inclination_rms_deg_per_unit: float
    azimuth_rms_deg_per_unit: Optional[float]
    summary: str


@dataclass(frozen=True)
class Identifiability:
    """What the data determine: the singular values of the column-scaled Jacobian at the
    solution (largest first), its numerical rank and condition, and the weakly or not
    identified parameter combinations, weakest first, by name."""

    singular_values: FloatArray
    rank: int
    n_params: int
    condition: Optional[float]
    directions: Tuple[Direction, ...]

    @property
    def null_directions(self) -> Tuple[Direction, ...]:
        """The directions the data do not determine at all (below the rank threshold)."""
        return tuple(d for d in self.directions if d.unidentified)

    @staticmethod
    def of(d: Optional[Mapping[str, Any]]) -> Optional["Identifiability"]:
        """From the engine's dict (None stays None)."""
        if d is None:
            return None
        return Identifiability(
            singular_values=frozen_array(d["singular_values"]),
            rank=int(d["rank"]),
            n_params=int(d["n_params"]),
            condition=None if d["condition"] is None else float(d["condition"]),
            directions=tuple(
                Direction(
                    relative_singular_value=float(x["relative_singular_value"]),
                    unidentified=bool(x["unidentified"]),
                    components={str(n): float(v) for n, v in x["components"]},
                    inclination_rms_deg_per_unit=float(x["inclination_rms_deg_per_unit"]),
                    azimuth_rms_deg_per_unit=(
                        None
                        if x["azimuth_rms_deg_per_unit"] is None
                        else float(x["azimuth_rms_deg_per_unit"])
                    ),
                    summary=str(x["summary"]),
                )
                for x in d["directions"]
            ),
        )
