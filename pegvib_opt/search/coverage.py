"""Exact coverage criterion and engagement-time distribution for any planar path.

The quantity computed
---------------------
For a hole offset p in the uncertainty box U, the *first-hit time* F(p) is the
earliest t at which the tolerance box T, centred on the path point c(t),
contains p: |c_x(t) − p_x| ≤ Tx/2 and |c_y(t) − p_y| ≤ Ty/2. The union of T swept
along the path up to t covers U exactly when max_U F ≤ t, and the covered area
fraction at t is P(F ≤ t) for p uniform on U. So one field gives all three
answers the studies need: the exact sweep time (q = 1), coverage-fraction
targets (q = 0.99, 0.999, …) and the engagement-time distribution of a
uniformly distributed hole offset (mean, median, P95, worst case).

How F is evaluated, and the stated accuracy
-------------------------------------------
U is cut into an n_x × n_y grid of cells of size h_x × h_y (``resolution_m`` is
the largest allowed cell side). On each cell-centre column x = c the set of
times with |c_x(t) − c| ≤ Tx/2 is a list of intervals ("events"), computed in
closed form for the Lissajous path and from the polyline for a
:class:`~pegvib_opt.path.SampledPath`; over each event c_y(t) sweeps a range
[y_min, y_max], so a cell centre (c, y) is first hit during the first event
with y_min − Ty/2 ≤ y ≤ y_max + Ty/2, at a time found in closed form (first
passage of a sinusoid, or of a line). F at the cell centres is therefore exact
to rounding (for sampled paths: exact for the polyline).

For the time t_q at which the covered fraction of U first reaches q the result
is a guaranteed bracket t_lower ≤ t_q ≤ t_upper:
* t_upper uses the box shrunk by half a cell (Tx − h_x, Ty − h_y): a centre hit by
  the shrunk box means its whole cell is covered by T;
* t_lower uses the box grown by half a cell for q < 1 (a cell that T touches has
  its centre inside the grown box), and for q = 1 the exact F of the cell centres
  and of the four corners of U (all points of U; with the equal sign of Eq 3.3 a
  corner is reached only if x and y peak together, so q = 1 is then often
  provably not reached: lower bound ``inf``).
* edge tests allow a relative slack of 1e-12 (``_EDGE_SLACK``) and the cell centres
  are mirror-symmetric, so a box edge that reaches an edge cell of U exactly (the
  equal sign of Eq 3.3) counts on all four sides alike instead of being lost to
  rounding on some.
``time_s`` is t_upper (conservative); ``time_lower_s`` is t_lower; their gap is
the accuracy, and it shrinks with ``resolution_m`` (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath, SampledPath
from . import _kernels

__all__ = [
    "CoverageResult",
    "EngagementTimeStats",
    "coverage_time",
    "engagement_time_stats",
    "engagement_times",
    "first_hit_times",
    "summarise_engagement_times",
]

_TWO_PI = 2.0 * math.pi
#: relative slack of the edge tests: a box edge within this fraction of the path's extent
#: of a cell centre counts as reaching it (equality cases of Eq 3.3, lost to rounding)
_EDGE_SLACK = 1e-12


@dataclass(frozen=True)
class CoverageResult:
    """Time (s) for the swept tolerance box to cover ``target_fraction`` of U.

    ``time_s`` is the guaranteed upper bound (``inf`` if not reached by ``t_max_s``),
    ``time_lower_s`` the lower bound, ``estimate_s`` the midpoint-rule estimate (the
    q-quantile of the exact first-hit times of the cell centres, full box; it
    converges to t_q as the cells shrink). Without a bracket (``bracket=False``)
    ``time_s`` and ``time_lower_s`` are NaN-free copies of ``estimate_s``.
    ``fraction_at_t_max`` is the guaranteed covered fraction of U at ``t_max_s``;
    ``resolution_m`` the largest cell side allowed.
    """

    time_s: float
    time_lower_s: float
    estimate_s: float
    covered: bool
    target_fraction: float
    fraction_at_t_max: float
    t_max_s: float
    resolution_m: float
    criterion: str = "exact"

    @property
    def accuracy_s(self) -> float:
        """Width of the guaranteed bracket (s); ``inf`` if either end is."""
        return self.time_s - self.time_lower_s


@dataclass(frozen=True)
class EngagementTimeStats:
    """Engagement time (s) of a hole offset uniform over U: the first time the tolerance box
    contains it. Statistics over the cell centres of U; ``fraction_engaged`` is the share
    engaged by ``t_max_s``; times of offsets never engaged count as ``inf`` (so ``mean_s``
    is ``inf`` unless all engage; ``mean_engaged_s`` averages the engaged ones).

    The worst case over *all* of U (not over the cell centres, whose maximum grows as the
    cells shrink) is a guaranteed bracket ``worst_lower_s ≤ sup_U F ≤ worst_upper_s``:
    the lower end is the largest exact first-hit time of any point evaluated (cell centres
    and the four corners of U), the upper end the time by which the box shrunk by half a
    cell has hit every centre (then every cell is covered). ``inf`` at the lower end means
    unbounded: some offset of U is not engaged by ``t_max_s``; ``worst_reason`` says which
    case holds, in words.
    """

    mean_s: float
    median_s: float
    p95_s: float
    worst_lower_s: float
    worst_upper_s: float
    worst_reason: str
    mean_engaged_s: float
    fraction_engaged: float
    t_max_s: float
    n_points: int

    @property
    def worst_s(self) -> float:
        """Guaranteed upper bound on the worst engagement time (s), ``inf`` when it is not
        bounded within ``t_max_s`` (see ``worst_reason``); never a grid maximum."""
        return self.worst_upper_s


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
    # compact valid events to the left, keeping time order
    order = np.argsort(~valid, axis=1, kind="stable")
    starts = np.take_along_axis(starts, order, axis=1)
    ends = np.take_along_axis(ends, order, axis=1)
    counts = valid.sum(axis=1).astype(np.int64)
    nmax = max(1, int(counts.max()) if counts.size else 1)
    starts = np.nan_to_num(starts[:, :nmax])
    ends = np.nan_to_num(ends[:, :nmax])
    return starts, ends, counts


def _lissajous_first_hit(path, tol_x, tol_y, grid, tau_max):
    """F (phase units) at the grid's cell centres for box half-widths tol_x, tol_y."""
    t0, t1, counts = _lissajous_events(path, grid.xs, tol_x, tau_max)
    return _kernels.lissajous_first_hit(
        np.ascontiguousarray(t0), np.ascontiguousarray(t1), counts, path.b_m, path.k,
        path.theta_rad, path.y0_m, grid.ys, tol_y, _EDGE_SLACK * (path.b_m + tol_y),
    )


