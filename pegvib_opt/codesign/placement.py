"""The hole placement of every α of the lattice with the hole at rest (issue 23, study time).

Why a scan, not one IPOPT NLP per α
-----------------------------------
With the hole at rest the worst case over the whole circle of contact locations φ does
not depend on θ1 (the whole arm rotated about the base axis: the impact is the same,
:func:`~pegvib_opt.impact.placement.worst_over_phi` already evaluates at θ1 = 0) and, for
a contact on the peg's axis (``dx_m = dy_m = 0``), not on θ4 either (turning the peg about
its own axis relabels φ). The min–max placement of
:func:`~pegvib_opt.impact.placement.optimise_placement` over (x, y, θ4) is then a problem
in θ2 alone, degenerate in the other two — which is why IPOPT needed ~10 s per α (two
NLP builds, ~24 solves of a singular problem). Here, per α and elbow branch:

1. a scan of |θ2| over [θ2_min, 180° − θ2_min] (``n_scan`` values) of the worst case over
   the problem's φ samples, one batched model call;
2. a bounded Brent refinement of the worst case over 72 φ in the bracket of the best
   scan point; the better of it and the best scan point (over 72 φ),
   of the better branch, *verified* over the continuous φ
   (:func:`~pegvib_opt.impact.phi_worst.verified_worst`, dense φ and zoom);
3. the invariance is checked, not assumed: the worst case over the φ samples at the
   optimum is re-evaluated at ``n_check_theta4`` values of θ4; when they differ by more than
   1e-9 relative (an off-axis contact, another robot), the α falls back to
   :func:`~pegvib_opt.codesign.solve.optimal_placement` (IPOPT over x, y, θ4).

The hole's position is the point of the circle r(θ2) nearest the centre of the table
rectangle's x range on y = 0 (any θ1 gives the same worst case at rest); θ4 = 0. The
directions θ1 and θ4 are not free with the hole *moving* (the table's velocities are
fixed in the base frame): :mod:`.moving_placement` chooses them per design.
The tests compare α = 20°, 45°, 70° with :func:`optimise_placement`: no worse beyond 1e-4
relative (measured: within 2.2e-5 on the default lattice; the Brent step minimises the
worst case over 72 φ, IPOPT the continuous one).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ..errors import ModelError
from ..units import DEG
from .definition import CoDesignProblem
from .search_space import Placement

__all__ = ["optimal_placement", "rest_placement", "rest_placements"]

_INVARIANCE_RTOL = 1e-9


def _problems(problem: CoDesignProblem, settings, alpha_rad: float):
    """The placement problem at α with the problem's law and its smooth (paper's) twin."""
    from ..impact.placement import PlacementProblem

    cond = replace(problem.cond, alpha_rad=alpha_rad)
    kw = dict(x_range_m=problem.x_range_m, y_range_m=problem.y_range_m,
              theta2_min_deg=problem.theta2_min_deg, n_phi=settings.placement_n_phi,
              objective=settings.placement_objective, Pn_ref_Ns=0.6, gamma_ref_rad=45 * DEG)
    return PlacementProblem(cond=cond, **kw)


def _position(problem: CoDesignProblem, theta2: float, branch: int):
    """A hole position (x, y) with |θ2| = ``theta2`` inside the table rectangle: on the
    circle of radius r(θ2), the point nearest (x-centre, 0), else the first inside
    point found on the circle; None when the circle misses the rectangle."""
    prm = problem.cond.params
    r = math.sqrt(prm.a1_m ** 2 + prm.a2_m ** 2 + 2 * prm.a1_m * prm.a2_m * math.cos(theta2))
    (x0, x1), (y0, y1) = problem.x_range_m, problem.y_range_m
    cx = 0.5 * (x0 + x1)
    ang = np.linspace(-math.pi, math.pi, 3601)
    X, Y = r * np.cos(ang), r * np.sin(ang)
    inside = (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)
    if not inside.any():
        return None
    d = np.where(inside, np.hypot(X - cx, Y), np.inf)
    j = int(np.argmin(d))
    return float(X[j]), float(Y[j])


_DENSE = np.arange(72) * 2 * math.pi / 72


def _worst_dense(pp, t2, t4, phis=_DENSE):
    from ..impact.placement import worst_over_phi

    w, _, _ = worst_over_phi(pp, np.array([t2]), np.array([t4]), phis)
    return float(w[0]) if np.isfinite(w[0]) else math.inf


def _worst_verified(pp, t2, t4):
    from ..impact.phi_worst import verified_worst

    try:
        return verified_worst(pp, t2, t4).objective
    except ModelError:
        return math.inf


def optimal_placement(problem: CoDesignProblem, alpha_rad: float, settings=None) -> Placement:
    """Min–max hole placement for chamfer angle α by IPOPT (``settings``: a
    :class:`~.search_space.SolverSettings`, default one)
    (:func:`~pegvib_opt.impact.placement.optimise_placement`) within the problem's table
    rectangle and θ2 margin. Raises :class:`ModelError` when IPOPT converges from no start.

    Under ``impact_law = "stronge"`` the placement NLP (smooth CasADi graph) is solved
    with the paper's law at μ' = μ and the worst case of that placement re-verified
    under Stronge's law (its ``worst_objective``): on the joint-4 axis the two laws' min-max
    placements differ by 0.4 mm and Stronge's worst Pn at the paper's optimum is within
    1e-7 N s of its own optimum (``law_comparison.csv`` of ``study-impact``)."""
    from ..impact.placement import PlacementProblem, optimise_placement
    from .search_space import SolverSettings

    settings = SolverSettings() if settings is None else settings
    cond = replace(problem.cond, alpha_rad=alpha_rad)
    law = cond.impact_law
    kw = dict(x_range_m=problem.x_range_m, y_range_m=problem.y_range_m,
              theta2_min_deg=problem.theta2_min_deg, n_phi=settings.placement_n_phi,
              objective=settings.placement_objective, Pn_ref_Ns=0.6, gamma_ref_rad=45 * DEG)
    smooth = cond if law == "paper" else replace(cond, impact_law="paper", mu_prime=None)
    opt = optimise_placement(PlacementProblem(cond=smooth, **kw), n_starts=settings.placement_n_starts,
                             seed=settings.seed)
    worst = opt.worst_objective
    if law != "paper":
        from ..impact.phi_worst import verified_worst

        worst = verified_worst(PlacementProblem(cond=cond, **kw), opt.theta2_rad, opt.theta4_rad).objective
    return Placement(float(alpha_rad), opt.x_m, opt.y_m, opt.branch, opt.theta4_rad,
                     worst, opt.solve_time_s)


def rest_placement(problem: CoDesignProblem, settings, alpha_deg: float, *,
                   n_scan: int = 31, n_check_theta4: int = 4) -> Placement | None:
    """The rest placement of one α (see the module docstring); None when no θ2 of the
    range gives a valid impact at every φ (then every design with this α is
    infeasible). Pure (for joblib and the cache)."""
    from scipy.optimize import minimize_scalar

    from ..impact.placement import worst_over_phi

    t0 = time.perf_counter()
    a = float(alpha_deg) * DEG
    pp = _problems(problem, settings, a)
    lo, hi = problem.theta2_min_deg * DEG, math.pi - problem.theta2_min_deg * DEG
    # only θ2 whose circle meets the table rectangle
    grid = np.linspace(lo, hi, int(n_scan))
    grid = grid[[_position(problem, t, 1) is not None for t in grid]]
    best = None
    for branch in (1, -1):
        if grid.size == 0:
            break
        w, _, _ = worst_over_phi(pp, branch * grid, np.zeros(grid.size))
        w = np.where(np.isfinite(w), w, np.inf)
        i = int(np.argmin(w))
        if not math.isfinite(w[i]):
            continue
        step = (hi - lo) / (int(n_scan) - 1)
        b0, b1 = max(lo, grid[i] - step), min(hi, grid[i] + step)
        res = minimize_scalar(lambda t, br=branch: _worst_dense(pp, br * t, 0.0),
                              bounds=(b0, b1), method="bounded", options={"xatol": 1e-8})
        cands = [(_worst_dense(pp, branch * float(res.x), 0.0), float(res.x)),
                 (_worst_dense(pp, branch * grid[i], 0.0), float(grid[i]))]
        f, t2 = min(cands)
        if _position(problem, t2, branch) is None:
            f, t2 = cands[1]
        if math.isfinite(f) and (best is None or f < best[0] - 1e-15):
            best = (f, t2, branch)
    if best is None:
        return None
    _, t2, branch = best
    f = _worst_verified(pp, branch * t2, 0.0)
    if not math.isfinite(f):
        return None
    t4s = np.linspace(-math.pi, math.pi, int(n_check_theta4), endpoint=False)[1:]
    ref = _worst_dense(pp, branch * t2, 0.0, pp.phis)
    other = [_worst_dense(pp, branch * t2, float(t4), pp.phis) for t4 in t4s]
    if any(not abs(o - ref) <= _INVARIANCE_RTOL * abs(ref) for o in other):
        try:
            return replace(optimal_placement(problem, a, settings),
                           objective=settings.placement_objective)
        except ModelError:
            return None
    x, y = _position(problem, t2, branch)
    # the elbow branch whose θ2 has the sign of ``branch`` at (x, y)
    return Placement(a, x, y, int(branch), 0.0, float(f), time.perf_counter() - t0,
                     settings.placement_objective)


def rest_placements(problem: CoDesignProblem, settings, alphas_deg) -> list[Placement | None]:
    """:func:`rest_placement` of several α (one joblib task, cached as one)."""
    return [rest_placement(problem, settings, float(a)) for a in alphas_deg]
