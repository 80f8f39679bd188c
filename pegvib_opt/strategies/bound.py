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

Tightening (issue 22). Two further constraints every legal path meets:

* *Start-up inside the windows.* Cut [0, t] into [0, r], [r, r + t_d'], …, [t − t_d', t]
  (t_d' the stop window, r = t − n t_d'): the travel in each piece is at most D (it lies
  in one window) and at most the start-up's own ∫ min(v̂, a τ) dτ over the piece, so

      L(t) ≤ min(D, S_a(r)) + Σ_k min(D, S_a(r + (k+1) t_d') − S_a(r + k t_d')),

  never above the bound before (it is ≤ S_a(t) and ≤ n D + min(D, v̂ r)).
* *The corners of U must be reached.* For a side s, let Q_k (k = 1…4) be the s × s
  squares in the corners of U and Z_k = Q_k ⊕ T the box centres from which T touches
  Q_k (closed rectangles). An offset in Q_k can only be hit once c(t) has entered Z_k,
  so at time t every Q_k whose Z_k the path has not yet entered is still all unhit.
  Entering a set V of the Z_k in some order from the start c(0) takes an arc length of
  at least dist(c(0), Z_π1) + Σ dist(Z_πi, Z_πi+1) (each leg joins a point of one
  rectangle to a point of the next; with an unknown start the first term is dropped),
  so with ℓ_V the least such sum over the orders,

      P(F ≤ t) ≤ 1 − min_{V : ℓ_V ≤ L(t)} Σ_{k ∉ V} P(Q_k),

  for every s; the bound takes the smallest over a grid of s (squares disjoint, s ≤
  half the side of U). It bites for the high quantiles (a 99.9 % coverage must reach
  all four corners); the P95 is bound by the swept area alone.

G(t) is the smaller of the area bound and the corner bound. What it still ignores
(and so why it is a bound, not a design): overlap of the swept area with itself and
with the outside of U, the turns (at the limits' acceleration a turn of radius ≥ v̂²/a
keeps the full swath rate), and detection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..paths.base import Scene
from .offsets import OffsetModel

__all__ = ["LowerBound", "lower_bound", "bound_key"]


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
    out = np.minimum(start, window)
    if not from_rest:
        return out

    def s_a(tt):
        return np.where(tt <= ramp, 0.5 * a * tt * tt, v * tt - v * v / (2.0 * a))

    # the start-up inside the windows: the pieces that begin before the ramp ends are
    # counted one by one, every later one is a whole window at min(D, v̂ t_d')
    m = int(math.ceil(ramp / td)) + 1
    part = np.minimum(d, s_a(r))
    k = np.arange(m)[:, None]
    lo, hi = r[None, :] + k * td, r[None, :] + (k + 1) * td
    early = (k < n[None, :]) * np.minimum(d, s_a(hi) - s_a(lo))
    rest = np.maximum(n - m, 0.0) * min(d, v * td)
    return np.minimum(out, part + early.sum(axis=0) + rest)


def _rect_gap(a, b) -> float:
    """Euclidean distance between closed rectangles (x0, x1, y0, y1)."""
    dx = max(a[0] - b[1], b[0] - a[1], 0.0)
    dy = max(a[2] - b[3], b[2] - a[3], 0.0)
    return math.hypot(dx, dy)


def _corner_bound(lengths: np.ndarray, scene: Scene, offsets: OffsetModel,
                  start_m) -> np.ndarray:
    """The corner bound of the module docstring at arc lengths ``lengths``: 1 − the
    least mass of the corner squares a path of that length cannot all have touched."""
    key = (scene.uncertainty.bounds_m, scene.tolerance.tx_m, scene.tolerance.ty_m,
           offsets, None if start_m is None else tuple(start_m))
    table = _CORNER_TABLES.get(key)
    if table is None:
        table = _CORNER_TABLES[key] = _corner_table(scene, offsets, start_m)
    lengths = np.asarray(lengths, float)
    out = np.ones(lengths.shape)
    for ells, vals in table:
        out = np.minimum(out, vals[np.searchsorted(ells, lengths, side="right") - 1])
    return out


_CORNER_TABLES: dict = {}