def _sampled_first_hit(path: SampledPath, tol_x, tol_y, grid, t_max):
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
    return _kernels.polyline_first_hit(
        np.ascontiguousarray(t), np.ascontiguousarray(x), np.ascontiguousarray(y), grid.xs,
        grid.ys, tol_x, tol_y, _EDGE_SLACK * ext_x, _EDGE_SLACK * ext_y)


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
    hx = tolerance.tx_m / 2.0 + grow_m[0]
    hy = tolerance.ty_m / 2.0 + grow_m[1]
    if hx <= 0 or hy <= 0:
        raise ParameterError("resolution_m is too coarse for this tolerance box")
    if isinstance(path, LissajousPath):
        w = path.omega_rad_s
        return _lissajous_first_hit(path, hx, hy, grid, w * t_max) / w
    return _sampled_first_hit(path, hx, hy, grid, t_max)


def _quantile_time(f: np.ndarray, q: float) -> float:
    """The ceil(q N)-th smallest of the N cell times (the time at which that many cells are hit)."""
    flat = f.ravel()
    i = max(0, math.ceil(q * flat.size - 1e-9) - 1)
    return float(np.partition(flat, i)[i])


def coverage_time(
    path: LissajousPath | SampledPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty,
    *,
    t_max_s: float = 60.0,
    target_fraction: float = 1.0,
    resolution_m: float | None = None,
    bracket: bool = True,
) -> CoverageResult:
    """Earliest time (s) at which the tolerance box swept along ``path`` covers
    ``target_fraction`` of U, as a guaranteed bracket (see the module docstring).

    ``target_fraction`` in (0, 1]; 1 is the exact criterion (all of U). With the
    equal sign of Eq 3.3 the corners of U are reached only if the path passes
    exactly through (±A, ±B), so q = 1 is often never reached; use q < 1 or an
    amplitude safety factor (the studies use q = 0.999).
    """
    t_max, res = _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m)
    q = _v.in_range("target_fraction", target_fraction, 0.0, 1.0, lo_open=True)
    grid = _grid(uncertainty, res)
    f_full = _first_hit(path, tolerance, grid, t_max)
    estimate = _quantile_time(f_full, q)
    if not bracket:
        frac = float(np.mean(f_full <= t_max))
        return CoverageResult(estimate, estimate, estimate, math.isfinite(estimate), q, frac,
                              t_max, res, "estimate" if q >= 1.0 else f"estimate {q:.4g}")
    hx2, hy2 = grid.hx / 2.0, grid.hy / 2.0
    f_upper = _first_hit(path, tolerance, grid, t_max, (-hx2, -hy2))
    upper = _quantile_time(f_upper, q)
    if q >= 1.0:
        # the cell centres and the corners of U are points of U
        lower = max(estimate, float(np.max(_corner_times(path, tolerance, uncertainty, grid,
                                                          t_max))))
    else:
        lower = _quantile_time(_first_hit(path, tolerance, grid, t_max, (hx2, hy2)), q)
    if q >= 1.0:
        # a corner of U hit after every cell centre: the centres' maximum is below the
        # guaranteed lower bound, so the estimate is the bound (inf: provably not covered)
        estimate = min(max(estimate, lower), upper)
    frac = float(np.mean(f_upper <= t_max))
    return CoverageResult(upper, min(lower, upper), estimate, math.isfinite(upper), q, frac,
                          t_max, res, "exact" if q >= 1.0 else f"coverage {q:.4g}")


