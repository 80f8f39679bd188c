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

# the pieces live in their own modules; every name (private ones included) is re-exported
from .coverage_field import (  # noqa: F401
    _EDGE_SLACK,
    _TWO_PI,
    _centres,
    _check_inputs,
    _corner_times,
    _first_hit,
    _first_hit_points,
    _Grid,
    _grid,
    _lissajous_events,
    _lissajous_first_hit,
    _quantile_time,
    _sampled_first_hit,
    first_hit_times,
)
from .coverage_refine import (  # noqa: F401
    DEFAULT_MAX_WORK,
    DEFAULT_RTOL,
    CoverageResult,
    _partition,
    _precise,
    _precision,
    _wquantile,
    bracket_precise,
    coverage_time,
    engagement_time_stats,
)
from .engagement_stats import (  # noqa: F401
    _CORNERS,
    EngagementTimeStats,
    _worst_bracket,
    engagement_times,
    summarise_engagement_times,
)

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
