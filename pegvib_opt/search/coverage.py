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

Precision as an input
---------------------
``coverage_time`` and ``engagement_time_stats`` take ``rtol``/``atol_s`` and a work
budget ``max_work`` (cells evaluated): starting from the grid of ``resolution_m``, only
the cells whose interval [grown-box F, shrunk-box F] straddles a bracket are split in
four (:mod:`._partition`), until each bracket is ≤ max(atol_s, rtol × midpoint) wide or
the budget ends; the result says which (``precision_met``, ``stop_reason``). "Not
covered" (``covered=False``) is reported only when it is proven: the upper bound of the
covered fraction at t_max is below q (for q = 1: a point of U is never reached);
otherwise an open bracket is ``covered=None`` with the reason.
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
    "bracket_precise",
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


#: default precision of the guaranteed brackets: width ≤ max(atol_s, rtol × midpoint), so
#: every value in the bracket is within 1 % of the true time
DEFAULT_RTOL = 0.01
#: default work budget of the adaptive refinement, in cells evaluated (each cell: three
#: exact first-hit times; a polyline's column scan counts as its samples / 32 cells);
#: at most about 0.5 s for a Lissajous path at t_max = 60 s (Example 1 needs 3e4)
DEFAULT_MAX_WORK = 500_000


@dataclass(frozen=True)
class CoverageResult:
    """Time (s) for the swept tolerance box to cover ``target_fraction`` of U.

    ``time_lower_s ≤ t_q ≤ time_s`` is guaranteed. ``estimate_s`` is the midpoint-rule
    estimate (the q-quantile of the exact first-hit times of the cell centres, area
    weighted), kept inside the bracket. ``covered`` is three-valued:

    * ``True``: ``time_s`` is finite (U is covered to ``target_fraction`` by then);
    * ``False``: provably not covered within ``t_max_s`` (``time_lower_s = inf``): at most
      ``fraction_at_t_max_upper`` of U is covered by ``t_max_s`` and that is below q (for
      q = 1: a point of U is never reached);
    * ``None``: undecided — the guaranteed covered fraction at ``t_max_s``
      (``fraction_at_t_max``) is below q but its upper bound is not, at the finest cells
      the budget allowed; ``time_s`` is then ``inf`` and ``reason`` says so.

    ``precision_met`` tells whether the bracket reached the requested precision
    (``rtol``, ``atol_s``: width ≤ max(atol_s, rtol × midpoint)); ``stop_reason`` says
    why the refinement stopped (precision met, work budget, finest level).
    ``resolution_m`` is the initial cell side, ``finest_resolution_m`` the smallest cell
    side refined to; ``work_cells`` the cells evaluated. Without a bracket
    (``bracket=False``) ``time_s`` and ``time_lower_s`` are copies of ``estimate_s`` and
    ``fraction_at_t_max`` is the cell centres' covered fraction at t_max.
    """

    time_s: float
    time_lower_s: float
    estimate_s: float
    covered: bool | None
    target_fraction: float
    fraction_at_t_max: float
    t_max_s: float
    resolution_m: float
    criterion: str = "exact"
    fraction_at_t_max_upper: float = math.nan
    precision_met: bool = False
    stop_reason: str = ""
    reason: str = ""
    rtol: float | None = None
    atol_s: float = 0.0
    work_cells: int = 0
    finest_resolution_m: float = math.nan

    @property
    def accuracy_s(self) -> float:
        """Width of the guaranteed bracket (s); ``inf`` if either end is."""
        return self.time_s - self.time_lower_s

    @property
    def status(self) -> str:
        """"covered", "not covered" or "undecided" (see ``covered``)."""
        return {True: "covered", False: "not covered", None: "undecided"}[self.covered]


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

    From :func:`engagement_time_stats` with a precision (``rtol``) the median and P95 are
    guaranteed brackets too (``median_lower_s ≤ median ≤ median_upper_s``, same for
    P95), refined with the worst case until each meets the precision or the work budget
    ends (``precision_met``, ``stop_reason``); the statistics are then over the refined
    cells, area weighted. From a fixed field (:func:`summarise_engagement_times`) the
    upper ends come from ``f_upper`` when given and the lower ends are NaN (not computed).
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
    median_lower_s: float = math.nan
    median_upper_s: float = math.nan
    p95_lower_s: float = math.nan
    p95_upper_s: float = math.nan
    precision_met: bool = False
    stop_reason: str = "fixed field (no refinement)"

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


def _lissajous_first_hit(path, tol_x, tol_y, cols, ptr, rows, tau_max):
    """F (phase units) at the points (cols[c], rows[ptr[c]:ptr[c+1]]) for box half-widths
    tol_x, tol_y (flat, in the order of ``rows``)."""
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


