"""Robot limits every search path is held to (one frozen object), and the check that
refuses a path that violates them, naming the limit and the amount.

The limits and where they come from
-----------------------------------
``max_speed_m_s``, ``max_accel_m_s2``, ``max_jerk_m_s3`` (``None`` = not limited):
the robot's (or x-y table's) lateral limits, magnitudes of the planar vectors.

``stop_delay_s`` t_d, ``capture_diameter_m`` D = 2(w + cR) (the tolerance circle
T1 of paper 3.6) — **Eq 3.7 generalised.** The paper requires that the motion
during the stop delay stay within D, and bounds that motion by the largest
Lissajous speed, t_d ω √(A² + (kB)²) ≤ D. For any path c(t) the motion after a
stop command at t is the arc length s(t + t_d) − s(t) = ∫_t^{t+t_d} |ċ| dt
(the bench's stop takes effect t_d later and is then immediate), so the general
condition is

    max_t ∫_t^{t+t_d} |ċ(τ)| dτ ≤ D.                                   (3.7')

Since |ċ| ≤ v_peak, v_peak t_d ≤ D is sufficient; for the Lissajous path
v_peak ≤ ω √(A² + (kB)²) (Eq 3.5), which gives back Eq 3.7. The check uses the
windowed arc length (3.7') of the path's actual speed, and reports
``delay_speed_limit_m_s`` = D / t_d, the constant-speed form.

``insertion_speed_m_s`` v_i and ``chamfer`` (a :class:`~pegvib_opt.geometry.Chamfer`;
α = its angle from the part face, atan(h/w)) — **Eq 3.9 generalised.**
The peg must not escape up the chamfer: v_t = v_i sin α − v_l cos α ≥ 0 with v_l
the lateral speed (Eq 3.8 as corrected in PAPER-GUIDE.md), i.e. |ċ(t)| ≤ v_i tan α
at every t. For the Lissajous path |ċ| ≤ ω √(A² + (kB)²) gives back Eq 3.9; here
the path's actual peak speed max_t |ċ(t)| is used.

``stop_rule = "capture"`` (ours, stricter; the paper's rule is ``"paper"``). Eq 3.7
bounds the travel during the stop by the whole diameter D, which only keeps the peg
in T1 if it entered at one edge and moves along a diameter: at v = D/t_d every
detected entry overshoots (the bench shows it). For *axis-aligned straight* motion
every offset the chapter-3 criterion counts as hit lies within T/2 of the path
(T = D/√2, the side of T2 inscribed in T1), where T1's chord is at least
2√(R² − T²/4) = T; detection comes up to one sample 1/f_s after entry and the stop
t_d after that, so

    max_t ∫_t^{t + t_d + 1/f_s} |ċ| dτ ≤ D/√2.                           (3.7'')

That premise fails in every other direction (:mod:`.capture`): off the axes a pass
can graze a box corner that lies on T1 and leave T1 at once, so the shortest chord
ahead of a hit is 0 (Eq 3.7‴). So (3.7'') is kept as the
"capture" rule's travel limit (a necessary condition, the constant-speed design
rule), and every search figure carries the exact share of first hits whose stop
lands in T1 (``capture_fraction``, :func:`~pegvib_opt.paths.capture.stop_inside`,
the same rule as the bench's stop).

``stop_rule = "capture_strict"``: every hit captured, whatever the direction, as a
limit of the path alone (sufficient; Eq 3.7‴). A hit at t is an offset p whose box
T2 the path is just entering, i.e. q = c(t) − p lies on a face of the box the
velocity ċ(t) points into; the table stops at c(t + W), W = t_d + 1/f_s, so with
Δ = c(t + W) − c(t) every such hit is captured iff

    max_{k ∈ corners of the entering faces} |k + Δ| ≤ R = D/2            (3.7‴)

(|q + Δ| is convex along a face, so its maximum is at a corner). For a straight move
along ψ this is |Δ| ≤ L(ψ): only axis-aligned straight motion meets it. It counts every
entering offset as a possible first hit, so it also refuses turns into
already-searched ground: strict.

``sensor_rate_hz`` f_s (our rule, not the paper's): between two force samples the
table moves at most a quarter of D, |ċ| ≤ f_s D / 4. A straight pass whose closest
approach to the hole centre is within √15/4 ≈ 0.97 of the capture radius crosses
the capture circle on a chord ≥ D/4, so at least one sample falls inside it.

A path is refused (:class:`LimitViolation`, a ``ParameterError``) when any check
fails by more than a relative 1e-6; the message names every violated limit with
its value, the path's value and the excess.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import Chamfer, PegHole

__all__ = ["RobotLimits", "LimitReport", "LimitViolation"]

_REL_TOL = 1e-6

#: The stop rules (see the module docstring).
STOP_RULES = ("paper", "capture", "capture_strict")


class LimitViolation(ParameterError):
    """A path exceeds a robot limit; the message names the limit and the amount."""


@dataclass(frozen=True)
class RobotLimits:
    """Lateral motion limits and the search physics of one robot/cell (SI).

    Defaults: the paper's bench (t_d = 0.19 s, 25 Hz sensor, T1 = 4.5 mm from
    Table 3.1, v_i = 50 mm/s, α = 45°) and an x-y table of 0.1 m/s, 0.5 m/s²,
    10 m/s³ (our assumption; the paper states none).
    """

    max_speed_m_s: float = 0.1
    max_accel_m_s2: float = 0.5
    max_jerk_m_s3: float | None = 10.0
    stop_delay_s: float = 0.19
    sensor_rate_hz: float = 25.0
    capture_diameter_m: float = 4.5e-3
    insertion_speed_m_s: float = 0.05
    chamfer: Chamfer = field(default_factory=lambda: PegHole().chamfer)
    stop_rule: str = "paper"
    name: str = "paper bench"

    def __post_init__(self) -> None:
        for f in ("max_speed_m_s", "max_accel_m_s2", "stop_delay_s", "sensor_rate_hz",
                  "capture_diameter_m", "insertion_speed_m_s"):
            object.__setattr__(self, f, _v.positive(f, getattr(self, f)))
        if self.max_jerk_m_s3 is not None:
            object.__setattr__(self, "max_jerk_m_s3",
                               _v.positive("max_jerk_m_s3", self.max_jerk_m_s3))
        if not isinstance(self.chamfer, Chamfer):
            raise ParameterError(f"chamfer must be a Chamfer (got {self.chamfer!r})")
        if self.stop_rule not in STOP_RULES:
            raise ParameterError(f"stop_rule must be one of {STOP_RULES} "
                                 f"(got {self.stop_rule!r})")
        if not isinstance(self.name, str):
            raise ParameterError(f"name must be a string (got {self.name!r})")

    @classmethod
    def from_peg_hole(cls, peg_hole: PegHole | None = None, **kw) -> RobotLimits:
        """Limits with the capture circle and chamfer angle of ``peg_hole`` (Table 3.1)."""
        ph = peg_hole or PegHole()
        kw.setdefault("capture_diameter_m", ph.tolerance_circle_diameter_m)
        kw.setdefault("chamfer", ph.chamfer)
        return cls(**kw)

    @classmethod
    def from_mm(cls, **kw) -> RobotLimits:
        """Build from mm-based keys (``max_speed_mm_s``, ``max_accel_mm_s2``,
        ``max_jerk_mm_s3``, ``capture_diameter_mm``, ``insertion_speed_mm_s``,
        ``chamfer_width_mm`` with ``chamfer_height_mm``); other keys pass through."""
        conv = {"max_speed_mm_s": ("max_speed_m_s", 1e-3),
                "max_accel_mm_s2": ("max_accel_m_s2", 1e-3),
                "max_jerk_mm_s3": ("max_jerk_m_s3", 1e-3),
                "capture_diameter_mm": ("capture_diameter_m", 1e-3),
                "insertion_speed_mm_s": ("insertion_speed_m_s", 1e-3)}
        out = {}
        if "chamfer_width_mm" in kw or "chamfer_height_mm" in kw:
            kw = dict(kw)
            out["chamfer"] = Chamfer.from_mm(kw.pop("chamfer_width_mm", 2.2),
                                             kw.pop("chamfer_height_mm", 2.2))
        for k, v in kw.items():
            if k in conv:
                name, f = conv[k]
                out[name] = None if v is None else _v.finite(k, v) * f
            else:
                out[k] = v
        return cls(**out)

    # ----------------------------------------------------------- derived speed limits
    @property
    def stop_window_s(self) -> float:
        """The window of Eq 3.7': t_d (paper rule) or t_d + 1/f_s (capture rule)."""
        if self.stop_rule != "paper":
            return self.stop_delay_s + 1.0 / self.sensor_rate_hz
        return self.stop_delay_s

    @property
    def stop_travel_limit_m(self) -> float:
        """Largest travel allowed in the window: D (paper rule) or D/√2 (capture rule)."""
        if self.stop_rule != "paper":
            return self.capture_diameter_m / math.sqrt(2.0)
        return self.capture_diameter_m

    @property
    def stop_limit_name(self) -> str:
        if self.stop_rule == "capture_strict":
            return "stop delay, capture: every hit stops inside T1 (Eq 3.7‴)"
        return ("stop delay, capture (Eq 3.7'')" if self.stop_rule == "capture"
                else "stop delay (Eq 3.7')")

    @property
    def delay_speed_limit_m_s(self) -> float:
        """Eq 3.7 in its constant-speed form: D / t_d (the paper's, with v = ω√(A²+(kB)²)),
        or (D/√2)/(t_d + 1/f_s) under the capture rule."""
        return self.stop_travel_limit_m / self.stop_window_s

    @property
    def chamfer_speed_limit_m_s(self) -> float:
        """v_i tan α (α from the part face): Eq 3.9 for the path's actual lateral speed."""
        return self.chamfer.escape_speed_limit_m_s(self.insertion_speed_m_s)

    @property
    def sensor_speed_limit_m_s(self) -> float:
        """f_s D / 4 (our sensor-rate rule, see the module docstring)."""
        return self.sensor_rate_hz * self.capture_diameter_m / 4.0

    @property
    def speed_limits_m_s(self) -> dict[str, float]:
        return {"max_speed_m_s": self.max_speed_m_s,
                f"{self.stop_limit_name}, constant speed": self.delay_speed_limit_m_s,
                "chamfer escape (Eq 3.9')": self.chamfer_speed_limit_m_s,
                "sensor rate": self.sensor_speed_limit_m_s}

    @property
    def design_speed_m_s(self) -> float:
        """The largest constant speed that meets every speed limit (paths plan at this or below)."""
        return min(self.speed_limits_m_s.values())

    @property
    def binding_speed_limit(self) -> str:
        lim = self.speed_limits_m_s
        return min(lim, key=lim.get)

    def cruise_speed(self, speed_m_s: float | None, name: str = "speed_m_s") -> float:
        """``speed_m_s`` checked against every speed limit (``None``: the design speed);
        above one it is refused with the limit and the amount."""
        vmax = self.design_speed_m_s
        if speed_m_s is None:
            return vmax
        v = _v.positive(name, speed_m_s)
        if v > vmax * (1.0 + _REL_TOL):
            raise LimitViolation(f"{name} = {v:.6g} m/s exceeds the limit "
                                 f"{self.binding_speed_limit} = {vmax:.6g} m/s by "
                                 f"{v - vmax:.3g} m/s ({v / vmax - 1.0:.1%})")
        return v

    def to_dict(self) -> dict[str, float | str | None]:
        return {"limits": self.name, "max_speed_mm_s": self.max_speed_m_s * 1e3,
                "max_accel_mm_s2": self.max_accel_m_s2 * 1e3,
                "max_jerk_mm_s3": None if self.max_jerk_m_s3 is None else self.max_jerk_m_s3 * 1e3,
                "stop_delay_s": self.stop_delay_s, "sensor_rate_hz": self.sensor_rate_hz,
                "capture_diameter_mm": self.capture_diameter_m * 1e3,
                "insertion_speed_mm_s": self.insertion_speed_m_s * 1e3,
                **self.chamfer.to_dict(),
                "stop_rule": self.stop_rule,
                "design_speed_mm_s": self.design_speed_m_s * 1e3,
                "binding_speed_limit": self.binding_speed_limit}

    # ------------------------------------------------------------------------ checks
    def report(self, path, *, t_end_s: float | None = None, dt_s: float | None = None) -> LimitReport:
        """Measure ``path`` (velocity(t), acceleration(t) and jerk(t)) against every limit
        over the whole trial [0, ``t_end_s``] (default: :data:`DEFAULT_TRIAL_S`, or the
        duration plus one stop window for a path that ends).

        The same rule for every family: speed |ċ|, acceleration |c̈|, jerk |c⃛| and the
        windowed travel ∫_t^{t+W}|ċ| (Eq 3.7'/3.7'') on a grid of step ``dt_s``
        (default min(1 ms, t_d/50)) joined with the path's own breakpoints
        (``path.breakpoints``: a tabulated path's nodes, where its piecewise-linear
        velocity and acceleration — whose norms are convex between nodes — peak, and
        where its piecewise-constant jerk changes); then the largest local maxima are
        refined on a grid 40× finer (analytic paths) and the windows by 256-point
        Gauss–Legendre quadrature. Each peak is reported with the time it occurs."""
        horizon = _horizon(path, t_end_s, self.stop_window_s)
        t_end = horizon
        d = getattr(path, "duration_s", math.inf)
        if getattr(path, "breakpoints", None) is not None and math.isfinite(d):
            # run back and forth, the path repeats with period 2d: every window of the
            # trial is one that starts in [0, 2d]
            t_end = min(horizon, 2.0 * d + self.stop_window_s)
        dt = dt_s if dt_s is not None else min(1e-3, self.stop_delay_s / 50.0)
        dt = _v.positive("dt_s", dt)
        n = int(math.ceil(t_end / dt)) + 1
        if n > 4_000_000:
            raise ParameterError(f"limit check over {t_end:g} s at dt {dt:g} s needs {n} "
                                 "samples; must need <= 4e6")
        t = np.linspace(0.0, t_end, n)
        bp = getattr(path, "breakpoints", None)
        if bp is not None:
            t = np.union1d(t, bp(t_end))
        speed_f = lambda tt: np.hypot(*path.velocity(tt))  # noqa: E731
        acc_f = lambda tt: np.hypot(*path.acceleration(tt))  # noqa: E731
        speed = speed_f(t)
        peaks = {"speed": _refine(speed_f, t, speed, dt, t_end, bp is None),
                 "accel": _refine(acc_f, t, acc_f(t), dt, t_end, bp is None)}
        if self.max_jerk_m_s3 is not None or getattr(path, "has_jerk", False):
            if not getattr(path, "has_jerk", False):
                raise ParameterError(f"the {getattr(path, 'family', type(path).__name__)} "
                                     "path does not define jerk, so the jerk limit cannot "
                                     "be checked")
            jerk_f = lambda tt: np.hypot(*path.jerk(tt))  # noqa: E731
            peaks["jerk"] = _refine(jerk_f, t, jerk_f(t), dt, t_end, bp is None)
        else:
            peaks["jerk"] = (None, None)
        peaks["window"] = _window(speed_f, t, speed, self.stop_window_s, t_end)
        stop = None
        if self.stop_rule == "capture_strict":
            peaks["capture"] = _capture(path, t, self.stop_window_s, t_end,
                                        self.capture_diameter_m)
            stop = peaks["capture"][0]
        return LimitReport(self, peaks["speed"][0], peaks["accel"][0], peaks["window"][0],
                           peaks["jerk"][0], horizon, times={k: v[1] for k, v in peaks.items()},
                           stop_distance_m=stop)

    def check(self, path, **kw) -> LimitReport:
        """:meth:`report`, raising :class:`LimitViolation` if any limit is exceeded."""
        rep = self.report(path, **kw)
        bad = rep.violations()
        if bad:
            raise LimitViolation(f"path ({getattr(path, 'family', type(path).__name__)}) "
                                 "violates the robot limits: " + "; ".join(bad))
        return rep


