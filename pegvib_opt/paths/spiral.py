"""Archimedean spiral search from the nominal position outwards: r = b φ with
b = pitch/(2π), rotated by ``start_angle_rad``, counter-clockwise.

Geometry. Arc length s(φ) = (b/2)(φ√(1+φ²) + asinh φ); curvature
κ(φ) = (2 + φ²) / (b (1 + φ²)^{3/2}) (2/b at the centre, ≈ 1/r far out). The
spiral ends at the radius of the farthest corner of the eroded box E (U shrunk by
T/2) plus ``overshoot`` pitches, so U's corners are reached.

Why a pitch wider than the footprint is refused: neighbouring turns are one pitch
apart radially, and T (an axis-aligned Tx × Ty box) is only min(Tx, Ty) wide across
a turn running along an axis, so a wider pitch leaves an uncovered ring there.

Timing (two modes, both from rest to rest). The speed cap along s is
v_cap(s) = min(v_target(s), √(a_c / κ(s))) with a_c = 0.8 a_max for the centripetal
part; v_target = ``speed_m_s`` for ``mode="linear"`` (constant linear speed) or
v·√(1+φ²)/√(1+φ_end²) for ``mode="angular"`` (constant angular speed
Ω = v / (b√(1+φ_end²)), reaching ``speed_m_s`` at the end). The speed profile is
the time-optimal one for this scalar problem (the classical forward/backward
pass of time-optimal path parameterisation): v_{j+1}² ≤ v_j² + 2 a_t Δs forward
from rest, the same backward to rest, a_t = 0.6 a_max, so the total acceleration
√(a_t² + (v²κ)²) ≤ a_max. Between nodes the tangential acceleration is constant,
so Δt = 2Δs/(v_j + v_{j+1}) is exact. (ruckig and toppra bound each axis, not
the planar magnitude, so they do not fit this path.) The jerk limit is then met
exactly by a sliding mean of the whole trajectory over τ = 2 max|c̈| / j_max
(:func:`jerk_filter`), which cannot raise the speed, the acceleration or the
windowed travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .._jit import njit
from ..errors import ParameterError
from .base import ParamSpec, Scene, TabulatedPath, check_budget

__all__ = ["SpiralDesign", "spiral_arc_length", "spiral_curvature"]


def spiral_arc_length(phi: np.ndarray, b: float) -> np.ndarray:
    """s(φ) of r = bφ (m)."""
    phi = np.asarray(phi, float)
    return 0.5 * b * (phi * np.sqrt(1.0 + phi * phi) + np.arcsinh(phi))


def spiral_curvature(phi: np.ndarray, b: float) -> np.ndarray:
    """κ(φ) of r = bφ (1/m)."""
    phi = np.asarray(phi, float)
    return (2.0 + phi * phi) / (b * (1.0 + phi * phi) ** 1.5)


@dataclass(frozen=True)
class SpiralDesign:
    """Spiral parameters: ``pitch_m`` (0 < p ≤ min(Tx, Ty)), ``speed_m_s`` (≤ the
    limits' design speed; default that speed), ``mode`` "linear" or "angular",
    ``overshoot`` extra end radius in pitches, ``start_angle_rad`` rotation."""

    pitch_m: float
    speed_m_s: float | None = None
    mode: str = "linear"
    overshoot: float = 1.0
    start_angle_rad: float = 0.0

    family = "spiral"

    def __post_init__(self) -> None:
        object.__setattr__(self, "pitch_m", _v.positive("pitch_m", self.pitch_m))
        if self.speed_m_s is not None:
            object.__setattr__(self, "speed_m_s", _v.positive("speed_m_s", self.speed_m_s))
        if self.mode not in ("linear", "angular"):
            raise ParameterError(f"mode must be 'linear' or 'angular' (got {self.mode!r})")
        object.__setattr__(self, "overshoot", _v.in_range("overshoot", self.overshoot, 0.0, 5.0))
        object.__setattr__(self, "start_angle_rad",
                           _v.finite("start_angle_rad", self.start_angle_rad))

    @staticmethod
    def space(scene: Scene) -> list[ParamSpec]:
        t_min = min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        vmax = scene.limits.design_speed_m_s
        return [ParamSpec("pitch_m", 0.3 * t_min, t_min),
                ParamSpec("speed_m_s", 0.2 * vmax, vmax),
                ParamSpec("mode", choices=("linear", "angular")),
                ParamSpec("overshoot", 0.0, 1.5),
                ParamSpec("start_angle_rad", 0.0, 2.0 * math.pi)]

    def end_radius_m(self, scene: Scene) -> float:
        ex0, ex1, ey0, ey1 = scene.eroded_bounds_m
        r = max(math.hypot(x, y) for x in (ex0, ex1) for y in (ey0, ey1))
        return r + self.overshoot * self.pitch_m

    def build(self, scene: Scene, *, ds_m: float | None = None) -> TabulatedPath:
        t_min = min(scene.tolerance.tx_m, scene.tolerance.ty_m)
        if self.pitch_m > t_min * (1 + 1e-9):
            raise ParameterError(f"pitch_m must be <= the footprint width min(Tx, Ty) = "
                                 f"{t_min:.6g} m (got {self.pitch_m:g}); a wider pitch leaves "
                                 "an uncovered ring")
        lim = scene.limits
        v = lim.cruise_speed(self.speed_m_s)
        b = self.pitch_m / (2.0 * math.pi)
        r_end = max(self.end_radius_m(scene), 1e-6)
        phi_end = r_end / b
        length = float(spiral_arc_length(phi_end, b))
        ds = ds_m if ds_m is not None else min(v * 1e-3, self.pitch_m / 60.0)
        n = check_budget(int(math.ceil(length / ds)) + 1, "the spiral's node table")
        n = max(n, 50)
        # ≈ uniform in s far out, and at most 0.02 rad apart near the tight centre
        phi = np.union1d(phi_end * np.sqrt(np.linspace(0.0, 1.0, n)),
                         np.linspace(0.0, phi_end, int(math.ceil(phi_end / 0.02)) + 1))
        # nodes closer than 1e-12 of the end angle are one node (two that close collapse
        # to one time: a zero-length step)
        phi = phi[np.append(np.diff(phi) > 1e-12 * max(phi_end, 1.0), True)]
        phi[-1] = phi_end
        n = check_budget(phi.size, "the spiral's node table")
        s = spiral_arc_length(phi, b)
        kappa = spiral_curvature(phi, b)
        a_c, a_t = 0.8 * lim.max_accel_m_s2, 0.6 * lim.max_accel_m_s2
        if self.mode == "linear":
            target = np.full(n, v)
        else:
            target = v * np.sqrt(1.0 + phi * phi) / math.sqrt(1.0 + phi_end * phi_end)
        cap = np.minimum(target, np.sqrt(a_c / kappa))
        vel = _two_pass(cap, np.diff(s), a_t)
        dt = 2.0 * np.diff(s) / (vel[1:] + vel[:-1])
        t = np.concatenate(([0.0], np.cumsum(dt)))
        at_int = (vel[1:] ** 2 - vel[:-1] ** 2) / (2.0 * np.diff(s))
        at = np.concatenate((at_int, [at_int[-1]]))
        rot = self.start_angle_rad
        ang = phi + rot
        r = b * phi
        x, y = r * np.cos(ang), r * np.sin(ang)
        norm = np.sqrt(1.0 + phi * phi)
        tx = (np.cos(ang) - phi * np.sin(ang)) / norm
        ty = (np.sin(ang) + phi * np.cos(ang)) / norm
        nx, ny = -ty, tx  # left normal: towards the centre of curvature (counter-clockwise)
        an = vel * vel * kappa
        params = {"pitch_mm": self.pitch_m * 1e3, "speed_mm_s": v * 1e3, "mode": self.mode,
                  "overshoot": self.overshoot, "start_angle_deg": math.degrees(rot),
                  "end_radius_mm": r_end * 1e3}
        vx, vy = vel * tx, vel * ty
        if lim.max_jerk_m_s3 is None:
            return TabulatedPath("spiral", params, t, x, y, vx, vy,
                                 at * tx + an * nx, at * ty + an * ny,
                                 accel_bound_m_s2=lim.max_accel_m_s2)
        tau, (tf, xf, yf, vxf, vyf, axf, ayf) = jerk_filter(t, x, y, vx, vy,
                                                            lim.max_jerk_m_s3)
        params["jerk_filter_s"] = tau
        return TabulatedPath("spiral", params, tf, xf, yf, vxf, vyf, axf, ayf,
                             accel_bound_m_s2=lim.max_accel_m_s2)


def jerk_filter(t, x, y, vx, vy, j_max: float, *, dt_s: float | None = None):
    """The path (t, x, y, vx, vy) — velocity linear between nodes, at rest at both ends —
    averaged over a sliding window of τ: p(t) = (1/τ)∫_{t−τ}^t c(u) du (c held at
    its ends outside [0, T]). Then ṗ = (c(t) − c(t−τ))/τ, p̈ = (ċ(t) − ċ(t−τ))/τ and
    p⃛ = (c̈(t) − c̈(t−τ))/τ, so |ṗ| ≤ max|ċ|, |p̈| ≤ max|c̈| (a mean of the path's own
    velocity and acceleration: no speed, acceleration or windowed-travel limit can get
    worse) and |p⃛| ≤ 2 max|c̈|/τ = j_max with τ = 2 max|c̈|/j_max (c̈ the derivative of
    the linear velocity, exact). The path is τ longer; it still starts at c(0) and ends
    at rest at c(T). Returns (τ, node arrays on a uniform grid of τ/m)."""
    t = np.asarray(t, float)
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing with at least two nodes")
    dv = np.hypot(np.diff(vx), np.diff(vy)) / np.diff(t)
    a_peak = float(dv.max()) if dv.size else 0.0
    tau = 2.0 * a_peak / _v.positive("max_jerk_m_s3", j_max)
    T = float(t[-1])
    if tau <= 0.0:
        tau = 1e-3
    step = dt_s if dt_s is not None else min(1e-3, tau / 10.0)
    m = max(1, int(math.ceil(tau / step)))
    h = tau / m
    n = check_budget(int(math.ceil((T + tau) / h)) + 1 + m, "the jerk-filtered path")
    u = -tau + h * np.arange(n)  # u_0 = −τ ... ≥ T + τ: the input grid, τ before the output
    uc = np.clip(u, 0.0, T)
    # c between nodes: the cubic Hermite of TabulatedPath is used for the integral
    cx, cy = _hermite(uc, t, x, vx), _hermite(uc, t, y, vy)
    inside = (u >= 0.0) & (u <= T)
    wx = np.where(inside, np.interp(uc, t, vx), 0.0)
    wy = np.where(inside, np.interp(uc, t, vy), 0.0)
    # ∫ c du by Simpson-exact trapezoid of the Hermite cubic: trapezoid + end-slope term
    ix = np.concatenate(([0.0], np.cumsum(0.5 * h * (cx[1:] + cx[:-1])
                                          + h * h / 12.0 * (wx[:-1] - wx[1:]))))
    iy = np.concatenate(([0.0], np.cumsum(0.5 * h * (cy[1:] + cy[:-1])
                                          + h * h / 12.0 * (wy[:-1] - wy[1:]))))
    k = np.arange(m, n)
    k = k[u[k] <= T + tau + 1e-12]
    tf = u[k]
    tf = tf - tf[0]
    out = (tf, (ix[k] - ix[k - m]) / tau, (iy[k] - iy[k - m]) / tau,
           (cx[k] - cx[k - m]) / tau, (cy[k] - cy[k - m]) / tau,
           (wx[k] - wx[k - m]) / tau, (wy[k] - wy[k - m]) / tau)
    return tau, out


def _hermite(tq, t, x, v):
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    hh = t[i + 1] - t[i]
    s = (tq - t[i]) / hh
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return h00 * x[i] + h10 * hh * v[i] + h01 * x[i + 1] + h11 * hh * v[i + 1]


def _two_pass(cap: np.ndarray, ds: np.ndarray, a_t: float) -> np.ndarray:
    """Largest speeds ≤ ``cap`` at the nodes with |d(v²)/ds| ≤ 2 a_t, at rest at both ends."""
    v = _passes(np.ascontiguousarray(cap, dtype=np.float64),
                np.ascontiguousarray(ds, dtype=np.float64), float(a_t))
    # interior nodes must move (rest only at the ends)
    v[1:-1] = np.maximum(v[1:-1], 1e-12)
    return v


@njit(cache=True)
def _passes(cap, ds, a_t):
    v = cap.copy()
    v[0] = 0.0
    v[-1] = 0.0
    for j in range(ds.size):
        v[j + 1] = min(v[j + 1], math.sqrt(v[j] * v[j] + 2.0 * a_t * ds[j]))
    for j in range(ds.size - 1, -1, -1):
        v[j] = min(v[j], math.sqrt(v[j + 1] * v[j + 1] + 2.0 * a_t * ds[j]))
    return v
