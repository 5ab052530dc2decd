"""incal's exceptions: bad input is a ``ValueError``, a failed computation a ``RuntimeError``.

Every message is the text the command-line tool prints for the same problem.
"""
from __future__ import annotations

from typing import Any, Optional


class IncalError(Exception):
    """Base class of every exception incal raises."""


class InputError(IncalError, ValueError):
    """Bad input: an array of the wrong shape or with non-finite values, an unknown setting,
    a setting of another method, a file that does not read. The message names the argument,
    setting, or file, line and column."""


class CalibrationError(IncalError, RuntimeError):
    """A computation failed on valid input (a solver error, a singular matrix)."""


class NotConverged(CalibrationError):
    """The fit ended without a convergence test stopping it (the CLI's exit status 2).

    ``result`` holds the fit (a :class:`incal.CalibrationResult`); pass
    ``accept_degenerate=True`` to :func:`incal.calibrate` to get it without the exception.
    """

    def __init__(self, message: str, result: Optional[Any] = None) -> None:
        super().__init__(message)
        self.result = result


class NotDetermined(CalibrationError):
    """The data determine fewer parameters than the method needs beyond its known gauges
    (the CLI's exit status 2). ``result`` holds the fit; its ``identifiability`` names the
    undetermined directions."""

    def __init__(self, message: str, result: Optional[Any] = None) -> None:
        super().__init__(message)
        self.result = result