#: Trial length (s) a limit check covers when none is given and the path does not end.
DEFAULT_TRIAL_S = 60.0


def _horizon(path, t_end_s, window_s: float) -> float:
    if t_end_s is not None:
        return _v.positive("t_end_s", t_end_s)
    d = getattr(path, "duration_s", math.inf)
    if math.isfinite(d):
        return float(d) + window_s  # the turn-round at the end is inside the trial too
    return DEFAULT_TRIAL_S


def _top_maxima(vals: np.ndarray, k: int) -> np.ndarray:
    """Indices of the ``k`` largest local maxima of ``vals`` (ends included)."""
    if vals.size < 3:
        return np.array([int(np.argmax(vals))])
    inner = (vals[1:-1] >= vals[:-2]) & (vals[1:-1] >= vals[2:])
    idx = np.concatenate(([0], np.nonzero(inner)[0] + 1, [vals.size - 1]))
    order = np.argsort(vals[idx])[::-1][:k]
    return idx[order]


def _refine(f, t, vals, dt, t_end, refine: bool, k: int = 12) -> tuple[float, float]:
    """(peak, time) of f over [0, t_end]: the grid's maximum, and for an analytic path
    each of the ``k`` largest local maxima re-evaluated on a 40× finer local grid."""
    i = int(np.argmax(vals))
    best, at = float(vals[i]), float(t[i])
    if refine:
        for j in _top_maxima(vals, k):
            tt = np.clip(np.linspace(t[j] - dt, t[j] + dt, 81), 0.0, t_end)
            v = f(tt)
            m = int(np.argmax(v))
            if v[m] > best:
                best, at = float(v[m]), float(tt[m])
    return best, at


