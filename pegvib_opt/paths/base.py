"""The path protocol shared by chapters 3 and 4, the search scene, Optuna parameter
specs, and the tabulated trajectory every non-analytic family builds.

A *path* gives the position (m) of the tolerance centre relative to its start
(the nominal hole position C_t) at time t (s), with velocity and acceleration;
``sampled()`` gives a :class:`~pegvib_opt.path.SampledPath` for the exact
first-hit field of :mod:`pegvib_opt.search.coverage`; ``chord_error_m(dt)`` bounds
how far the sampled polyline can be from the path at any time, so a caller can
keep a guaranteed bracket. The bench (:mod:`pegvib_opt.engagement`) needs only
``position(t)`` and ``velocity(t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from .limits import DEFAULT_TRIAL_S, RobotLimits
from .trajectories import SampledPath

__all__ = ["Path", "ParamSpec", "Scene", "TabulatedPath", "SAMPLE_BUDGET", "check_budget"]

#: Largest number of samples any path may be asked for (sampling, tables): a request
#: above it is refused instead of running for minutes or exhausting memory.
SAMPLE_BUDGET = 2_000_000


def check_budget(n: int, what: str) -> int:
    if n > SAMPLE_BUDGET:
        raise ParameterError(f"{what} needs {n} samples; must need <= {SAMPLE_BUDGET} "
                             "(coarser dt_s or shorter t_max_s)")
    return n


@runtime_checkable
class Path(Protocol):
    """What every search path offers (arrays in m, m/s, m/s²; t array in s)."""

    family: str
    duration_s: float  # end of the designed motion (inf for periodic paths)
    starts_from_rest: bool

    def position(self, t_s): ...

    def velocity(self, t_s): ...

    def acceleration(self, t_s): ...

    def sampled(self, t_end_s: float | None = None, dt_s: float | None = None) -> SampledPath: ...

    def chord_error_m(self, dt_s: float) -> float: ...

    def describe(self) -> dict: ...


@dataclass(frozen=True)
class ParamSpec:
    """One tunable parameter: ``name`` (SI, as the family's constructor takes it),
    range [low, high], ``log`` scale, or ``choices`` for a categorical one."""

    name: str
    low: float = 0.0
    high: float = 1.0
    log: bool = False
    choices: tuple = ()

    def suggest(self, trial):
        if self.choices:
            return trial.suggest_categorical(self.name, list(self.choices))
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)


@dataclass(frozen=True)
class Scene:
    """What a path is designed for: the uncertainty box U, the tolerance box T, the
    robot limits, and ``trial_s`` the length of the trial (s) over which a path must
    meet them (a periodic path is checked, and designed, over [0, trial_s]).
    ``eroded_bounds_m`` is the box of path centres that puts T's
    edges on U's (U shrunk by T/2 each side; a side where T ⊇ U collapses to 0)."""

    uncertainty: Uncertainty
    tolerance: ToleranceBox
    limits: RobotLimits = field(default_factory=RobotLimits)
    trial_s: float = DEFAULT_TRIAL_S

    def __post_init__(self) -> None:
        object.__setattr__(self, "trial_s", _v.positive("trial_s", self.trial_s))
        if not isinstance(self.uncertainty, Uncertainty):
            raise ParameterError("uncertainty must be an Uncertainty")
        if not isinstance(self.tolerance, ToleranceBox):
            raise ParameterError("tolerance must be a ToleranceBox")
        if not isinstance(self.limits, RobotLimits):
            raise ParameterError("limits must be a RobotLimits")

    @property
    def eroded_bounds_m(self) -> tuple[float, float, float, float]:
        x0, x1, y0, y1 = self.uncertainty.bounds_m
        hx, hy = self.tolerance.tx_m / 2.0, self.tolerance.ty_m / 2.0
        ex0, ex1 = min(x0 + hx, 0.0), max(x1 - hx, 0.0)
        ey0, ey1 = min(y0 + hy, 0.0), max(y1 - hy, 0.0)
        return ex0, ex1, ey0, ey1

    def footprint_width_m(self, direction_rad: float) -> float:
        """Width of T across a motion along ``direction_rad``: Tx|sin ψ| + Ty|cos ψ|."""
        return (self.tolerance.tx_m * abs(math.sin(direction_rad))
                + self.tolerance.ty_m * abs(math.cos(direction_rad)))


class TabulatedPath:
    """A trajectory given on a dense, strictly increasing time grid with position,
    velocity, acceleration (and optionally jerk) at each node; between nodes the
    position is the cubic Hermite interpolant of (x, v), velocity and acceleration
    are linear, and the jerk is the derivative of that acceleration (constant on each
    interval; a ``jerk`` argument is ignored in its favour, so every limit is
    measured on the path itself). After ``duration_s`` the path runs back along itself (t ↦ 2T − t,
    a time reflection: continuous position, velocity and acceleration when the path
    ends at rest, as every built family does), so a search continues until t_max.
    """

    starts_from_rest = True

    def __init__(self, family: str, params: dict, t, x, y, vx, vy, ax, ay, jerk=None,
                 *, accel_bound_m_s2: float | None = None) -> None:
        t = _v.finite_array("t_s", t)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or t[0] != 0.0:
            raise ParameterError("t_s must be a strictly increasing array starting at 0")
        self.family = family
        self.params = dict(params)
        self._t = t
        self._x = np.asarray(x, float)
        self._y = np.asarray(y, float)
        self._vx = np.asarray(vx, float)
        self._vy = np.asarray(vy, float)
        self._ax = np.asarray(ax, float)
        self._ay = np.asarray(ay, float)
        dt = np.diff(t)
        jx = np.append(np.diff(self._ax) / dt, 0.0)  # on each node's following interval
        jy = np.append(np.diff(self._ay) / dt, 0.0)
        self._jerk = (jx, jy)
        self.duration_s = float(t[-1])
        acc = float(np.max(np.hypot(self._ax, self._ay)))
        self._acc_bound = acc if accel_bound_m_s2 is None else max(acc, accel_bound_m_s2)

    # ------------------------------------------------------------------ evaluation
    def _fold(self, t_s):
        """Map t to the forward time and the direction sign (ping-pong after the end)."""
        t = np.asarray(t_s, dtype=float)
        T = self.duration_s
        m = np.mod(t, 2.0 * T)
        back = m > T
        tau = np.where(back, 2.0 * T - m, m)
        tau = np.where(t <= T, np.clip(t, 0.0, T), tau)
        sign = np.where((t > T) & back, -1.0, 1.0)
        return tau, sign

    def _locate(self, tau):
        i = np.clip(np.searchsorted(self._t, tau, side="right") - 1, 0, self._t.size - 2)
        h = self._t[i + 1] - self._t[i]
        return i, h, (tau - self._t[i]) / h

    def position(self, t_s):
        t = np.asarray(t_s, dtype=float)
        if t.ndim == 1 and t.size > 64:  # compiled, the same arithmetic (tested equal)
            from ._tab_kernel import hermite_eval

            return hermite_eval(self._t, self._x, self._y, self._vx, self._vy,
                                self.duration_s, np.ascontiguousarray(t))
        tau, _ = self._fold(t_s)
        i, h, u = self._locate(tau)
        h00 = (1 + 2 * u) * (1 - u) ** 2
        h10 = u * (1 - u) ** 2
        h01 = u * u * (3 - 2 * u)
        h11 = u * u * (u - 1)
        x = h00 * self._x[i] + h10 * h * self._vx[i] + h01 * self._x[i + 1] + h11 * h * self._vx[i + 1]
        y = h00 * self._y[i] + h10 * h * self._vy[i] + h01 * self._y[i + 1] + h11 * h * self._vy[i + 1]
        return x, y

    def _lin(self, a, b, t_s, odd: bool):
        t = np.asarray(t_s, dtype=float)
        if t.ndim == 1 and t.size > 64:  # compiled, the same arithmetic (tested equal)
            from ._tab_kernel import lin_eval

            return lin_eval(self._t, a, b, self.duration_s, np.ascontiguousarray(t), odd)
        tau, sign = self._fold(t_s)
        i, _, u = self._locate(tau)
        va = a[i] + u * (a[i + 1] - a[i])
        vb = b[i] + u * (b[i + 1] - b[i])
        if odd:
            va, vb = va * sign, vb * sign
        return va, vb

    def velocity(self, t_s):
        return self._lin(self._vx, self._vy, t_s, odd=True)

    def acceleration(self, t_s):
        return self._lin(self._ax, self._ay, t_s, odd=False)

    has_jerk = True

    def jerk(self, t_s):
        """d/dt of :meth:`acceleration`: piecewise constant (the following interval's
        value at a node; odd under the time reflection)."""
        tau, sign = self._fold(t_s)
        i, _, _ = self._locate(tau)
        # on a backward pass the interval that follows t is the one before tau
        back = sign < 0
        i = np.where(back & (tau == self._t[np.minimum(i, self._t.size - 1)]) & (i > 0),
                     i - 1, i)
        return self._jerk[0][i] * sign, self._jerk[1][i] * sign

    def breakpoints(self, t_end_s: float) -> np.ndarray:
        """Every node time in [0, t_end_s] of the path run back and forth (where its
        velocity, acceleration and jerk change law): the exact maxima of the piecewise
        linear speed and acceleration vectors' norms lie among them."""
        T = self.duration_s
        n_pass = int(math.ceil(t_end_s / T))
        check_budget(n_pass * self._t.size, "the path's breakpoints")
        parts = [k * T + (self._t if k % 2 == 0 else T - self._t[::-1])
                 for k in range(n_pass)]
        out = np.concatenate(parts) if parts else np.zeros(1)
        return out[out <= t_end_s]

    # --------------------------------------------------------------------- sampling
    def default_dt_s(self) -> float:
        """Sampling step for the first-hit field: ≤ 2 ms, ≥ duration/20000."""
        return max(min(2e-3, self.duration_s / 500.0), self.duration_s / 20000.0)

    def sampled(self, t_end_s: float | None = None, dt_s: float | None = None) -> SampledPath:
        """The path as a polyline over [0, t_end_s] (default: its duration)."""
        t_end = self.duration_s if t_end_s is None else _v.positive("t_end_s", t_end_s)
        dt = self.default_dt_s() if dt_s is None else _v.positive("dt_s", dt_s)
        n = check_budget(int(math.ceil(t_end / dt)) + 1, f"sampling {t_end:g} s at dt {dt:g} s")
        t = np.linspace(0.0, t_end, max(n, 2))
        x, y = self.position(t)
        return SampledPath(t, x, y)

    def chord_error_m(self, dt_s: float) -> float:
        """Bound on |c(t) − polyline(t)| for samples dt apart: max|c̈| dt²/8."""
        return self._acc_bound * dt_s * dt_s / 8.0

    @property
    def length_m(self) -> float:
        s = np.hypot(self._vx, self._vy)
        return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(self._t)))

    @property
    def peak_speed_m_s(self) -> float:
        return float(np.max(np.hypot(self._vx, self._vy)))

    def nodes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The forward pass as (t, x, y) node arrays (for drawing)."""
        return self._t, self._x, self._y

    def describe(self) -> dict:
        return {"family": self.family, **self.params, "duration_s": self.duration_s,
                "length_mm": self.length_m * 1e3, "peak_speed_mm_s": self.peak_speed_m_s * 1e3,
                "starts_from_rest": self.starts_from_rest}
