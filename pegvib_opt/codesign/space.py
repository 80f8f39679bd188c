"""The co-design's search space as the solvers and the verification see it (issue 23).

One point is (α on the lattice of the placement table, w continuous, k, θ continuous,
u ∈ [0, 1]); u sets ω inside its feasible range on a log scale,
ω = ω_lo (ω_up / ω_lo)^u, with ω_lo the robot's minimum and ω_up = ``omega_fraction`` ×
min(Eq 3.7, Eq 3.9, Eq 3.10, robot maximum). With the hole moving, ω is a real trade-off
(a faster table shortens the search and raises the impact velocity), so it is searched,
not fixed at its upper limit. Every solver stage and the verification evaluate a point
through :func:`evaluate_point`, i.e. :func:`~pegvib_opt.codesign.problem.evaluate_design`:
the same evaluation everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..units import DEG, MM
from .problem import CoDesignProblem, Design, DesignResult, evaluate_design, omega_limits

__all__ = ["omega_from_fraction", "evaluate_point", "point_row", "PENALTY", "PlacementPoint"]


@dataclass(frozen=True)
class PlacementPoint:
    """A hole placement given directly (the verification's random placements, a front
    row's own placement): position (m), elbow branch, θ4 (rad)."""

    hole_x_m: float
    hole_y_m: float
    elbow: int
    theta4_rad: float

PENALTY = {"Pn": 10.0, "gamma": 180.0}
"""Objective values an infeasible or unevaluable point reports to a solver."""


def omega_from_fraction(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                        k: float, u: float) -> float | None:
    """ω (rad/s) at fraction ``u`` ∈ [0, 1] of the feasible range on a log scale; None
    when the range is empty."""
    lim = omega_limits(problem, alpha_rad, chamfer_width_m, k)
    lo, up = lim.lower_rad_s, problem.omega_fraction * lim.upper_rad_s
    if up < lo:
        return None
    u = min(max(float(u), 0.0), 1.0)
    return min(up, max(lo, lo * (up / lo) ** u)) if up > lo else lo


def evaluate_point(problem: CoDesignProblem, placement, *, alpha_deg: float,
                   chamfer_width_mm: float, k: float, theta_deg: float,
                   u: float | None = None, omega_rad_s: float | None = None
                   ) -> DesignResult | None:
    """The design result of one point with the given placement (anything with
    ``hole_x_m, hole_y_m, elbow, theta4_rad``): ω from ``u`` (or ``omega_rad_s`` when
    given, or the largest feasible when both are None). None when the ω range is empty
    (the point has no feasible ω) or the placement is missing. A rest placement of the
    table (a :class:`~.search_space.Placement`, it has an ``objective``) is, with the
    hole moving, turned about the base axis to the position of its circle with the least
    moving-hole worst case for this design's velocities
    (:func:`~.moving_placement.choose_rotation`); a placement given as a
    :class:`PlacementPoint` (the verification's random ones, a front row's own) is used
    as it is."""
    if placement is None:
        return None
    a, w = alpha_deg * DEG, chamfer_width_mm * MM
    if omega_rad_s is None and u is not None:
        omega_rad_s = omega_from_fraction(problem, a, w, k, u)
        if omega_rad_s is None:
            return None
    elif omega_rad_s is None:
        lim = omega_limits(problem, a, w, k)
        if lim.empty:
            return None
    x, y, elbow = placement.hole_x_m, placement.hole_y_m, placement.elbow
    objective = getattr(placement, "objective", None)
    if objective is None or not problem.moving_hole:
        d = Design(a, w, omega_rad_s, k, theta_deg * DEG, x, y, elbow, placement.theta4_rad)
        return evaluate_design(problem, d)
    # a rest placement of the table: turned about the base axis for this design's own
    # table velocities (:mod:`.moving_placement`)
    from .moving_placement import choose_rotation
    from .search_field import search_outcome

    if omega_rad_s is None:
        lim = omega_limits(problem, a, w, k)
        if lim.empty:
            return None
        omega_rad_s = problem.omega_fraction * lim.upper_rad_s
    so = search_outcome(problem, a, w, omega_rad_s, k, theta_deg * DEG)
    x, y, elbow = choose_rotation(problem, a, x, y, elbow, placement.theta4_rad,
                                  so.hole_velocities_m_s, so.contact_dirs_rad,
                                  objective=objective)
    d = Design(a, w, omega_rad_s, k, theta_deg * DEG, x, y, elbow, placement.theta4_rad)
    return evaluate_design(problem, d, outcome=so)


def point_row(problem: CoDesignProblem, r: DesignResult | None, stage: str, **extra) -> dict:
    """The flat row of a result (``feasible`` False with a reason when None)."""
    if r is None:
        return {"stage": stage, "feasible": False, "violations": "empty omega range", **extra}
    lim = r.limits
    up = problem.omega_fraction * lim.upper_rad_s
    u = (math.log(r.design.omega_rad_s / lim.lower_rad_s) / math.log(up / lim.lower_rad_s)
         if up > lim.lower_rad_s and r.design.omega_rad_s > 0 else 0.0)
    return {"stage": stage, **r.to_row(), "omega_fraction_log": u, **extra}


def objective_values(problem: CoDesignProblem, r: DesignResult | None) -> tuple[float, ...]:
    """The three objectives a solver minimises (penalties when not finite)."""
    if r is None:
        return (problem.t_max_s, PENALTY["Pn"], PENALTY["gamma"])
    t, pn, g = r.objectives
    return (min(t, problem.t_max_s) if math.isfinite(t) else problem.t_max_s,
            pn if math.isfinite(pn) else PENALTY["Pn"],
            g if math.isfinite(g) else PENALTY["gamma"])