@functools.cache
def _gauss_legendre() -> tuple[np.ndarray, np.ndarray]:
    """The 256-point Gauss-Legendre rule, computed on first use (an eigenvalue problem:
    not paid by importing this module)."""
    return np.polynomial.legendre.leggauss(256)


def _capture(path, t, w, t_end, diameter_m) -> tuple[float, float]:
    """(worst distance from the hole of the stop after any box hit, the hit's time):
    Eq 3.7‴ on the grid's window starts, the worst windows refined 40× finer."""
    half = diameter_m / math.sqrt(2.0) / 2.0

    def worst(tt):
        x0, y0 = path.position(tt)
        x1, y1 = path.position(tt + w)
        dx, dy = np.asarray(x1) - x0, np.asarray(y1) - y0
        vx, vy = path.velocity(tt)
        vx, vy = np.asarray(vx, float), np.asarray(vy, float)
        sp = np.hypot(vx, vy)
        still = sp <= 1e-9 * max(float(np.max(sp)), 1e-300)
        # at rest the motion's direction is that of the coming displacement
        vx, vy = np.where(still, dx, vx), np.where(still, dy, vy)
        norm = np.hypot(vx, vy)
        sx = np.sign(np.where(np.abs(vx) > 1e-12 * norm, vx, 0.0))
        sy = np.sign(np.where(np.abs(vy) > 1e-12 * norm, vy, 0.0))
        best = np.zeros(np.shape(tt))
        for kx, ky, use in ((-sx * half, half, sx != 0), (-sx * half, -half, sx != 0),
                            (half, -sy * half, sy != 0), (-half, -sy * half, sy != 0)):
            d = np.hypot(kx + dx, ky + dy)
            best = np.where(use, np.maximum(best, d), best)
        return best

    starts = t[t <= max(t_end - w, 0.0)]
    if starts.size == 0:
        starts = t[:1]
    vals = worst(starts)
    dt = float(np.max(np.diff(starts))) if starts.size > 1 else 0.0
    return _refine(worst, starts, vals, dt, float(starts[-1]), True)


