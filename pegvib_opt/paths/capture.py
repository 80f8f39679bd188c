"""The capture stop rule for motion in any direction (issue 22): will the peg, stopped a
window W after it is detected over the hole, still be inside the capture circle T1?

Derivation
----------
Let p be the hole offset, R = D/2 the radius of T1 (D = 2(w + cR), paper 3.6), and
q = c(t_h) − p the table's position relative to the hole when the hit is detected,
moving along the unit vector u. The bench stops the table W = t_d (+ up to one
sensor period 1/f_s of detection latency) later, after a travel s = ∫|ċ|. Along a
straight move the stop point is q + s u, inside T1 iff |q + s u| ≤ R, i.e.

    s ≤ ℓ(q, u) = −q·u + √(R² − |q|² + (q·u)²)                          (chord rule)

— the chord of T1 still ahead of the hit point along the motion's own direction
(``chord_ahead_m``). For an arbitrary path the same statement is exact without the
straight-line assumption: |c(t_h + W) − p| ≤ R (``stop_inside``), which is what the
simulated bench does (it stops W after detection and engages iff the peg is over T1).

Which hits must be captured. The chapter-3 criterion counts p as hit when
|q|∞ ≤ T/2 (the box T2, inscribed in T1), so a hit's q lies on a face of the box the
motion enters through (u·n < 0 for its outward normal n). Along an axis, say u = +x,
that face is x = −Tx/2 and ℓ ≥ Tx/2 + √(R² − Ty²/4) (= T for the inscribed square:
the premise of the old capture rule, travel ≤ D/√2). In any other direction the
entering faces include a corner the motion leaves the box through at once — for
0 < ψ < 90° the corner (Tx/2, −Ty/2) — and with T2 inscribed in T1 that corner is on
the circle and the motion leaves T1 there too: ℓ = 0. So the shortest chord ahead of a
hit (``min_chord_m``, the minimum of ℓ over the entering faces' corners, ℓ being
concave along a face) is

    L(ψ) = T along an axis, 0 in every other direction                  (3.7‴)

— a pass off the axes can always graze an offset that it then overshoots, at any
speed. The strict capture rule of :class:`~pegvib_opt.paths.RobotLimits` is this
condition on the path's own displacement over the window; the usual "capture" rule
keeps the axis-aligned travel limit and every figure reports the measured share of
first hits whose stop lands in T1 (:func:`stop_inside` on the first-hit field, the
bench's own stop rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v

__all__ = ["chord_ahead_m", "min_chord_m", "stop_inside", "CaptureRule", "CaptureTimes",
           "capture_times"]


def chord_ahead_m(q_m, u, radius_m: float) -> np.ndarray:
    """ℓ(q, u): travel along ``u`` (unit vectors, (..., 2)) from ``q_m`` (relative
    positions, (..., 2), inside the circle) before leaving the circle of ``radius_m``
    centred at the origin; 0 for a point outside it moving outwards."""
    q = np.asarray(q_m, float)
    uu = np.asarray(u, float)
    r = _v.positive("radius_m", radius_m)
    qu = np.sum(q * uu, axis=-1)
    disc = r * r - np.sum(q * q, axis=-1) + qu * qu
    return np.maximum(-qu + np.sqrt(np.maximum(disc, 0.0)), 0.0)


def min_chord_m(direction_rad, tx_m: float, ty_m: float, radius_m: float) -> np.ndarray:
    """L(ψ): the shortest chord of the capture circle ahead of any offset a straight
    pass along ``direction_rad`` counts as hit by the Tx × Ty box (Eq 3.7‴): the
    minimum of :func:`chord_ahead_m` over the corners of the faces it enters through."""
    psi = np.atleast_1d(np.asarray(direction_rad, float))
    u = np.stack((np.cos(psi), np.sin(psi)), axis=-1)
    sx = np.where(np.abs(u[:, 0]) > 1e-12, np.sign(u[:, 0]), 0.0)
    sy = np.where(np.abs(u[:, 1]) > 1e-12, np.sign(u[:, 1]), 0.0)
    hx, hy = tx_m / 2.0, ty_m / 2.0
    out = np.full(psi.size, np.inf)
    for kx, ky, use in ((-sx * hx, hy + 0 * sx, sx != 0), (-sx * hx, -hy + 0 * sx, sx != 0),
                        (hx + 0 * sy, -sy * hy, sy != 0), (-hx + 0 * sy, -sy * hy, sy != 0)):
        ch = chord_ahead_m(np.stack((kx, ky), axis=-1), u, radius_m)
        out = np.where(use, np.minimum(out, ch), out)
    out = np.where(out < 1e-6 * radius_m, 0.0, out)  # rounding of a corner on the circle
    return out.reshape(np.shape(direction_rad))


def stop_inside(path, offsets_m, hit_times_s, window_s: float, radius_m: float) -> np.ndarray:
    """Per offset (n, 2): whether the path, stopped ``window_s`` after its hit time
    (``inf``: never hit → False), is within ``radius_m`` of the offset."""
    off = np.asarray(offsets_m, float).reshape(-1, 2)
    th = np.asarray(hit_times_s, float).ravel()
    ok = np.isfinite(th)
    out = np.zeros(th.size, bool)
    if ok.any():
        x, y = path.position(th[ok] + window_s)
        out[ok] = np.hypot(np.asarray(x) - off[ok, 0], np.asarray(y) - off[ok, 1]) \
            <= radius_m * (1.0 + 1e-12)
    return out


def tolerance_side_m(capture_diameter_m: float) -> float:
    """The side of T2, the square inscribed in T1: D/√2."""
    return capture_diameter_m / math.sqrt(2.0)


# --------------------------------------------------------------------- the one rule
@dataclass(frozen=True)
class CaptureRule:
    """The one capture rule of the bench and the field (issue 22, point 4).

    * **Hit set**: the capture circle T1 of radius ``radius_m`` = D/2 around the offset
      — what the bench's zero-force detection sees (the peg's face over the chamfer
      mouth; the box T2 of chapter 3 is inscribed in it).
    * **Detection**: at the sensor samples of the table clock τ (period
      ``sample_period_s`` = 1/f_s; the table starts at a sample, so the samples after a
      start are τ_start + k/f_s, k ≥ 1): the first sample with the peg in T1.
    * **Stop**: the table keeps following the path for ``stop_delay_s`` = t_d and stops
      at c(τ_det + t_d); the search is *captured* iff that point is in T1, and its
      search time is τ_det (the bench's ``search_time_s``: the table clock at the stop
      command that ended the search).
    * **Failed stop** (overshoot): the search resumes from the stop point; the next
      samples are τ_det + t_d + k/f_s (the table clock is frozen while stopped, so the
      sampling phase on the path moves by t_d mod 1/f_s per failure).
    * An offset inside T1 before the table moves is captured at τ = 0.

    The bench adds what this leaves out: the mount's deflection under friction (the
    detection circle moves by it), sensor noise (false detections) and the physics of the
    insertion (a captured stop can still fail to enter). The path is evaluated exactly
    as a polyline (the sampled families) or sampled at ``dt_s`` (analytic paths:
    error ≤ max|c̈| dt²/8)."""

    radius_m: float
    stop_delay_s: float
    sample_period_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius_m", _v.positive("radius_m", self.radius_m))
        object.__setattr__(self, "stop_delay_s", _v.nonnegative("stop_delay_s",
                                                                self.stop_delay_s))
        object.__setattr__(self, "sample_period_s", _v.positive("sample_period_s",
                                                                self.sample_period_s))

    @classmethod
    def from_limits(cls, limits) -> CaptureRule:
        """The rule of a :class:`~pegvib_opt.paths.RobotLimits` (its t_d, f_s and D)."""
        return cls(limits.capture_diameter_m / 2.0, limits.stop_delay_s,
                   1.0 / limits.sensor_rate_hz)


@dataclass(frozen=True)
class CaptureTimes:
    """Per offset under :class:`CaptureRule`: ``search_time_s`` (τ of the detection whose
    stop was captured; ``inf`` = not by t_max), ``first_detection_s``, ``n_overshoots``
    (failed stops before the capture) and ``first_stop_inside`` (the first detection's
    stop already in T1)."""

    search_time_s: np.ndarray
    first_detection_s: np.ndarray
    n_overshoots: np.ndarray
    first_stop_inside: np.ndarray


def _polyline(path, t_end_s: float, dt_s: float):
    from .trajectories import SampledPath

    if isinstance(path, SampledPath):
        return path.t_s, path.x_m, path.y_m
    n = int(math.ceil(t_end_s / dt_s)) + 1
    t = np.linspace(0.0, t_end_s, n)
    x, y = path.position(t)
    return t, np.broadcast_to(np.asarray(x, float), t.shape), \
        np.broadcast_to(np.asarray(y, float), t.shape)


def capture_times(path, offsets_m, rule: CaptureRule, *, t_max_s: float,
                  dt_s: float = 1e-3, max_stops: int = 10_000) -> CaptureTimes:
    """:class:`CaptureTimes` of ``path`` (a :class:`~.trajectories.SampledPath`, exact, or
    anything with ``position(t)``, sampled every ``dt_s``; a path that ends stays at its
    last point) for the offsets (n, 2), m, under ``rule``, searching up to ``t_max_s`` of
    table time."""
    from ._capture_kernel import capture_kernel

    t_max = _v.positive("t_max_s", t_max_s)
    dt = _v.positive("dt_s", dt_s)
    off = np.asarray(offsets_m, float).reshape(-1, 2)
    t, x, y = _polyline(path, t_max + rule.stop_delay_s + rule.sample_period_s, dt)
    t, x, y = (np.ascontiguousarray(a, dtype=np.float64) for a in (t, x, y))
    v = float(np.max(np.hypot(np.diff(x), np.diff(y)) / np.diff(t))) if t.size > 1 else 0.0
    out = capture_kernel(t, x, y, np.ascontiguousarray(off[:, 0]),
                         np.ascontiguousarray(off[:, 1]), rule.radius_m, rule.stop_delay_s,
                         rule.sample_period_s, t_max, v * (1.0 + 1e-9) + 1e-15,
                         int(max_stops))
    return CaptureTimes(*out)