def _precision(rtol, atol_s, max_work):
    rt = None if rtol is None else _v.nonnegative("rtol", rtol)
    at = _v.nonnegative("atol_s", atol_s)
    if rt is not None and rt == 0.0 and at == 0.0:
        raise ParameterError("rtol and atol_s must not both be 0 (got 0, 0): no bracket of "
                             "positive width would ever be accepted")
    mw = _v.positive_int("max_work", max_work)
    return rt, at, mw


def _partition(path, tolerance, uncertainty, t_max, res):
    """The adaptive partition of U (level 0 = the grid of ``res``) and the exact F at the
    four corners of U."""
    from ._partition import Partition

    grid = _grid(uncertainty, res)

    def field(cols, ptr, rows, grow, horizon):
        return _first_hit_points(path, tolerance, cols, ptr, rows, horizon, grow)

    # a polyline is scanned once per column (about 32 segments cost one cell's three times)
    col_cost = path.t_s.size / 32.0 if isinstance(path, SampledPath) else 0.0
    part = Partition(field, uncertainty.bounds_m, grid.xs.size, grid.ys.size, t_max, col_cost)
    return part, _corner_times(path, tolerance, uncertainty, grid, t_max)


def coverage_time(
    path: LissajousPath | SampledPath,
    tolerance: ToleranceBox,
    uncertainty: Uncertainty,
    *,
    t_max_s: float = 60.0,
    target_fraction: float = 1.0,
    resolution_m: float | None = None,
    bracket: bool = True,
    rtol: float | None = DEFAULT_RTOL,
    atol_s: float = 0.0,
    max_work: int = DEFAULT_MAX_WORK,
) -> CoverageResult:
    """Earliest time (s) at which the tolerance box swept along ``path`` covers
    ``target_fraction`` of U, as a guaranteed bracket to a stated precision.

    ``target_fraction`` in (0, 1]; 1 is the exact criterion (all of U). With the
    equal sign of Eq 3.3 the corners of U are reached only if the path passes
    exactly through (±A, ±B), so q = 1 is often never reached; use q < 1 or an
    amplitude safety factor (the studies use q = 0.999).

    Precision: starting from cells of side ``resolution_m`` (default min(Tx, Ty)/40),
    the cells whose first-hit interval straddles the bracket are split (adaptively,
    only there) until its width is ≤ max(``atol_s``, ``rtol`` × midpoint) or
    ``max_work`` cells have been evaluated (then ``precision_met`` is False and
    ``stop_reason`` says so). ``rtol=None``: no refinement (the bracket of the uniform
    grid, as fine as ``resolution_m`` alone makes it). ``bracket=False``: the midpoint
    estimate on the uniform grid only (a third of the work, no guarantee).
    """
    t_max, res = _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m)
    q = _v.in_range("target_fraction", target_fraction, 0.0, 1.0, lo_open=True)
    rt, at, mw = _precision(rtol, atol_s, max_work)
    if not bracket:
        grid = _grid(uncertainty, res)
        f_full = _first_hit(path, tolerance, grid, t_max)
        estimate = _quantile_time(f_full, q)
        frac = float(np.mean(f_full <= t_max))
        return CoverageResult(estimate, estimate, estimate, math.isfinite(estimate), q, frac,
                              t_max, res, "estimate" if q >= 1.0 else f"estimate {q:.4g}",
                              fraction_at_t_max_upper=frac, stop_reason="no bracket",
                              reason="midpoint estimate only (bracket=False)",
                              work_cells=int(f_full.size), finest_resolution_m=res)
    part, corners = _partition(path, tolerance, uncertainty, t_max, res)

    def point_max() -> float:  # cell centres and corners are points of U
        return max(part.centre_max, float(np.max(corners)))

    if rt is None:
        br, stop = part.brackets([q], point_max()), "no refinement (rtol=None)"
        met = _precise(*br[q], 0.0, 0.0)
    else:
        br, met, stop = part.refine([q], rtol=rt, atol=at, max_work=mw, point_max=point_max)
    lower, upper = br[q]
    w = part.weights
    est = _wquantile(part.centre, w, part.total, q)
    if q >= 1.0:
        est = max(est, point_max())
    est = min(max(est, lower), upper)
    frac_lo, frac_hi = part.fractions_at(t_max)
    if math.isfinite(upper):
        covered, reason = True, f"covered: {q:g} of U by {upper:.6g} s at the latest"
    elif math.isinf(lower):
        covered = False
        reason = (f"not covered within t_max = {t_max:g} s: a point of U is never reached"
                  if q >= 1.0 and frac_hi >= q else
                  f"not covered within t_max = {t_max:g} s: at most {frac_hi:.6g} of U is "
                  f"covered by then (< {q:g})")
    else:
        covered = None
        reason = (f"undecided: between {frac_lo:.6g} and {frac_hi:.6g} of U is covered by "
                  f"t_max = {t_max:g} s (q = {q:g}); upper bound open at the finest cells "
                  f"reached ({stop})")
    hx, hy = part.side(part.max_level)
    return CoverageResult(upper, lower, est, covered, q, frac_lo, t_max, res,
                          "exact" if q >= 1.0 else f"coverage {q:.4g}",
                          fraction_at_t_max_upper=frac_hi, precision_met=met,
                          stop_reason=stop, reason=reason, rtol=rt, atol_s=at,
                          work_cells=part.work, finest_resolution_m=max(hx, hy))