def _corner_table(scene: Scene, offsets: OffsetModel, start_m, n_sides: int = 48):
    """Per side s: the step function length ↦ largest 1 − (mass of the corners not
    visited) over the sets V of corners a path of that length can have visited, as
    (sorted lengths ℓ_V, running maximum of the values)."""
    from itertools import permutations

    u, tol = scene.uncertainty, scene.tolerance
    x0, x1, y0, y1 = u.bounds_m
    hx, hy = tol.tx_m / 2.0, tol.ty_m / 2.0
    side = min(x1 - x0, y1 - y0) / 2.0
    out = []
    for s in np.linspace(side, 0.0, n_sides, endpoint=False):
        quads = [(x0, x0 + s, y0, y0 + s), (x1 - s, x1, y0, y0 + s),
                 (x1 - s, x1, y1 - s, y1), (x0, x0 + s, y1 - s, y1)]
        mass = np.array([_rect_mass(offsets, u, q) for q in quads])
        zs = [(q[0] - hx, q[1] + hx, q[2] - hy, q[3] + hy) for q in quads]
        ells, vals = [], []
        for sub in range(16):  # V: the corners visited
            vis = [k for k in range(4) if sub >> k & 1]
            ell = 0.0
            if vis:
                ell = min(
                    (0.0 if start_m is None else
                     _rect_gap((start_m[0], start_m[0], start_m[1], start_m[1]), zs[o[0]]))
                    + sum(_rect_gap(zs[o[i]], zs[o[i + 1]]) for i in range(len(o) - 1))
                    for o in permutations(vis))
            ells.append(ell)
            vals.append(1.0 - float(mass[[k for k in range(4) if k not in vis]].sum()))
        order = np.argsort(ells, kind="stable")
        out.append((np.asarray(ells)[order], np.maximum.accumulate(np.asarray(vals)[order])))
    return out


def _rect_mass(offsets: OffsetModel, u, rect) -> float:
    """Probability of the rectangle (inside U) under the offset model on U."""
    x0, x1, y0, y1 = rect
    if offsets.kind == "uniform":
        return (x1 - x0) * (y1 - y0) / (u.width_m * u.height_m)
    sx, sy = offsets.sigma_m
    px = offsets._axis_cdf(x1, sx) - offsets._axis_cdf(x0, sx)
    py = offsets._axis_cdf(y1, sy) - offsets._axis_cdf(y0, sy)
    return float(px * py) / offsets.mass_in(u)


def _cdf_bound(t: np.ndarray, scene: Scene, offsets: OffsetModel, from_rest: bool,
               start_m=None) -> np.ndarray:
    tol = scene.tolerance
    w_star = math.hypot(tol.tx_m, tol.ty_m)
    length = _arc_length_bound(t, scene, from_rest)
    area = tol.tx_m * tol.ty_m + w_star * length
    u = scene.uncertainty
    if offsets.kind == "uniform":
        g = area / (u.width_m * u.height_m)
    else:
        sx, sy = offsets.sigma_m
        g = (1.0 - np.exp(-area / (2.0 * math.pi * sx * sy))) / offsets.mass_in(u)
    return np.minimum(np.minimum(g, 1.0), _corner_bound(length, scene, offsets, start_m))


def _quantile(q: float, scene, offsets, from_rest, start_m=None) -> float:
    lo, hi = 0.0, 1.0
    while _cdf_bound(np.array([hi]), scene, offsets, from_rest, start_m)[0] < q:
        hi *= 2.0
        if hi > 1e7:
            return math.inf
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _cdf_bound(np.array([mid]), scene, offsets, from_rest, start_m)[0] >= q:
            hi = mid
        else:
            lo = mid
    return lo  # G(lo) < q, so every legal path's q-quantile is > lo


def lower_bound(scene: Scene, *, offsets: OffsetModel | None = None, target_fraction: float = 0.999,
                from_rest: bool = True, n_steps: int = 20000, start_m=None) -> LowerBound:
    """Lower bounds on mean, median, P95 and the time to cover ``target_fraction`` of
    every legal path starting at ``start_m`` ((x, y), m; ``None``: anywhere)."""
    off = offsets or OffsetModel()
    q = _v.in_range("target_fraction", target_fraction, 0.0, 1.0, lo_open=True)
    if start_m is not None:
        start_m = (_v.finite("start_m", start_m[0]), _v.finite("start_m", start_m[1]))
    t_full = _quantile(1.0, scene, off, from_rest, start_m)
    grid = np.linspace(0.0, t_full, n_steps + 1)
    tail = 1.0 - _cdf_bound(grid[1:], scene, off, from_rest, start_m)
    mean = float(np.sum(tail) * (grid[1] - grid[0]))
    lim = scene.limits
    v = min(lim.max_speed_m_s, lim.chamfer_speed_limit_m_s, lim.sensor_speed_limit_m_s)
    return LowerBound(mean_s=mean, median_s=_quantile(0.5, scene, off, from_rest, start_m),
                      p95_s=_quantile(0.95, scene, off, from_rest, start_m),
                      coverage_s=_quantile(q, scene, off, from_rest, start_m),
                      target_fraction=q,
                      from_rest=from_rest, speed_bound_m_s=v, offsets=off.label)


def bound_key(path) -> tuple[bool, tuple[float, float] | None]:
    """(from_rest, start) of the lower bound a path is compared with: a path that starts
    from rest at the centre of U (every built family but the Lissajous sweep) gets the
    bound for that start (the corner term counts the way out from it), any other the
    bound for an unknown start."""
    rest = bool(getattr(path, "starts_from_rest", True))
    if rest and hasattr(path, "position"):
        x, y = path.position(0.0)
        if abs(float(x)) <= 1e-12 and abs(float(y)) <= 1e-12:
            return rest, (0.0, 0.0)
    return rest, None