def _corner_times(path, tolerance, uncertainty, grid, t_max) -> np.ndarray:
    """Exact first-hit times at the four corners of U, ``[[(−,−), (−,+)], [(+,−), (+,+)]]``."""
    x0, x1, y0, y1 = uncertainty.bounds_m
    corners = _Grid(np.array([x0, x1]), np.array([y0, y1]), grid.hx, grid.hy)
    return _first_hit(path, tolerance, corners, t_max)


def engagement_times(
    path: LissajousPath | SampledPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty,
    *,
    t_max_s: float = 60.0,
    resolution_m: float | None = None,
) -> tuple[np.ndarray, EngagementTimeStats]:
    """The first-hit field F at the cell centres (as :func:`first_hit_times`) and its
    statistics with the guaranteed worst-case bracket (F of the half-cell-shrunk box and
    F at the corners of U, computed here)."""
    t_max, res = _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m)
    grid = _grid(uncertainty, res)
    f = _first_hit(path, tolerance, grid, t_max)
    f_upper = _first_hit(path, tolerance, grid, t_max, (-grid.hx / 2.0, -grid.hy / 2.0))
    f_corners = _corner_times(path, tolerance, uncertainty, grid, t_max)
    return f, summarise_engagement_times(f, t_max_s=t_max, f_upper=f_upper,
                                         f_corners=f_corners)


