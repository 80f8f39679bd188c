"""A physical lower bound on the engagement time of *any* search path under the same
robot limits, for comparison with every strategy.

Derivation
----------
Let c(t) be a legal path (:class:`~pegvib_opt.paths.RobotLimits`) and L(t) its arc
length at t. The set of hole offsets engaged by t is the swept set
S(t) = ∪_{τ ≤ t} (c(τ) + T). For a polyline the sweep of the box T along a segment
of length ℓ and direction ψ adds at most ℓ·W(ψ) to the area, W(ψ) the width of T
across ψ, and W(ψ) ≤ W* = √(Tx² + Ty²) (the diagonal); a curve is a limit of
polylines. So

    |S(t)| ≤ A(t) = Tx·Ty + W*·L(t).

Arc length. With v̂ = min(max_speed, v_i tan α, f_s D/4) the instantaneous speed
bound (Eq 3.9', the sensor rule, the robot), a_max the acceleration bound and D, t_d
the capture diameter and stop delay (Eq 3.7': at most D of travel in any window
t_d; under the capture rule, Eq 3.7'': D/√2 in any window t_d + 1/f_s), a path that starts from rest has

    L(t) ≤ min( S_a(t),  n D + min(D, v̂ r) ),   t = n t_d + r, 0 ≤ r < t_d,

with S_a(t) = a t²/2 for t ≤ v̂/a and v̂ t − v̂²/(2a) after (the fastest start-up:
|d|ċ|/dt| ≤ |c̈| ≤ a). A path that is already moving at t = 0 (the paper's Lissajous
sweep) gets S_a(t) = v̂ t instead (``from_rest=False``).

Offsets. For an offset uniform on U, P(F ≤ t) = |S(t) ∩ U| / |U| ≤ A(t)/|U|. For a
Gaussian offset (σx, σy) truncated to U, the largest mass a set of area A can
carry is that of the centred ellipse, 1 − exp(−A / (2π σx σy)), so
P(F ≤ t) ≤ (1 − exp(−A(t)/(2π σx σy))) / P(U). Call this bound G(t) (capped at 1).
Every quantile of F (median, P95, the time to cover a fraction q) is then at least
G⁻¹(q), and E[F] = ∫₀^∞ P(F > t) dt ≥ ∫₀^∞ (1 − G(t)) dt (evaluated by a right
Riemann sum, which is below the integral because 1 − G decreases).

What it ignores (and so why it is a bound, not a design): overlap of the swept
area with itself and with the outside of U, the turns, and detection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..paths.base import Scene
from .offsets import OffsetModel

__all__ = ["LowerBound", "lower_bound"]


@dataclass(frozen=True)
class LowerBound:
    """Lower bounds (s) on the engagement-time figures of any legal path."""

    mean_s: float
    median_s: float
    p95_s: float
    coverage_s: float
    target_fraction: float
    from_rest: bool
    speed_bound_m_s: float
    offsets: str

    def to_dict(self, prefix: str = "lb_") -> dict[str, float]:
        return {f"{prefix}mean_s": self.mean_s, f"{prefix}median_s": self.median_s,
                f"{prefix}p95_s": self.p95_s, f"{prefix}coverage_s": self.coverage_s}


def _arc_length_bound(t: np.ndarray, scene: Scene, from_rest: bool) -> np.ndarray:
    lim = scene.limits
    v = min(lim.max_speed_m_s, lim.chamfer_speed_limit_m_s, lim.sensor_speed_limit_m_s)
    a = lim.max_accel_m_s2
    t = np.asarray(t, float)
    if from_rest:
        ramp = v / a
        start = np.where(t <= ramp, 0.5 * a * t * t, v * t - v * v / (2.0 * a))
    else:
        start = v * t
    d, td = lim.stop_travel_limit_m, lim.stop_window_s
    n = np.floor(t / td)
    r = t - n * td
    window = n * d + np.minimum(d, v * r)
    return np.minimum(start, window)


def _cdf_bound(t: np.ndarray, scene: Scene, offsets: OffsetModel, from_rest: bool) -> np.ndarray:
    tol = scene.tolerance
    w_star = math.hypot(tol.tx_m, tol.ty_m)
    area = tol.tx_m * tol.ty_m + w_star * _arc_length_bound(t, scene, from_rest)
    u = scene.uncertainty
    if offsets.kind == "uniform":
        g = area / (u.width_m * u.height_m)
    else:
        sx, sy = offsets.sigma_m
        g = (1.0 - np.exp(-area / (2.0 * math.pi * sx * sy))) / offsets.mass_in(u)
    return np.minimum(g, 1.0)


def _quantile(q: float, scene, offsets, from_rest) -> float:
    lo, hi = 0.0, 1.0
    while _cdf_bound(np.array([hi]), scene, offsets, from_rest)[0] < q:
        hi *= 2.0
        if hi > 1e7:
            return math.inf
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _cdf_bound(np.array([mid]), scene, offsets, from_rest)[0] >= q:
            hi = mid
        else:
            lo = mid
    return lo  # G(lo) < q, so every legal path's q-quantile is > lo


def lower_bound(scene: Scene, *, offsets: OffsetModel | None = None, target_fraction: float = 0.999,
                from_rest: bool = True, n_steps: int = 20000) -> LowerBound:
    """Lower bounds on mean, median, P95 and the time to cover ``target_fraction``."""
    off = offsets or OffsetModel()
    q = _v.in_range("target_fraction", target_fraction, 0.0, 1.0, lo_open=True)
    t_full = _quantile(1.0, scene, off, from_rest)
    grid = np.linspace(0.0, t_full, n_steps + 1)
    tail = 1.0 - _cdf_bound(grid[1:], scene, off, from_rest)
    mean = float(np.sum(tail) * (grid[1] - grid[0]))
    lim = scene.limits
    v = min(lim.max_speed_m_s, lim.chamfer_speed_limit_m_s, lim.sensor_speed_limit_m_s)
    return LowerBound(mean_s=mean, median_s=_quantile(0.5, scene, off, from_rest),
                      p95_s=_quantile(0.95, scene, off, from_rest),
                      coverage_s=_quantile(q, scene, off, from_rest), target_fraction=q,
                      from_rest=from_rest, speed_bound_m_s=v, offsets=off.label)
