"""Exhaustive check of a reported front on a coarser grid (issue 11, item 3).

The grid is the product α × w × k × θ for the search and, for each α, a grid of hole
placements (positions × θ4 × both elbow branches, by
:func:`~pegvib_opt.impact.placement.placement_grid`) for the impact. ω is the largest
feasible one (closed form, as in the solver). Because the engagement time depends on
(α, w, k, θ) and Pn, γ on (α, placement) only, the grid's objective vectors at one α
are exactly the pairs (time, (Pn, γ)) of the two sub-grids, and only the smallest
feasible time at that α can matter for dominance: the check is exhaustive over the
whole product without enumerating it.

Tolerance (stated): a grid point *dominates a front point f beyond* ``rtol`` when it is
no worse in every objective up to ties (``g_i ≤ f_i (1 + tie_rtol)``; ``tie_rtol`` = 0.5 %
by default, above the φ-sampling error of the worst case: with 72 samples it moves with
θ4 by up to ~0.04 % in Pn and ~0.15 % in γ) and better by more than ``rtol`` in at least one (``g_j ≤ f_j (1 − rtol)``). ``eps_rel`` is the multiplicative
ε-indicator, min over grid points of max_i (g_i − f_i)/f_i: negative means some grid
point is better in *every* objective by at least −eps_rel.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..impact.placement import PlacementProblem, placement_grid
from ..paths.trajectories import LissajousPath
from ..search.coverage import first_hit_times, summarise_engagement_times
from ..search.vibration import amplitudes
from ..units import DEG, MM
from .pareto import pareto_mask
from .problem import FEASIBILITY_TOL, STATISTICS, CoDesignProblem, omega_limits

__all__ = ["search_grid_chunk", "impact_grid_chunk", "phase_field", "dominance_check", "grid_front"]


def search_grid_chunk(problem: CoDesignProblem, chamfer_width_mm: float, alphas_deg, ks,
                      thetas_deg) -> pd.DataFrame:
    """Feasible search designs of one chamfer width (a pure function of its arguments, for
    joblib): every (α, k, θ) of the grid whose parts fit, whose ω range is not empty and
    whose statistic is finite, with ω at its upper limit. Columns alpha_deg,
    chamfer_width_mm, chamfer_height_mm, k, theta_deg, omega_rad_s, time_s.

    T and the amplitudes depend on w only, and the first-hit field of a Lissajous path
    scales exactly as 1/ω, so the field is computed once per (k, θ) in phase units (ω = 1,
    horizon ω_top·t_max) and divided by each α's ω; offsets hit after ``t_max_s`` count as
    not engaged, as in :func:`~pegvib_opt.codesign.problem.search_statistics` (tested
    equal). For ``statistic = "worst"`` the time is the guaranteed upper bound
    ``worst_upper_s`` (the field of the half-cell-shrunk box, also in phase units), the
    solver's objective; without it every grid point would read ``inf`` and drop out."""
    w = chamfer_width_mm * MM
    w_lo, w_hi = problem.chamfer_width_range_m
    if max(w_lo - w, w - w_hi) / MM > FEASIBILITY_TOL:
        return pd.DataFrame(columns=_SEARCH_COLUMNS)
    q = STATISTICS[problem.statistic]
    alphas = [a for a in np.asarray(alphas_deg, float)
              if (w * math.tan(a * DEG) - problem.chamfer_height_max_m) / MM <= FEASIBILITY_TOL]
    rows = []
    for k in np.asarray(ks, float):
        oms = {}
        for a in alphas:
            lim = omega_limits(problem, a * DEG, w, float(k))
            if not lim.empty:
                oms[a] = problem.omega_fraction * lim.upper_rad_s
        if not oms:
            continue
        top = max(oms.values())
        for th in np.asarray(thetas_deg, float):
            tau, tau_up = phase_field(problem, w, float(k), th * DEG, top * problem.t_max_s,
                                      upper=problem.statistic == "worst")
            for a, om in oms.items():
                f = tau / om
                f[f > problem.t_max_s] = np.inf
                fu = None
                if tau_up is not None:
                    fu = tau_up / om
                    fu[fu > problem.t_max_s] = np.inf
                s = summarise_engagement_times(f, t_max_s=problem.t_max_s, f_upper=fu)
                short = (1 - s.fraction_engaged) - (1 - q) if q < 1 else 1 - s.fraction_engaged
                t = {"p95": s.p95_s, "median": s.median_s, "mean": s.mean_s,
                     "worst": s.worst_s}[problem.statistic]
                if short > FEASIBILITY_TOL or not math.isfinite(t):
                    continue
                rows.append({"alpha_deg": a, "chamfer_width_mm": chamfer_width_mm,
                             "chamfer_height_mm": w * math.tan(a * DEG) / MM, "k": float(k),
                             "theta_deg": float(th), "omega_rad_s": om, "time_s": t})
    return pd.DataFrame(rows, columns=_SEARCH_COLUMNS)


_SEARCH_COLUMNS = ["alpha_deg", "chamfer_width_mm", "chamfer_height_mm", "k", "theta_deg",
                   "omega_rad_s", "time_s"]