def engagement_time_stats(
    path: LissajousPath | SampledPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty,
    *,
    t_max_s: float = 60.0,
    resolution_m: float | None = None,
) -> EngagementTimeStats:
    """Distribution of the engagement time of a hole offset uniform over U (midpoint rule
    over the cell centres; the times at the centres are exact) with the guaranteed
    worst-case bracket."""
    return engagement_times(path, tolerance, uncertainty, t_max_s=t_max_s,
                            resolution_m=resolution_m)[1]


_CORNERS = ("(−x, −y)", "(−x, +y)", "(+x, −y)", "(+x, +y)")


def _worst_bracket(flat: np.ndarray, f_upper, f_corners, t_max: float):
    """(lower, upper, reason) of the worst engagement time over U; see EngagementTimeStats."""
    lower = float(flat.max())
    where = "a cell centre is"
    if f_corners is not None:
        fc = np.asarray(f_corners, dtype=float).ravel()
        if fc.size != 4 or np.isnan(fc).any():
            raise ParameterError("f_corners must hold the 4 corner times of U (no NaN)")
        if fc.max() > lower:
            worst = [c for c, v in zip(_CORNERS, fc, strict=True) if v == fc.max()]
            lower = float(fc.max())
            where = (f"the corner{'s' if len(worst) > 1 else ''} {', '.join(worst)} of U "
                     f"{'are' if len(worst) > 1 else 'is'}")
    upper = math.inf if f_upper is None else float(np.max(f_upper))
    if math.isinf(lower):
        return lower, math.inf, (f"unbounded: {where} never engaged within t_max = "
                                 f"{t_max:g} s")
    if f_upper is None:
        return lower, upper, "upper bound not computed (no shrunk-box field given)"
    if math.isinf(upper):
        return lower, upper, (f"open above: every evaluated offset is engaged, but the "
                              f"half-cell-shrunk box does not reach every cell by t_max = "
                              f"{t_max:g} s (refine resolution_m to close the bracket)")
    return lower, max(upper, lower), "guaranteed bracket"


def summarise_engagement_times(
    f: np.ndarray, *, t_max_s: float, f_upper: np.ndarray | None = None,
    f_corners: np.ndarray | None = None,
) -> EngagementTimeStats:
    """Statistics of first-hit times ``f`` (s, ``inf`` = not engaged by ``t_max_s``), e.g. the
    field returned by :func:`first_hit_times`, so a caller that also needs the field
    computes it once. The worst case is a bracket: give ``f_upper`` (the same field for the
    box shrunk by half a cell, ``grow_m=(-hx/2, -hy/2)``) for its upper end and
    ``f_corners`` (F at the 4 corners of U) to tighten its lower end; without ``f_upper``
    the upper end is ``inf`` ("not computed"). :func:`engagement_times` does all of it."""
    f = np.asarray(f, dtype=float)
    if f.size == 0 or np.isnan(f).any():
        raise ParameterError("f must be a non-empty array of times (inf allowed, NaN not)")
    if f_upper is not None:
        f_upper = np.asarray(f_upper, dtype=float)
        if f_upper.shape != f.shape or np.isnan(f_upper).any():
            raise ParameterError("f_upper must have the shape of f (inf allowed, NaN not)")
    flat = f.ravel()
    engaged = np.isfinite(flat)
    frac = float(engaged.mean())
    lower, upper, reason = _worst_bracket(flat, f_upper, f_corners, float(t_max_s))
    return EngagementTimeStats(
        mean_s=float(flat.mean()) if frac == 1.0 else math.inf,
        median_s=_quantile_time(f, 0.5),
        p95_s=_quantile_time(f, 0.95),
        worst_lower_s=lower,
        worst_upper_s=upper,
        worst_reason=reason,
        mean_engaged_s=float(flat[engaged].mean()) if engaged.any() else math.inf,
        fraction_engaged=frac,
        t_max_s=float(t_max_s),
        n_points=int(flat.size),
    )
