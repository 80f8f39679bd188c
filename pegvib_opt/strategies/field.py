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

#: segments per chunk of :func:`_field_chunked` (any value gives the same field)
_CHUNK = 16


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


@njit(cache=True)
def _field_chunked(t, x, y, xs, hx, ys, hy, half_x, half_y, chunk):
    """:func:`_field`'s result, bit for bit, with less work where the path retraces
    ground it has already searched (issue 25: 10⁴-segment objectives).

    Every (segment, column) pair is computed with :func:`_field`'s arithmetic, but the
    pairs are visited chunk by chunk (``chunk`` consecutive segments), column-major
    inside a chunk — the same segments in the same time order for each column, so each
    cell gets the same first time — and skipped when they cannot assign a cell: each
    column keeps two runs (the newest and the one before) of rows known to be all hit (after a piece has
    been processed every row within its reach is hit, a contiguous run of indices); a
    column whose run covers the chunk's row range (its bounding box ± T/2, a superset of
    every piece's) is skipped for the whole chunk, and inside a chunk a pair whose
    segment's whole row range is covered is skipped without the band arithmetic."""
    nx = xs.size
    ny = ys.size
    xs0 = xs[0]
    ys0 = ys[0]
    f = np.full((nx, ny), np.inf)
    nxt = np.empty((nx, ny + 1), np.int64)
    for c in range(nx):
        for r in range(ny + 1):
            nxt[c, r] = r
    run_lo = np.full(nx, ny, np.int64)  # empty runs
    run_hi = np.full(nx, -1, np.int64)
    run_lo2 = np.full(nx, ny, np.int64)
    run_hi2 = np.full(nx, -1, np.int64)
    seg_clo = np.empty(chunk, np.int64)
    seg_chi = np.empty(chunk, np.int64)
    seg_rlo = np.empty(chunk, np.int64)
    seg_rhi = np.empty(chunk, np.int64)
    left = nx * ny
    nseg = t.size - 1
    for k0 in range(0, nseg, chunk):
        k1 = min(k0 + chunk, nseg)
        big_clo = nx
        big_chi = -1
        big_rlo = ny
        big_rhi = -1
        for k in range(k0, k1):
            xa, xb, ya, yb = x[k], x[k + 1], y[k], y[k + 1]
            c_lo = int(math.ceil((min(xa, xb) - half_x - xs0) / hx)) - 1
            c_hi = int(math.floor((max(xa, xb) + half_x - xs0) / hx)) + 1
            r_lo = int(math.ceil((min(ya, yb) - half_y - ys0) / hy)) - 1
            r_hi = int(math.floor((max(ya, yb) + half_y - ys0) / hy)) + 1
            c_lo = max(c_lo, 0)
            c_hi = min(c_hi, nx - 1)
            r_lo = max(r_lo, 0)
            r_hi = min(r_hi, ny - 1)
            # exact: the rows a piece of this segment can reach (the margin rows of the
            # index arithmetic are out of reach and never hit, so a run cannot cover them)
            tiny = 1e-12 * (abs(ya) + abs(yb) + half_y)  # a piece's ends round by ulps
            ylo = min(ya, yb) - half_y - tiny
            yhi = max(ya, yb) + half_y + tiny
            while r_lo <= r_hi and ys[r_lo] < ylo:
                r_lo += 1
            while r_hi >= r_lo and ys[r_hi] > yhi:
                r_hi -= 1
            j = k - k0
            seg_clo[j] = c_lo
            seg_chi[j] = c_hi
            seg_rlo[j] = r_lo
            seg_rhi[j] = r_hi
            big_clo = min(big_clo, c_lo)
            big_chi = max(big_chi, c_hi)
            if r_lo <= r_hi:
                big_rlo = min(big_rlo, r_lo)
                big_rhi = max(big_rhi, r_hi)
        for c in range(big_clo, big_chi + 1):
            if big_rlo > big_rhi or (run_lo[c] <= big_rlo and big_rhi <= run_hi[c]) \
                    or (run_lo2[c] <= big_rlo and big_rhi <= run_hi2[c]):
                continue
            xc = xs[c]
            for k in range(k0, k1):
                j = k - k0
                if c < seg_clo[j] or c > seg_chi[j] or seg_rlo[j] > seg_rhi[j]:
                    continue
                if (run_lo[c] <= seg_rlo[j] and seg_rhi[j] <= run_hi[c]) \
                        or (run_lo2[c] <= seg_rlo[j] and seg_rhi[j] <= run_hi2[c]):
                    continue
                xa, xb, ya, yb = x[k], x[k + 1], y[k], y[k + 1]
                dx = xb - xa
                dy = yb - ya
                if dx == 0.0:
                    if abs(xa - xc) > half_x:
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
                    continue
                r = _find(nxt, c, r_lo)
                while r <= r_hi:
                    yr = ys[r]
                    if yr < lo or yr > hi:
                        r = _find(nxt, c, r + 1)
                        continue
                    u = ua + row_reach_fraction(y1, y2, yr, half_y) * (ub - ua)
                    f[c, r] = t[k] + u * (t[k + 1] - t[k])
                    nxt[c, r] = r + 1
                    left -= 1
                    r = _find(nxt, c, r + 1)
                if left == 0:
                    return f
                # every row with lo <= ys[r] <= hi is hit now: merge that run
                a = r_lo
                while a <= r_hi and ys[a] < lo:
                    a += 1
                b = r_hi
                while b >= a and ys[b] > hi:
                    b -= 1
                if a <= b:
                    if a <= run_hi[c] + 1 and b >= run_lo[c] - 1:
                        run_lo[c] = min(run_lo[c], a)
                        run_hi[c] = max(run_hi[c], b)
                    else:  # the newest run first, the one before it second
                        if a <= run_hi2[c] + 1 and b >= run_lo2[c] - 1:
                            a = min(run_lo2[c], a)
                            b = max(run_hi2[c], b)
                        run_lo2[c] = run_lo[c]
                        run_hi2[c] = run_hi[c]
                        run_lo[c] = a
                        run_hi[c] = b
    return f


def polyline_first_hit(path: SampledPath, tolerance: ToleranceBox, uncertainty: Uncertainty, *,
                       t_max_s: float, resolution_m: float | None = None,
                       grow_m: tuple[float, float] = (0.0, 0.0), engine: str = "chunked"):
    """``(xs, ys, F)`` exactly as :func:`~pegvib_opt.search.coverage.first_hit_times`
    for a :class:`SampledPath` (box half-widths T/2 + ``grow_m``). ``engine``:
    "chunked" (:func:`_field_chunked`, default) or "reference" (:func:`_field`, the
    segment-by-segment kernel it is tested bit for bit against)."""
    if engine not in ("chunked", "reference"):
        raise ParameterError(f"engine must be 'chunked' or 'reference' (got {engine!r})")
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
    kernel = _field if engine == "reference" else _field_chunked
    extra = () if engine == "reference" else (_CHUNK,)
    f = kernel(np.ascontiguousarray(t, dtype=np.float64), np.ascontiguousarray(x, dtype=np.float64),
               np.ascontiguousarray(y, dtype=np.float64), np.ascontiguousarray(xs, dtype=np.float64),
               float(hx), np.ascontiguousarray(ys, dtype=np.float64), float(hy),
               float(hx_eff), float(hy_eff), *extra)
    return xs, ys, f
