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

import numpy as np

from .. import _validate as _v

__all__ = ["chord_ahead_m", "min_chord_m", "stop_inside"]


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
