"""Compiled loop of the one capture rule (:func:`pegvib_opt.paths.capture.capture_times`).
Private."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit


@njit(cache=True, inline="always")
def _at(t, x, y, tau):
    """Position of the polyline (t, x, y) at ``tau`` (clamped to its ends)."""
    n = t.size
    if tau <= t[0]:
        return x[0], y[0]
    if tau >= t[n - 1]:
        return x[n - 1], y[n - 1]
    i = np.searchsorted(t, tau, side="right") - 1
    f = (tau - t[i]) / (t[i + 1] - t[i])
    return x[i] + f * (x[i + 1] - x[i]), y[i] + f * (y[i + 1] - y[i])


@njit(cache=True)
def capture_kernel(t, x, y, px, py, radius, t_d, t_s, t_max, v_max, max_stops):
    """Per offset (px[i], py[i]): (search time, first detection time, overshoots, whether
    the first stop landed inside); ``inf`` = not captured by ``t_max``. Detection at the
    sensor samples of the table clock (τ = T_s, 2T_s, … after each start), stop t_d later,
    captured iff the stop point is within ``radius``; after a failed stop the search
    resumes from the stop point and sampling restarts from it. Samples that cannot be
    inside (distance − radius > v_max × the samples skipped × T_s) are skipped."""
    n = px.size
    out_t = np.full(n, np.inf)
    out_first = np.full(n, np.inf)
    out_over = np.zeros(n, np.int64)
    out_in = np.zeros(n, np.bool_)
    r2 = radius * radius
    step = v_max * t_s
    for i in range(n):
        qx, qy = px[i], py[i]
        cx, cy = _at(t, x, y, 0.0)
        if (cx - qx) ** 2 + (cy - qy) ** 2 <= r2:  # inside before the table moves
            out_t[i] = 0.0
            out_first[i] = 0.0
            out_in[i] = True
            continue
        start = 0.0
        k = 1
        stops = 0
        while True:
            tau = start + k * t_s
            if tau > t_max:
                break
            cx, cy = _at(t, x, y, tau)
            d2 = (cx - qx) ** 2 + (cy - qy) ** 2
            if d2 > r2:
                gap = math.sqrt(d2) - radius
                skip = int(gap / step) if step > 0.0 else 0
                k += skip if skip > 1 else 1
                continue
            if stops == 0:
                out_first[i] = tau
            sx, sy = _at(t, x, y, tau + t_d)
            inside = (sx - qx) ** 2 + (sy - qy) ** 2 <= r2
            if stops == 0:
                out_in[i] = inside
            if inside:
                out_t[i] = tau
                break
            stops += 1
            out_over[i] = stops
            if stops >= max_stops:
                break
            start = tau + t_d
            k = 1
    return out_t, out_first, out_over, out_in