def _window(speed_f, t, speed, w, t_end, k: int = 12) -> tuple[float, float]:
    """(largest ∫_t^{t+w} |ċ|, its start t) over t ∈ [0, t_end − w] (the whole trial if
    shorter than w): trapezoidal arc length on the grid, the ``k`` best windows (and
    their neighbours) recomputed by Gauss–Legendre quadrature."""
    s = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))))
    if t_end <= w:
        return float(s[-1]), 0.0
    starts = t[t <= t_end - w]
    vals = np.interp(starts + w, t, s) - s[: starts.size]

    def exact(t0: np.ndarray) -> np.ndarray:  # Gauss–Legendre, all starts in one call
        gl_x, gl_w = _gauss_legendre()
        x = t0[:, None] + 0.5 * w * (gl_x[None, :] + 1.0)
        return 0.5 * w * (speed_f(x.ravel()).reshape(x.shape) @ gl_w)

    hi_start = t_end - w
    top = _top_maxima(vals, k)
    lo = starts[np.maximum(top - 1, 0)].astype(float)
    hi = starts[np.minimum(top + 1, starts.size - 1)].astype(float)
    best, at = -math.inf, 0.0
    for _ in range(3):  # zoom: 11 points per candidate, then ±1 step around its best, twice
        cand = np.clip(np.linspace(lo, hi, 11, axis=1), 0.0, hi_start)  # (k, 11)
        vv = exact(cand.ravel()).reshape(cand.shape)
        m = np.argmax(vv, axis=1)
        rows = np.arange(cand.shape[0])
        j = int(np.argmax(vv[rows, m]))
        if vv[j, m[j]] > best:
            best, at = float(vv[j, m[j]]), float(cand[j, m[j]])
        step = (hi - lo) / 10.0
        c = cand[rows, m]
        lo, hi = c - step, c + step
    # the grid's own trapezoid can only over-estimate a convex piece; keep the larger
    i = int(np.argmax(vals))
    if vals[i] > best and not np.isclose(vals[i], best, rtol=1e-9):
        v = float(exact(np.array([float(starts[i])]))[0])
        if v > best:
            best, at = v, float(starts[i])
    return best, at


