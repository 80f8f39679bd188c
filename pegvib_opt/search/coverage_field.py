"""The exact first-hit field F of :mod:`.coverage`: the grid of cells of U (centres
mirror-symmetric), the events of the Lissajous path and of a polyline per column, and F
at any set of points for a box grown or shrunk per axis (see :mod:`.coverage` for the
method and its accuracy)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath, SampledPath
from . import _kernels

__all__ = ["first_hit_times"]

_TWO_PI = 2.0 * math.pi
#: relative slack of the edge tests: a box edge within this fraction of the path's extent
#: of a cell centre counts as reaching it (equality cases of Eq 3.3, lost to rounding)
_EDGE_SLACK = 1e-12


@dataclass(frozen=True)
class _Grid:
    xs: np.ndarray
    ys: np.ndarray
    hx: float
    hy: float


def _grid(uncertainty: Uncertainty, resolution_m: float) -> _Grid:
    x0, x1, y0, y1 = uncertainty.bounds_m
    nx = max(1, math.ceil((x1 - x0) / resolution_m - 1e-9))
    ny = max(1, math.ceil((y1 - y0) / resolution_m - 1e-9))
    if nx * ny > 4_000_000:
        raise ParameterError(
            f"resolution_m = {resolution_m:g} m gives {nx * ny} cells; must give <= 4e6"
        )
    hx = (x1 - x0) / nx
    hy = (y1 - y0) / ny
    return _Grid(_centres(x0, x1, nx, hx), _centres(y0, y1, ny, hy), hx, hy)


def _centres(lo: float, hi: float, n: int, h: float) -> np.ndarray:
    """Cell centres mirror-symmetric about the middle of [lo, hi] (bit for bit when the
    middle is 0, as for a symmetric U), so the −x/+x columns and −y/+y rows are tested
    alike; ``lo + (i + 1/2) h`` rounds differently at the two ends."""
    return 0.5 * (lo + hi) + (np.arange(n) - 0.5 * (n - 1)) * h


# --- events of the Lissajous path -------------------------------------------------------


def _lissajous_events(path: LissajousPath, cols: np.ndarray, half_tx: float, tau_max: float):
    """Per column: phase intervals [tau0, tau1] with |x(tau) - col| <= half_tx (time order)."""
    a = path.a_m
    ncol = cols.size
    if a == 0.0:
        inside = np.abs(cols - path.x0_m) <= half_tx
        t0 = np.zeros((ncol, 1))
        t1 = np.full((ncol, 1), tau_max)
        return t0, t1, inside.astype(np.int64)
    lo = (cols - half_tx - path.x0_m) / a
    hi = (cols + half_tx - path.x0_m) / a
    full = (lo <= -1.0) & (hi >= 1.0)
    # a band that reaches x = ±A to rounding (the equal sign of Eq 3.3 puts the outer
    # cells exactly there) is touched at the turning point, on both sides alike
    never = (lo > 1.0 + _EDGE_SLACK) | (hi < -1.0 - _EDGE_SLACK)
    alo = np.arcsin(np.clip(lo, -1.0, 1.0))
    ahi = np.arcsin(np.clip(hi, -1.0, 1.0))
    # two arcs per period, each starting in [-pi/2, 3pi/2); NaN where absent
    nan = np.full(ncol, np.nan)
    low_open = lo <= -1.0  # band reaches x = -A: one arc around 3pi/2
    high_open = hi >= 1.0  # band reaches x = +A: one arc around pi/2
    a1s = np.where(low_open, nan, alo)
    a1e = np.where(low_open, nan, np.where(high_open, math.pi - alo, ahi))
    a2s = np.where(high_open, nan, math.pi - ahi)
    a2e = np.where(high_open, nan, np.where(low_open, _TWO_PI + ahi, math.pi - alo))
    n_per = int(math.ceil(tau_max / _TWO_PI)) + 2
    shifts = _TWO_PI * np.arange(-1, n_per)
    starts = np.stack([a1s[:, None] + shifts, a2s[:, None] + shifts], axis=2).reshape(ncol, -1)
    ends = np.stack([a1e[:, None] + shifts, a2e[:, None] + shifts], axis=2).reshape(ncol, -1)
    starts = np.maximum(starts, 0.0)
    ends = np.minimum(ends, tau_max)
    valid = np.isfinite(starts) & np.isfinite(ends) & (ends >= starts)
    valid &= ~never[:, None]
    valid[full] = False
    valid[full, 0] = True
    starts[full, 0] = 0.0
    ends[full, 0] = tau_max
    # compact valid events to the left, keeping time order (a scatter, not a sort)
    counts = valid.sum(axis=1).astype(np.int64)
    nmax = max(1, int(counts.max()) if counts.size else 1)
    r, c = np.nonzero(valid)
    pos = (np.cumsum(valid, axis=1) - 1)[r, c]
    s_out = np.zeros((ncol, nmax))
    e_out = np.zeros((ncol, nmax))
    s_out[r, pos] = starts[r, c]
    e_out[r, pos] = ends[r, c]
    return s_out, e_out, counts


def _lissajous_arcs(path: LissajousPath, cols: np.ndarray, half_tx: float):
    """Per column the two arcs of one period of :func:`_lissajous_events` ((ncol, 4):
    start, end, start, end; NaN where absent) and a state: 1 the band holds the whole x
    range, -1 it is never reached, 0 the arcs (same arithmetic as the event tables)."""
    a = path.a_m
    ncol = cols.size
    if a == 0.0:
        inside = np.abs(cols - path.x0_m) <= half_tx
        return np.full((ncol, 4), np.nan), np.where(inside, 1, -1).astype(np.int64)
    lo = (cols - half_tx - path.x0_m) / a
    hi = (cols + half_tx - path.x0_m) / a
    full = (lo <= -1.0) & (hi >= 1.0)
    never = (lo > 1.0 + _EDGE_SLACK) | (hi < -1.0 - _EDGE_SLACK)
    alo = np.arcsin(np.clip(lo, -1.0, 1.0))
    ahi = np.arcsin(np.clip(hi, -1.0, 1.0))
    nan = np.full(ncol, np.nan)
    low_open = lo <= -1.0
    high_open = hi >= 1.0
    arcs = np.empty((ncol, 4))
    arcs[:, 0] = np.where(low_open, nan, alo)
    arcs[:, 1] = np.where(low_open, nan, np.where(high_open, math.pi - alo, ahi))
    arcs[:, 2] = np.where(high_open, nan, math.pi - ahi)
    arcs[:, 3] = np.where(high_open, nan, np.where(low_open, _TWO_PI + ahi, math.pi - alo))
    state = np.where(full, 1, np.where(never, -1, 0)).astype(np.int64)
    return arcs, state


def _lissajous_first_hit(path, tol_x, tol_y, cols, ptr, rows, tau_max):
    """F (phase units) at the points (cols[c], rows[ptr[c]:ptr[c+1]]) for box half-widths
    tol_x, tol_y (flat, in the order of ``rows``, ascending within each column). The
    column events are those of :func:`_lissajous_events`, made inside the kernel."""
    arcs, state = _lissajous_arcs(path, cols, tol_x)
    n_per = int(math.ceil(tau_max / _TWO_PI)) + 2
    return _kernels.lissajous_first_hit_arcs(
        arcs, state, n_per, float(tau_max), path.b_m, path.k, path.theta_rad, path.y0_m, ptr,
        rows, tol_y, _EDGE_SLACK * (path.b_m + tol_y))


def _lissajous_first_hit_scan(path, tol_x, tol_y, cols, ptr, rows, tau_max):
    """:func:`_lissajous_first_hit` by the event tables and the per-row scan (the
    reference it is tested against)."""
    t0, t1, counts = _lissajous_events(path, cols, tol_x, tau_max)
    return _kernels.lissajous_first_hit_csr(
        np.ascontiguousarray(t0), np.ascontiguousarray(t1), counts, path.b_m, path.k,
        path.theta_rad, path.y0_m, ptr, rows, tol_y, _EDGE_SLACK * (path.b_m + tol_y),
    )


def _sampled_first_hit(path: SampledPath, tol_x, tol_y, cols, ptr, rows, t_max):
    t = path.t_s
    keep = t <= t_max
    n = int(np.count_nonzero(keep))
    if n < t.size:  # cut the polyline at t_max
        xe, ye = path.position(t_max)
        t = np.concatenate((t[:n], [t_max]))
        x = np.concatenate((path.x_m[:n], [float(xe)]))
        y = np.concatenate((path.y_m[:n], [float(ye)]))
    else:
        x, y = path.x_m, path.y_m
    ext_x = float(np.max(np.abs(x))) + tol_x
    ext_y = float(np.max(np.abs(y))) + tol_y
    return _kernels.polyline_first_hit_csr(
        np.ascontiguousarray(t), np.ascontiguousarray(x), np.ascontiguousarray(y), cols, ptr,
        rows, tol_x, tol_y, _EDGE_SLACK * ext_x, _EDGE_SLACK * ext_y)


def _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m):
    if not isinstance(path, (LissajousPath, SampledPath)):
        raise ParameterError(
            f"path must be a LissajousPath or SampledPath (got {type(path).__name__})"
        )
    if not isinstance(tolerance, ToleranceBox):
        raise ParameterError(f"tolerance must be a ToleranceBox (got {type(tolerance).__name__})")
    if not isinstance(uncertainty, Uncertainty):
        raise ParameterError(
            f"uncertainty must be an Uncertainty (got {type(uncertainty).__name__})"
        )
    t_max = _v.positive("t_max_s", t_max_s)
    if resolution_m is None:
        resolution_m = min(tolerance.tx_m, tolerance.ty_m) / 40.0
    res = _v.positive("resolution_m", resolution_m)
    if res >= min(tolerance.tx_m, tolerance.ty_m):
        raise ParameterError(
            f"resolution_m must be < min(tx_m, ty_m) = {min(tolerance.tx_m, tolerance.ty_m):g} m "
            f"(got {res:g})"
        )
    return t_max, res


def first_hit_times(
    path: LissajousPath | SampledPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty,
    *,
    t_max_s: float = 60.0,
    resolution_m: float | None = None,
    grow_m: tuple[float, float] = (0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-hit times F (s, ``inf`` if not hit by ``t_max_s``) at the cell centres of U.

    Returns ``(x_m, y_m, F)`` with ``F[i, j]`` at ``(x_m[i], y_m[j])``, relative to C_t.
    ``grow_m`` enlarges (or, negative, shrinks) the box half-widths — used for the bracket.
    Default ``resolution_m`` is min(Tx, Ty)/40.
    """
    t_max, res = _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m)
    grid = _grid(uncertainty, res)
    return grid.xs, grid.ys, _first_hit(path, tolerance, grid, t_max, grow_m)


