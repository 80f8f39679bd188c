"""A faster engine for the exact first-hit field of a polyline path (the quantity of
:func:`pegvib_opt.search.coverage.first_hit_times` for a ``SampledPath``, on the same
grid, equal to rounding — tested against it).

Why another engine: an Optuna study evaluates thousands of paths of 10⁴ segments;
the coverage module scans every segment for every column. Here the segments are
visited once, in time order; each touches only the columns within its x-range ± Tx/2,
and in each column only the rows it can reach; a row hit once is removed from its
column with a "next unhit row" union–find, so every cell is assigned once and later
segments skip it. Work ≈ segments × (Tx + |Δx|)/h_x + cells, and the scan stops when
every cell is hit.

Per segment and column the in-band part u ∈ [u_a, u_b] of the segment
(|x(u) − x_c| ≤ Tx/2) is found in closed form; a row y_r is hit at the first u of that
part with |y(u) − y_r| ≤ Ty/2 (also closed form: the start, or the passage of the
nearer band edge), so F is exact for the polyline.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import SampledPath
from ..search import coverage as _coverage
from ..search._kernels import row_reach_fraction

__all__ = ["grid_centres", "polyline_first_hit"]


def grid_centres(uncertainty: Uncertainty, resolution_m: float):
    """Cell centres and sides of U: the coverage module's own grid (so both engines see
    the same points, mirror-symmetric as it makes them)."""
    from ..search.coverage import _grid  # the one definition of the grid

    g = _grid(uncertainty, resolution_m)
    return g.xs, g.ys, g.hx, g.hy


@njit(cache=True)
def _find(nxt, c, r):
    root = r
    while nxt[c, root] != root:
        root = nxt[c, root]
    while nxt[c, r] != root:  # path compression
        n = nxt[c, r]
        nxt[c, r] = root
        r = n
    return root


@njit(cache=True)
def _field(t, x, y, xs, hx, ys, hy, half_x, half_y):
    """First-hit time F[c, r] of every cell centre (xs[c], ys[r]) by the polyline
    (t, x, y) with box half-widths (half_x, half_y); ``inf`` = never hit (the module
    docstring gives the method). Long because it is one numba kernel: the segment,
    column and row loops share the two union-find arrays and exit as soon as every cell
    is hit, and splitting them into helpers would pass that state around in the hot
    loop for no gain in clarity."""
    nx = xs.size
    ny = ys.size
    xs0 = xs[0]
    ys0 = ys[0]
    f = np.full((nx, ny), np.inf)
    nxt = np.empty((nx, ny + 1), np.int64)
    for c in range(nx):
        for r in range(ny + 1):
            nxt[c, r] = r
    # columns with no unhit row are skipped with a second union-find over columns
    cnt = np.full(nx, ny, np.int64)
    cnx = np.arange(nx + 1).reshape(1, nx + 1).copy()
    left = nx * ny
    for k in range(t.size - 1):
        xa, xb, ya, yb = x[k], x[k + 1], y[k], y[k + 1]
        dx = xb - xa
        dy = yb - ya
        # index range from the spacing, one column of margin; exact tests use xs[c]
        c_lo = int(math.ceil((min(xa, xb) - half_x - xs0) / hx)) - 1
        c_hi = int(math.floor((max(xa, xb) + half_x - xs0) / hx)) + 1
        if c_lo < 0:
            c_lo = 0
        if c_hi > nx - 1:
            c_hi = nx - 1
        c = _find(cnx, 0, c_lo) if c_lo <= c_hi else c_hi + 1
        while c <= c_hi:
            xc = xs[c]
            if dx == 0.0:
                if abs(xa - xc) > half_x:
                    c = _find(cnx, 0, c + 1)
                    continue
                ua, ub = 0.0, 1.0
            else:
                u1 = (xc - half_x - xa) / dx
                u2 = (xc + half_x - xa) / dx
                ua = min(u1, u2)
                ub = max(u1, u2)
                if ua < 0.0:
                    ua = 0.0
                if ub > 1.0:
                    ub = 1.0
                if ua > ub:
                    c = _find(cnx, 0, c + 1)
                    continue
            y1 = ya + ua * dy
            y2 = ya + ub * dy
            lo = min(y1, y2) - half_y
            hi = max(y1, y2) + half_y
            r_lo = int(math.ceil((lo - ys0) / hy)) - 1
            r_hi = int(math.floor((hi - ys0) / hy)) + 1
            if r_lo < 0:
                r_lo = 0
            if r_hi > ny - 1:
                r_hi = ny - 1
            if r_lo > r_hi:
                c = _find(cnx, 0, c + 1)
                continue
            r = _find(nxt, c, r_lo)
            while r <= r_hi:
                yr = ys[r]
                # guard the grid arithmetic: the row must really be in reach
                if yr < lo or yr > hi:
                    r = _find(nxt, c, r + 1)
                    continue
                u = ua + row_reach_fraction(y1, y2, yr, half_y) * (ub - ua)
                f[c, r] = t[k] + u * (t[k + 1] - t[k])
                nxt[c, r] = r + 1
                left -= 1
                cnt[c] -= 1
                r = _find(nxt, c, r + 1)
            if left == 0:
                return f
            if cnt[c] == 0:
                cnx[0, c] = c + 1
            c = _find(cnx, 0, c + 1)
    return f


def polyline_first_hit(path: SampledPath, tolerance: ToleranceBox, uncertainty: Uncertainty, *,
                       t_max_s: float, resolution_m: float | None = None,
                       grow_m: tuple[float, float] = (0.0, 0.0)):
    """``(xs, ys, F)`` exactly as :func:`~pegvib_opt.search.coverage.first_hit_times`
    for a :class:`SampledPath` (box half-widths T/2 + ``grow_m``)."""
    if resolution_m is None:
        resolution_m = min(tolerance.tx_m, tolerance.ty_m) / 40.0
    xs, ys, hx, hy = grid_centres(uncertainty, resolution_m)
    half_x = tolerance.tx_m / 2.0 + grow_m[0]
    half_y = tolerance.ty_m / 2.0 + grow_m[1]
    if half_x <= 0 or half_y <= 0:
        raise ParameterError("resolution_m is too coarse for this tolerance box")
    # the coverage module's edge slack (a box edge within 1e-12 of the path's extent of a
    # cell centre reaches it), so equality cases are decided the same way
    slack = getattr(_coverage, "_EDGE_SLACK", 0.0)
    t = path.t_s
    n = int(np.count_nonzero(t <= t_max_s))
    x, y = path.x_m, path.y_m
    if n < t.size:
        xe, ye = path.position(t_max_s)
        t = np.concatenate((t[:n], [t_max_s]))
        x = np.concatenate((x[:n], [float(xe)]))
        y = np.concatenate((y[:n], [float(ye)]))
    hx_eff = half_x + slack * (float(np.max(np.abs(x))) + half_x)
    hy_eff = half_y + slack * (float(np.max(np.abs(y))) + half_y)
    f = _field(np.ascontiguousarray(t, dtype=np.float64), np.ascontiguousarray(x, dtype=np.float64),
               np.ascontiguousarray(y, dtype=np.float64), np.ascontiguousarray(xs, dtype=np.float64),
               float(hx), np.ascontiguousarray(ys, dtype=np.float64), float(hy),
               float(hx_eff), float(hy_eff))
    return xs, ys, f
