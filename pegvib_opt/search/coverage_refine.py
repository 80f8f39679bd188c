"""The precision of :mod:`.coverage` as an input: guaranteed brackets of the coverage
time and of the engagement-time median, P95 and worst case, refined adaptively (only the
cells whose first-hit interval straddles a bracket are split, :mod:`._partition`) until
each is within max(atol_s, rtol × midpoint) or the work budget ends."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath, SampledPath
from .coverage_field import (
    _check_inputs,
    _corner_times,
    _first_hit,
    _first_hit_points,
    _grid,
    _quantile_time,
)
from .engagement_stats import EngagementTimeStats, _worst_bracket, engagement_times

__all__ = ["CoverageResult", "bracket_precise", "coverage_time", "engagement_time_stats"]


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
    from ._partition import weighted_quantile

    return weighted_quantile(values, weights, total, q)


def bracket_precise(lo: float, hi: float, rtol: float, atol_s: float = 0.0) -> bool:
    """Whether a bracket [lo, hi] (s) meets the precision the refinement aims at: equal
    ends (both ``inf`` included) or a finite width ≤ max(atol_s, rtol × midpoint)."""
    from ._partition import precise

    return precise(lo, hi, rtol, atol_s)


_precise = bracket_precise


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