def _first_hit(path, tolerance, grid, t_max, grow_m=(0.0, 0.0)):
    """F (s) on the grid's cell centres, shape (n_x, n_y)."""
    ncol, nrow = grid.xs.size, grid.ys.size
    ptr = np.arange(ncol + 1, dtype=np.int64) * nrow
    flat = _first_hit_points(path, tolerance, grid.xs, ptr, np.tile(grid.ys, ncol), t_max,
                             grow_m)
    return flat.reshape(ncol, nrow)


def _first_hit_points(path, tolerance, cols, ptr, rows, t_max, grow_m=(0.0, 0.0)):
    """F (s) at the points (cols[c], rows[ptr[c]:ptr[c+1]]) (rows ascending per column),
    flat in the order of ``rows``; box half-widths T/2 + ``grow_m``."""
    hx = tolerance.tx_m / 2.0 + grow_m[0]
    hy = tolerance.ty_m / 2.0 + grow_m[1]
    if hx <= 0 or hy <= 0:
        raise ParameterError("resolution_m is too coarse for this tolerance box")
    cols = np.ascontiguousarray(cols, dtype=np.float64)
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    ptr = np.ascontiguousarray(ptr, dtype=np.int64)
    if isinstance(path, LissajousPath):
        w = path.omega_rad_s
        return _lissajous_first_hit(path, hx, hy, cols, ptr, rows, w * t_max) / w
    return _sampled_first_hit(path, hx, hy, cols, ptr, rows, t_max)


def _quantile_time(f: np.ndarray, q: float) -> float:
    """The ceil(q N)-th smallest of the N cell times (the time at which that many cells are hit)."""
    flat = f.ravel()
    i = max(0, math.ceil(q * flat.size - 1e-9) - 1)
    return float(np.partition(flat, i)[i])


def _corner_times(path, tolerance, uncertainty, grid, t_max) -> np.ndarray:
    """Exact first-hit times at the four corners of U, ``[[(−,−), (−,+)], [(+,−), (+,+)]]``."""
    x0, x1, y0, y1 = uncertainty.bounds_m
    corners = _Grid(np.array([x0, x1]), np.array([y0, y1]), grid.hx, grid.hy)
    return _first_hit(path, tolerance, corners, t_max)