def _wquantile(values, weights, total, q) -> float:
    from ._partition import SortedWeights

    return SortedWeights(values, weights, total).quantile(q)


def bracket_precise(lo: float, hi: float, rtol: float, atol_s: float = 0.0) -> bool:
    """Whether a bracket [lo, hi] (s) meets the precision the refinement aims at: equal
    ends (both ``inf`` included) or a finite width ≤ max(atol_s, rtol × midpoint)."""
    from ._partition import precise

    return precise(lo, hi, rtol, atol_s)


_precise = bracket_precise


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
    rtol: float | None = DEFAULT_RTOL,
    atol_s: float = 0.0,
    max_work: int = DEFAULT_MAX_WORK,
) -> EngagementTimeStats:
    """Distribution of the engagement time of a hole offset uniform over U (midpoint rule
    over the cell centres; the times at the centres are exact) with guaranteed brackets
    of the median, the P95 and the worst case, refined (as in :func:`coverage_time`:
    only the cells straddling a bracket are split) until each is within
    max(``atol_s``, ``rtol`` × midpoint) or ``max_work`` cells have been evaluated.
    ``rtol=None``: the uniform grid of ``resolution_m`` only (no median/P95 lower ends),
    as :func:`engagement_times`."""
    if rtol is None:
        return engagement_times(path, tolerance, uncertainty, t_max_s=t_max_s,
                                resolution_m=resolution_m)[1]
    t_max, res = _check_inputs(path, tolerance, uncertainty, t_max_s, resolution_m)
    rt, at, mw = _precision(rtol, atol_s, max_work)
    part, corners = _partition(path, tolerance, uncertainty, t_max, res)

    def point_max() -> float:
        return max(part.centre_max, float(np.max(corners)))

    # all times are needed (mean, fraction engaged), so no horizon cut
    br, met, stop = part.refine([0.5, 0.95, 1.0], rtol=rt, atol=at, max_work=mw,
                                point_max=point_max, truncate=False)
    w, ce = part.weights, part.centre
    engaged = np.isfinite(ce)
    w_eng = float(np.sum(w[engaged]))
    frac = w_eng / part.total

    def est(q):
        lo, hi = br[q]
        return min(max(_wquantile(ce, w, part.total, q), lo), hi)

    # the largest exact F of a centre or of a cell's nearest point, then the corners
    points = np.array([max(part.centre_max, float(np.max(part.lower)))])
    lower, upper, reason = _worst_bracket(points, part.upper, corners, t_max)
    return EngagementTimeStats(
        mean_s=float(np.sum(w * ce)) / part.total if engaged.all() else math.inf,
        median_s=est(0.5), p95_s=est(0.95), worst_lower_s=lower, worst_upper_s=upper,
        worst_reason=reason,
        mean_engaged_s=float(np.sum(w[engaged] * ce[engaged])) / w_eng if w_eng else math.inf,
        fraction_engaged=frac, t_max_s=t_max, n_points=int(ce.size),
        median_lower_s=br[0.5][0], median_upper_s=br[0.5][1], p95_lower_s=br[0.95][0],
        p95_upper_s=br[0.95][1], precision_met=met, stop_reason=stop)


_CORNERS = ("(−x, −y)", "(−x, +y)", "(+x, −y)", "(+x, +y)")


def _worst_bracket(flat: np.ndarray, f_upper, f_corners, t_max: float):
    """(lower, upper, reason) of the worst engagement time over U; see EngagementTimeStats."""
    lower = float(flat.max())
    where = "a cell centre is"
    if f_corners is not None:
        fc = np.asarray(f_corners, dtype=float).ravel()
        if fc.size != 4 or np.isnan(fc).any():
            raise ParameterError("f_corners must hold the 4 corner times of U (no NaN)")
        if fc.max() > lower or math.isinf(fc.max()):  # name the corners when they are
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
        median_upper_s=math.nan if f_upper is None else _quantile_time(f_upper, 0.5),
        p95_upper_s=math.nan if f_upper is None else _quantile_time(f_upper, 0.95),
    )
