"""Sweep paths (paper 3.1, Eq 3.1): the Lissajous path and general planar paths.

A path gives the relative position (m) of the tolerance centre C_t with respect
to its start-of-search position, as a function of time (s).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError

__all__ = ["LissajousPath", "SampledPath"]


@dataclass(frozen=True)
class LissajousPath:
    """x = x0 + A sin(ωt), y = y0 + B sin(kωt + θ) (Eq 3.1).

    ``a_m``, ``b_m`` amplitudes (m, ≥ 0); ``omega_rad_s`` x frequency ω (rad/s, > 0);
    ``k`` frequency ratio (> 0); ``theta_rad`` phase θ (rad); ``x0_m``, ``y0_m`` centre.
    """

    a_m: float
    b_m: float
    omega_rad_s: float
    k: float
    theta_rad: float = 0.0
    x0_m: float = 0.0
    y0_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "a_m", _v.nonnegative("a_m", self.a_m))
        object.__setattr__(self, "b_m", _v.nonnegative("b_m", self.b_m))
        object.__setattr__(self, "omega_rad_s", _v.positive("omega_rad_s", self.omega_rad_s))
        object.__setattr__(self, "k", _v.positive("k", self.k))
        object.__setattr__(self, "theta_rad", _v.finite("theta_rad", self.theta_rad))
        object.__setattr__(self, "x0_m", _v.finite("x0_m", self.x0_m))
        object.__setattr__(self, "y0_m", _v.finite("y0_m", self.y0_m))

    def position(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t_s, dtype=float)
        w = self.omega_rad_s
        return (self.x0_m + self.a_m * np.sin(w * t),
                self.y0_m + self.b_m * np.sin(self.k * w * t + self.theta_rad))

    def velocity(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t_s, dtype=float)
        w = self.omega_rad_s
        return (self.a_m * w * np.cos(w * t),
                self.b_m * self.k * w * np.cos(self.k * w * t + self.theta_rad))

    @property
    def max_lateral_speed_m_s(self) -> float:
        """Eq 3.5 (an upper bound on the speed; reached when both cosines are ±1 together)."""
        return self.omega_rad_s * math.hypot(self.a_m, self.k * self.b_m)

    def with_omega(self, omega_rad_s: float) -> LissajousPath:
        return LissajousPath(self.a_m, self.b_m, omega_rad_s, self.k, self.theta_rad,
                             self.x0_m, self.y0_m)


@dataclass(frozen=True)
class SampledPath:
    """A general planar path given as a polyline: strictly increasing times ``t_s`` (s)
    and positions ``x_m``, ``y_m`` (m); linear between samples.

    Use :meth:`from_function` to sample any callable ``f(t) -> (x, y)`` finely.
    """

    t_s: np.ndarray = field(repr=False)
    x_m: np.ndarray = field(repr=False)
    y_m: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        t = _v.finite_array("t_s", self.t_s).ravel()
        x = _v.finite_array("x_m", self.x_m).ravel()
        y = _v.finite_array("y_m", self.y_m).ravel()
        if not (t.size == x.size == y.size) or t.size < 2:
            raise ParameterError("t_s, x_m and y_m must have the same length >= 2")
        if np.any(np.diff(t) <= 0):
            raise ParameterError("t_s must be strictly increasing")
        for name, arr in (("t_s", t), ("x_m", x), ("y_m", y)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def from_function(
        cls,
        f: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        t_end_s: float,
        dt_s: float,
    ) -> SampledPath:
        t_end = _v.positive("t_end_s", t_end_s)
        dt = _v.positive("dt_s", dt_s)
        n = int(math.ceil(t_end / dt)) + 1
        if n > 50_000_000:
            raise ParameterError(f"dt_s = {dt:g} s gives {n} samples; must give <= 5e7")
        t = np.linspace(0.0, t_end, n)
        x, y = f(t)
        return cls(t, np.asarray(x, float), np.asarray(y, float))

    def position(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t_s, dtype=float)
        return np.interp(t, self.t_s, self.x_m), np.interp(t, self.t_s, self.y_m)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])
