"""Input checks shared by every public function (private helpers).

Each check returns the value as a float (or array) so callers can write
``a = _positive("a_m", a)``. Messages always read
``<name> must be <range> (got <value>)``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from .errors import ParameterError


def _as_float(name: str, value: object) -> float:
    if isinstance(value, (bool, str, bytes)):  # no string-as-number, no bool-as-number
        raise ParameterError(f"{name} must be a real number (got {value!r})")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number (got {value!r})") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be a finite number (got {x})")
    return x


def finite(name: str, value: object) -> float:
    """A finite real number."""
    return _as_float(name, value)


def positive(name: str, value: object) -> float:
    """A finite number > 0."""
    x = _as_float(name, value)
    if not x > 0.0:
        raise ParameterError(f"{name} must be > 0 (got {x})")
    return x


def nonnegative(name: str, value: object) -> float:
    """A finite number >= 0."""
    x = _as_float(name, value)
    if x < 0.0:
        raise ParameterError(f"{name} must be >= 0 (got {x})")
    return x


def in_range(
    name: str,
    value: object,
    lo: float,
    hi: float,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """A finite number in [lo, hi] (ends optionally open)."""
    x = _as_float(name, value)
    ok_lo = x > lo if lo_open else x >= lo
    ok_hi = x < hi if hi_open else x <= hi
    if not (ok_lo and ok_hi):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        u = f" {unit}" if unit else ""
        raise ParameterError(f"{name} must be in {lb}{lo:g}, {hi:g}{rb}{u} (got {x:g})")
    return x


def positive_int(name: str, value: object) -> int:
    """An integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} must be an integer >= 1 (got {value!r})")
    if value < 1:
        raise ParameterError(f"{name} must be an integer >= 1 (got {value})")
    return int(value)


def finite_array(name: str, values: Iterable[float] | np.ndarray) -> np.ndarray:
    """A float array with no NaN or inf."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of real numbers") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must contain only finite numbers (found NaN or inf)")
    return arr


def positive_array(name: str, values: Iterable[float] | np.ndarray) -> np.ndarray:
    """A float array whose entries are all finite and > 0."""
    arr = finite_array(name, values)
    if np.any(arr <= 0):
        raise ParameterError(f"{name} must contain only values > 0 (min {arr.min():g})")
    return arr

NAME_RULE = "[A-Za-z0-9_-]{1,64}"
"""The rule every name a study file gives (map, scenario, limits table...) must match:
such names become parts of file names, so no separator, dot, space or control
character can reach the file system from a study file."""


def check_name(what: str, name: Any) -> str:
    """``name`` when it matches :data:`NAME_RULE`, else a ParameterError naming ``what``."""
    import re

    if not isinstance(name, str) or not re.fullmatch(NAME_RULE, name):
        r = repr(name)
        r = r if len(r) <= 70 else r[:67] + "..."
        raise ParameterError(f"{what} must be a name matching {NAME_RULE} (got {r})")
    return name


def grid_points(start: float, stop: float, step: float) -> int:
    """Points of the inclusive grid ``start, start + step, ... <= stop`` (step > 0), without
    an overflow for any finite input: a span too large to count (an infinite quotient, or
    more than 10**15 points) counts as 10**15, far above every work budget."""
    q = (stop - start) / step
    if not math.isfinite(q) or q > 1e15:
        return 10**15
    return int(math.floor(q + 1e-9)) + 1