def phase_field(problem: CoDesignProblem, chamfer_width_m: float, k: float, theta_rad: float,
                horizon_rad: float, *, upper: bool = False):
    """First-hit field in phase units (rad of ωt; ``inf`` beyond ``horizon_rad``) of the
    path of a chamfer width (α does not enter), at the problem's resolution. With
    ``upper`` returns ``(field, field of the box shrunk by half a cell)`` — the upper end
    of the worst-case bracket, as in :func:`~pegvib_opt.search.coverage.engagement_times`
    — else ``(field, None)``."""
    ph = problem.peg_hole(math.pi / 4, chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    path = LissajousPath(amp.a_m, amp.b_m, 1.0, k, theta_rad)
    res = tol.tx_m / problem.resolution_div
    x, y, f = first_hit_times(path, tol, problem.uncertainty, t_max_s=horizon_rad,
                              resolution_m=res)
    if not upper:
        return f, None
    x0, x1, y0, y1 = problem.uncertainty.bounds_m  # cell sides as in coverage._grid
    hx, hy = (x1 - x0) / x.size, (y1 - y0) / y.size
    _, _, fu = first_hit_times(path, tol, problem.uncertainty, t_max_s=horizon_rad,
                               resolution_m=res, grow_m=(-hx / 2, -hy / 2))
    return f, fu


def impact_grid_chunk(problem: CoDesignProblem, alpha_deg: float, *, n_xy: int = 21,
                      n_theta4: int = 4) -> pd.DataFrame:
    """Feasible placements at one α: worst case over the problem's φ samples on the
    placement grid (reachable, θ2 margin, valid impacts), γ ≤ escape angle. Columns
    alpha_deg, x_m, y_m, branch, theta4_deg, worst_Pn_Ns, worst_gamma_deg."""
    from dataclasses import replace

    cond = replace(problem.cond, alpha_rad=alpha_deg * DEG)
    prob = PlacementProblem(cond=cond, x_range_m=problem.x_range_m, y_range_m=problem.y_range_m,
                            theta2_min_deg=problem.theta2_min_deg, n_phi=problem.n_phi)
    g = placement_grid(prob, n_xy=_v.positive_int("n_xy", n_xy),
                       n_theta4=_v.positive_int("n_theta4", n_theta4))
    g = g[(g.worst_gamma_deg - problem.gamma_escape_rad / DEG) <= FEASIBILITY_TOL]
    return g.assign(alpha_deg=alpha_deg)[["alpha_deg", "x_m", "y_m", "branch", "theta4_deg",
                                          "worst_Pn_Ns", "worst_gamma_deg"]].reset_index(drop=True)


def _per_alpha(search: pd.DataFrame, impact: pd.DataFrame):
    """(α, best search row, impact rows) for every α with both feasible."""
    out = []
    for a, s in search.groupby("alpha_deg"):
        im = impact[np.isclose(impact.alpha_deg, a)]
        if len(s) and len(im):
            out.append((a, s.loc[s.time_s.idxmin()], im))
    return out


def dominance_check(front: pd.DataFrame, columns, search: pd.DataFrame, impact: pd.DataFrame,
                    *, rtol: float = 0.02, tie_rtol: float = 5e-3) -> pd.DataFrame:
    """One row per front point: ``eps_rel`` (see the module docstring), whether a grid
    point dominates it beyond ``rtol``, and the grid point with the largest such
    improvement (its variables and objectives, ``grid_*``)."""
    rtol = _v.in_range("rtol", rtol, 0.0, 1.0)
    tie = _v.in_range("tie_rtol", tie_rtol, 0.0, 1.0)
    cols = list(columns)
    groups = _per_alpha(search, impact)
    rows = []
    for i, f in enumerate(front[cols].to_numpy(float)):
        eps, best = math.inf, None
        for a, srow, im in groups:
            G = np.column_stack([np.full(len(im), srow.time_s), im.worst_Pn_Ns.to_numpy(),
                                 im.worst_gamma_deg.to_numpy()])
            rel = (G - f) / np.abs(f)
            eps = min(eps, float(rel.max(axis=1).min()))
            no_worse = np.all(G <= f * (1 + tie), axis=1)
            gain = np.where(no_worse, (-rel).max(axis=1), -np.inf)
            j = int(np.argmax(gain))
            if gain[j] > rtol and (best is None or gain[j] > best[0]):
                best = (float(gain[j]), a, srow, im.iloc[j], G[j])
        r = {"front_index": i, **{c: f[n] for n, c in enumerate(cols)}, "eps_rel": eps,
             "rtol": rtol, "tie_rtol": tie, "dominated_beyond_rtol": best is not None}
        if best is not None:
            gain, a, srow, irow, G = best
            r.update({"grid_best_gain_rel": gain, "grid_alpha_deg": a,
                      "grid_chamfer_width_mm": srow.chamfer_width_mm, "grid_k": srow.k,
                      "grid_theta_deg": srow.theta_deg, "grid_omega_rad_s": srow.omega_rad_s,
                      "grid_hole_x_m": irow.x_m, "grid_hole_y_m": irow.y_m,
                      "grid_elbow": int(irow.branch), "grid_theta4_deg": irow.theta4_deg,
                      **{f"grid_{c}": G[n] for n, c in enumerate(cols)}})
        rows.append(r)
    return pd.DataFrame(rows)


def grid_front(search: pd.DataFrame, impact: pd.DataFrame, columns) -> pd.DataFrame:
    """The non-dominated points of the grid (per α only its fastest search design can be
    on it), with the variables of both halves."""
    cols = list(columns)
    parts = []
    for _, srow, im in _per_alpha(search, impact):
        im = im[pareto_mask(im[["worst_Pn_Ns", "worst_gamma_deg"]].to_numpy(float))]
        d = im.rename(columns={"x_m": "hole_x_m", "y_m": "hole_y_m", "branch": "elbow"}).copy()
        for c in ("chamfer_width_mm", "chamfer_height_mm", "k", "theta_deg", "omega_rad_s"):
            d[c] = srow[c]
        d[cols[0]] = srow.time_s
        parts.append(d)
    if not parts:
        return pd.DataFrame(columns=["alpha_deg", *cols])
    allp = pd.concat(parts, ignore_index=True)
    return allp[pareto_mask(allp[cols].to_numpy(float))].sort_values(cols).reset_index(drop=True)
