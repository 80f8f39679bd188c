"""Statistics of the engagement time of a hole offset uniform over U from a first-hit
field (:mod:`.coverage`): mean, median, P95 and the guaranteed bracket of the worst case
over all of U (cell centres and the four corners)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath, SampledPath
from .coverage_field import _check_inputs, _corner_times, _first_hit, _grid, _quantile_time

__all__ = ["EngagementTimeStats", "engagement_times", "summarise_engagement_times"]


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