@dataclass(frozen=True)
class LimitReport:
    """A path's measured peaks against ``limits`` (SI): ``peak_speed_m_s``,
    ``peak_accel_m_s2``, ``stop_travel_m`` (largest arc length in any window t_d,
    Eq 3.7'), ``peak_jerk_m_s3`` (``None`` where the path does not define jerk)."""

    limits: RobotLimits
    peak_speed_m_s: float
    peak_accel_m_s2: float
    stop_travel_m: float
    peak_jerk_m_s3: float | None
    horizon_s: float
    times: dict = field(default_factory=dict, compare=False)
    stop_distance_m: float | None = None

    def margins(self) -> dict[str, tuple[float, float, str]]:
        """name → (path value, limit, unit)."""
        lim = self.limits
        out = {
            "max_speed_m_s": (self.peak_speed_m_s, lim.max_speed_m_s, "m/s"),
            "chamfer escape (Eq 3.9')": (self.peak_speed_m_s, lim.chamfer_speed_limit_m_s, "m/s"),
            "sensor rate": (self.peak_speed_m_s, lim.sensor_speed_limit_m_s, "m/s"),
            lim.stop_limit_name: ((self.stop_travel_m, lim.stop_travel_limit_m, "m")
                                  if self.stop_distance_m is None else
                                  (self.stop_distance_m, lim.capture_diameter_m / 2.0, "m")),
            "max_accel_m_s2": (self.peak_accel_m_s2, lim.max_accel_m_s2, "m/s^2"),
        }
        if lim.max_jerk_m_s3 is not None and self.peak_jerk_m_s3 is not None:
            out["max_jerk_m_s3"] = (self.peak_jerk_m_s3, lim.max_jerk_m_s3, "m/s^3")
        return out

    _TIME_KEY = {"max_speed_m_s": "speed", "chamfer escape (Eq 3.9')": "speed",
                 "sensor rate": "speed", "max_accel_m_s2": "accel", "max_jerk_m_s3": "jerk"}

    def violations(self) -> list[str]:
        """One message per exceeded limit: its name, the path's value, the limit, the
        excess and the time it occurs (a window: the time it starts)."""
        msgs = []
        for name, (val, lim, unit) in self.margins().items():
            if val > lim * (1.0 + _REL_TOL):
                key = self._TIME_KEY.get(name, "capture" if self.stop_distance_m is not None
                                         else "window")
                at = self.times.get(key)
                when = "" if at is None else (
                    f" at t = {at:.4g} s" if key not in ("window", "capture") else
                    f" in the window starting at t = {at:.4g} s" if key == "window" else
                    f" for a hit at t = {at:.4g} s (the stop lands outside T1)")
                msgs.append(f"{name}: {val:.6g} {unit} exceeds the limit {lim:.6g} {unit} "
                            f"by {val - lim:.3g} {unit} ({(val / lim - 1.0):.1%}){when}")
        return msgs

    @property
    def ok(self) -> bool:
        return not self.violations()

    def to_dict(self) -> dict[str, float | None]:
        return {"peak_speed_mm_s": self.peak_speed_m_s * 1e3,
                "peak_accel_mm_s2": self.peak_accel_m_s2 * 1e3,
                "stop_travel_mm": self.stop_travel_m * 1e3,
                "peak_jerk_mm_s3": None if self.peak_jerk_m_s3 is None
                else self.peak_jerk_m_s3 * 1e3,
                "stop_distance_mm": None if self.stop_distance_m is None
                else self.stop_distance_m * 1e3}
