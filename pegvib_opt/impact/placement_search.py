"""Min–max hole placement by a bounded derivative-free search, for any impact law — the
placement under Stronge's law (issue 26), whose piecewise-smooth impact has no smooth
graph for the IPOPT epigraph NLP of :mod:`.placement`.

Reduction
---------
The worst case over the contact location φ ∈ [0, 2π) does not depend on θ1 (rotational
symmetry about the base axis), so the hole position enters only through its distance
``r`` from the base axis, i.e. through ``θ2 = branch · acos((r² − a1² − a2²) / (2 a1
a2))`` on each elbow branch; the decision space is ``(r, θ4)`` per branch, ``r`` in the
radii that the table rectangle and the θ2 margin both allow (a connected rectangle meets
every circle between its nearest and farthest point). With the contact on the joint-4
axis (``d_x = d_y = 0``) θ4 only turns the contact frame about the tool axis, a shift of
φ, so the continuous worst case does not depend on it either: the search is over ``r``
alone (θ4 = 0).

Search (:func:`search_placement`)
---------------------------------
1. a coarse grid (``n_radius`` radii × ``n_theta4`` angles × both branches) of the worst
   case over the problem's ``n_phi`` φ samples, every point one vectorised batch;
2. from the ``n_starts`` best grid points (the best of each branch first, then the next
   best not adjacent to a chosen one): compass (pattern) searches on the sampled worst
   case, in lockstep (every stencil of an iteration in one batch) — a 3×3 stencil (3
   points in 1-D) of spacing ``h``, move to the best, halve ``h`` when the centre is
   best, until ``h`` is below ``tol_r_m`` / ``tol_theta4_rad``;
3. the exchange method towards the continuous worst case: the worst of ``n_check`` dense
   φ at each search's point, where it exceeds the sampled worst by more than ``rtol``,
   joins the shared samples and the searches resume (spacing 1/8 of the grid step) until
   none does (``refine_converged``) or ``max_refine`` samples were added;
4. the worst case verified over the continuous φ (:func:`~.phi_worst.verified_worst`)
   at every search's point; the best is the optimum (the best sampled value is not
   always the best continuous one).

:func:`verify_placement` measures the gap to a *different and denser* search: a scipy
Nelder–Mead (a different method) on a doubled φ sampling shifted by half a sample
(different samples), from the optimum and from the best coarse-grid point of a doubled
grid, each ending with its own verified worst case; ``gap`` = the optimum's verified
worst case − the best of those (≤ 0: nothing beat it).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ModelError, ParameterError
from ..units import DEG
from .phi_worst import evaluate_phis, verified_worst
from .placement_problem import (
    PlacementOptimum,
    _feasible_region_check,
    _worst_full,
    annulus_and_rectangle,
    inverse_kinematics,
    worst_over_phi,
)

__all__ = ["search_placement", "verify_placement", "PlacementCheck", "feasible_radii", "hole_at_radius",
           "radial_placement_grid", "radial_map"]


def feasible_radii(problem) -> tuple[float, float]:
    """The hole distances from the base axis (m) that the table rectangle and the θ2
    margin both allow, ``(r_min, r_max)``; ParameterError when there are none."""
    _feasible_region_check(problem)
    r_lo, r_hi, d_min, d_max = annulus_and_rectangle(problem)
    lo, hi = max(r_lo, d_min), min(r_hi, d_max)
    if not lo <= hi:
        raise ParameterError(f"placement region: no hole distance in [{r_lo:.4g}, {r_hi:.4g}] m is in the rectangle")
    return lo, hi


def _theta2(problem, r, branch):
    prm = problem.cond.params
    a1, a2 = prm.a1_m, prm.a2_m
    c = (np.asarray(r, float) ** 2 - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    return branch * np.arccos(np.clip(c, -1.0, 1.0))


def hole_at_radius(problem, r: float) -> tuple[float, float]:
    """A point of the table rectangle at distance ``r`` from the base axis: the one
    nearest the rectangle's centre among 7,200 angles (any such point is as good: the
    worst case does not depend on θ1)."""
    (x0, x1), (y0, y1) = problem.x_range_m, problem.y_range_m
    th = np.linspace(-math.pi, math.pi, 7200, endpoint=False)
    x, y = r * np.cos(th), r * np.sin(th)
    tol = 1e-12 * max(1.0, r)
    inside = (x >= x0 - tol) & (x <= x1 + tol) & (y >= y0 - tol) & (y <= y1 + tol)
    if not inside.any():  # the circle only touches the rectangle at a corner or edge point
        k = int(np.argmin(np.hypot(np.clip(x, x0, x1) - x, np.clip(y, y0, y1) - y)))
        return float(np.clip(x[k], x0, x1)), float(np.clip(y[k], y0, y1))
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    d = np.where(inside, np.hypot(x - cx, y - cy), np.inf)
    k = int(np.argmin(d))
    return float(np.clip(x[k], x0, x1)), float(np.clip(y[k], y0, y1))


class _Objective:
    """The sampled worst case over φ at arrays of (r, θ4) on one branch, +inf where some
    sample is not a valid impact; counts the impacts evaluated."""

    def __init__(self, problem, branch, phis):
        self.problem, self.branch = problem, branch
        self.phis = np.asarray(phis, float)
        self.n_impacts = 0

    def __call__(self, r, t4):
        r, t4 = np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(t4, float))
        self.n_impacts += r.size * self.phis.size
        w = worst_over_phi(self.problem, _theta2(self.problem, r, self.branch), t4, self.phis)[0]
        return np.where(np.isfinite(w), w, np.inf)


def _worst_mixed(problem, r, t4, branch, phis):
    """Sampled worst case over ``phis`` at arrays of (r, θ4, branch), one batch; +inf
    where some sample is not a valid impact."""
    w = worst_over_phi(problem, _theta2(problem, r, 1) * branch, t4, phis)[0]
    return np.where(np.isfinite(w), w, np.inf)


def _compass(problem, pts, phis, h_r, h_t, lo, hi, tol_r, tol_t, one_d, max_iter=400):
    """Compass (pattern) searches from every start in ``pts`` (rows r, θ4, branch, value)
    in lockstep, all stencils of an iteration in one batch: a 3×3 (1-D: 3) stencil of
    spacing (h_r, h_t) per start; move to its best, halve the start's spacing when the
    centre is best; a start stops when its spacing is below the tolerances. Returns the
    final points, the iterations and the impacts evaluated."""
    pts = pts.copy()
    n = pts.shape[0]
    hr, ht = np.full(n, float(h_r)), np.full(n, float(h_t))
    dr = np.array([-1.0, 0.0, 1.0])
    dt = np.array([0.0]) if one_d else np.array([-1.0, 0.0, 1.0])
    DR, DT = (a.ravel() for a in np.meshgrid(dr, dt, indexing="ij"))
    m = DR.size
    iters, impacts = np.zeros(n, int), 0
    for _ in range(max_iter):
        act = np.nonzero((hr > tol_r) | (~one_d & (ht > tol_t)))[0]
        if act.size == 0:
            break
        R = np.clip(pts[act, 0:1] + hr[act, None] * DR[None], lo, hi)
        T = pts[act, 1:2] + ht[act, None] * DT[None]
        B = np.repeat(pts[act, 2:3], m, axis=1)
        vals = _worst_mixed(problem, R.ravel(), T.ravel(), B.ravel(), phis).reshape(act.size, m)
        impacts += vals.size * phis.size
        k = np.argmin(vals, axis=1)
        best = vals[np.arange(act.size), k]
        better = best < pts[act, 3] - 1e-15 * np.abs(pts[act, 3])
        iters[act] += 1
        mv, st = act[better], act[~better]
        pts[mv, 0], pts[mv, 1], pts[mv, 3] = R[better, k[better]], T[better, k[better]], best[better]
        hr[st] *= 0.5
        ht[st] *= 0.5
    return pts, iters, impacts


@dataclass(frozen=True)
class _Start:
    branch: int
    r: float
    t4: float
    value: float


def _grid(problem, lo, hi, n_radius, n_theta4, one_d):
    radii = np.linspace(lo, hi, n_radius)
    t4s = np.array([0.0]) if one_d else np.linspace(-math.pi, math.pi, n_theta4, endpoint=False)
    out = {}
    for branch in (1, -1):
        f = _Objective(problem, branch, problem.phis)
        R, T = np.meshgrid(radii, t4s, indexing="ij")
        out[branch] = (f(R.ravel(), T.ravel()).reshape(R.shape), f.n_impacts)
    return radii, t4s, out


def _pick_starts(radii, t4s, grids, n_starts, extra=()):
    """The best grid points, no two adjacent on the same branch (θ4 periodic)."""
    cand = []
    for branch, (Z, _) in grids.items():
        for i in range(Z.shape[0]):
            for j in range(Z.shape[1]):
                if np.isfinite(Z[i, j]):
                    cand.append((float(Z[i, j]), branch, i, j))
    cand.sort()
    nt = t4s.size
    # the best point of each branch first, then the next best not adjacent to a chosen one
    chosen = [next(c for c in cand if c[1] == b) for b in (1, -1) if any(c[1] == b for c in cand)]
    chosen = sorted(chosen)[:n_starts]
    for v, b, i, j in cand:
        if len(chosen) >= n_starts:
            break
        if any(b == cb and abs(i - ci) <= 1 and min(abs(j - cj), nt - abs(j - cj)) <= 1 for _, cb, ci, cj in chosen):
            continue
        chosen.append((v, b, i, j))
    starts = [_Start(b, float(radii[i]), float(t4s[j]), v) for v, b, i, j in chosen]
    return starts + list(extra)


def search_placement(problem, *, n_radius: int = 13, n_theta4: int = 12, n_starts: int = 4,
                     tol_r_m: float = 1e-6, tol_theta4_rad: float = 1e-5, n_check: int = 720,
                     max_refine: int = 10, rtol: float = 1e-6, extra_starts: tuple = ()):
    """Min–max placement by the derivative-free search of the module notes, under the
    problem's impact law (either). Returns a :class:`~.placement.PlacementOptimum`
    (``n_solves`` = starts searched, ``solve_time_s`` the whole search, ``starts`` one
    row per start with its sampled and verified worst case; ``starts.attrs["impacts"]``
    the impacts evaluated). ``extra_starts``: more starts ``(x_m, y_m, theta4_rad,
    branch)``."""
    t0 = time.perf_counter()
    n_radius = _v.positive_int("n_radius", n_radius)
    n_theta4 = _v.positive_int("n_theta4", n_theta4)
    n_starts = _v.positive_int("n_starts", n_starts)
    max_refine = _v.positive_int("max_refine", max_refine)
    n_check = _v.positive_int("n_check", n_check)
    if n_radius < 3:
        raise ParameterError(f"n_radius must be >= 3 (got {n_radius})")
    _v.positive("tol_r_m", tol_r_m)
    _v.positive("tol_theta4_rad", tol_theta4_rad)
    _v.positive("rtol", rtol)
    lo, hi = feasible_radii(problem)
    cond = problem.cond
    one_d = cond.dx_m == 0 and cond.dy_m == 0
    radii, t4s, grids = _grid(problem, lo, hi, n_radius, n_theta4, one_d)
    n_grid = sum(n for _, n in grids.values())
    extra = []
    for st in extra_starts:
        if len(st) != 4 or st[3] not in (1, -1, 1.0, -1.0):
            raise ParameterError(f"extra_starts entries must be (x_m, y_m, theta4_rad, branch=+1/-1) (got {st})")
        rr = min(max(math.hypot(st[0], st[1]), lo), hi)
        b = int(st[3])
        t4 = 0.0 if one_d else float(st[2])
        extra.append(_Start(b, rr, t4, float(_Objective(problem, b, problem.phis)(rr, t4)[0])))
    starts = _pick_starts(radii, t4s, grids, n_starts, extra)
    if not starts:
        raise ModelError("placement search: no point of the coarse grid is a valid impact at every phi sample")
    h_r0 = (hi - lo) / (n_radius - 1) if hi > lo else 0.0
    h_t0 = 2 * math.pi / n_theta4
    dense = np.arange(n_check) * 2 * math.pi / n_check
    pts0 = np.array([[st.r, st.t4, st.branch, st.value] for st in starts], float)
    pts, phis = pts0.copy(), problem.phis.copy()
    iters, impacts = np.zeros(len(starts), int), n_grid
    h_r, h_t, converged = h_r0, h_t0, False
    for _ in range(max_refine + 1):
        # the current values on the (possibly grown) sample set, then the searches
        pts[:, 3] = _worst_mixed(problem, pts[:, 0], pts[:, 1], pts[:, 2], phis)
        pts, it, imp = _compass(problem, pts, phis, h_r, h_t, lo, hi, tol_r_m, tol_theta4_rad, one_d)
        iters += it
        impacts += imp + pts.shape[0] * dense.size
        # exchange: the worst dense φ of every search not yet within rtol joins the samples
        new = []
        for r, t4, b, fval in pts:
            o = evaluate_phis(problem, float(_theta2(problem, r, 1) * b), t4, dense)
            fd = np.where(o["status"] != 0, np.inf, o["objective"])
            k = int(np.argmax(fd))
            if not fd[k] <= fval * (1 + rtol):
                new.append(dense[k])
        if not new:
            converged = True
            break
        if phis.size >= problem.n_phi + max_refine:
            break
        phis = np.unique(np.concatenate([phis, new]))[: problem.n_phi + max_refine]
        h_r, h_t = h_r0 / 8, h_t0 / 8
    # the continuous worst case of every distinct search result; the best is the optimum
    best, rows = None, []
    for i, (r, t4, b, fval) in enumerate(pts):
        t4w = float((t4 + math.pi) % (2 * math.pi) - math.pi)
        try:
            v = verified_worst(problem, float(_theta2(problem, r, 1) * b), t4w, n_check=n_check)
            vobj = v.objective
        except ModelError:
            v, vobj = None, math.inf
        impacts += 0 if v is None else v.n_evaluated
        rows.append({"branch": int(b), "r0_m": pts0[i, 0], "theta4_0_deg": pts0[i, 1] / DEG, "r_m": r,
                     "theta4_deg": t4w / DEG, "s": fval, "verified": vobj, "success": bool(np.isfinite(vobj)),
                     "status": f"compass search, {phis.size} phi" + ("" if converged else ", refine cap"),
                     "iterations": int(iters[i])})
        if v is not None and (best is None or v.objective < best[0].objective):
            best = (v, fval, int(b), float(r), t4w)
    if best is None:
        raise ModelError("placement search: no searched point is a valid impact at every phi")
    v, fval, branch, r, t4 = best
    starts_df = pd.DataFrame(rows)
    dt = time.perf_counter() - t0
    starts_df["solve_time_s"] = dt / len(rows)
    starts_df.attrs["impacts"] = impacts
    x, y = hole_at_radius(problem, r)
    t1, t2b = inverse_kinematics(x, y, cond.params, branch=branch)
    return PlacementOptimum(x, y, float(t1), float(t2b), t4, int(branch), v.objective, v.Pn_Ns, v.gamma_rad,
                            dt, float(starts_df.solve_time_s.mean()), len(starts_df), starts_df, int(phis.size),
                            fval, v.phi_rad, v.n_evaluated, converged, v.energy_gain)


@dataclass(frozen=True)
class PlacementCheck:
    """A placement optimum against a different, denser search (:func:`verify_placement`):
    ``other_objective`` its best verified worst case (the objective's unit) at radius
    ``other_radius_m``, θ4 ``other_theta4_rad`` and ``other_branch``; ``gap`` =
    optimum − other (> 0: the other search found a better placement by that much);
    ``impacts`` evaluated."""

    objective: float
    other_objective: float
    other_radius_m: float
    other_theta4_rad: float
    other_branch: int
    gap: float
    impacts: int

    @property
    def relative_gap(self) -> float:
        return self.gap / abs(self.objective) if self.objective else math.nan


def verify_placement(problem, optimum, *, n_radius: int = 19, n_theta4: int = 16, n_check: int = 720,
                     max_evaluations: int = 100) -> PlacementCheck:
    """The optimum against a different and denser search (module notes): scipy
    Nelder–Mead (bounded) on 2·n_phi φ samples shifted by half a sample, from the
    optimum and from the best point of an ``n_radius`` × ``n_theta4`` grid (both
    branches) of the same sampled worst case, at most ``max_evaluations`` each; each
    result's worst case verified over the continuous φ."""
    from scipy.optimize import minimize

    lo, hi = feasible_radii(problem)
    cond = problem.cond
    one_d = cond.dx_m == 0 and cond.dy_m == 0
    K = 2 * problem.n_phi
    phis = (np.arange(K) + 0.5) * 2 * math.pi / K
    radii = np.linspace(lo, hi, _v.positive_int("n_radius", n_radius))
    t4s = np.array([0.0]) if one_d else np.linspace(-math.pi, math.pi, _v.positive_int("n_theta4", n_theta4),
                                                     endpoint=False)
    impacts = 0
    best_grid = None
    for branch in (1, -1):
        f = _Objective(problem, branch, phis)
        R, T = np.meshgrid(radii, t4s, indexing="ij")
        Z = f(R.ravel(), T.ravel())
        impacts += f.n_impacts
        k = int(np.argmin(Z))
        if np.isfinite(Z[k]) and (best_grid is None or Z[k] < best_grid[0]):
            best_grid = (float(Z[k]), branch, float(R.ravel()[k]), float(T.ravel()[k]))
    starts = [(optimum.branch, math.hypot(optimum.x_m, optimum.y_m), optimum.theta4_rad)]
    if best_grid is not None:
        starts.append(best_grid[1:])
    found = []
    for branch, r0, t40 in starts:
        f = _Objective(problem, branch, phis)
        if one_d:
            res = minimize(lambda z, f=f: float(f(z[0], 0.0)[0]), [min(max(r0, lo), hi)], method="Nelder-Mead",
                           bounds=[(lo, hi)], options={"maxfev": max_evaluations, "xatol": 1e-7, "fatol": 1e-12,
                                                       "initial_simplex": [[min(max(r0, lo), hi)],
                                                                           [min(max(r0, lo), hi) - 0.01 * (hi - lo)]]})
            r, t4 = float(res.x[0]), 0.0
        else:
            res = minimize(lambda z, f=f: float(f(z[0], z[1])[0]), [min(max(r0, lo), hi), t40], method="Nelder-Mead",
                           bounds=[(lo, hi), (None, None)], options={"maxfev": max_evaluations, "xatol": 1e-7,
                                                                    "fatol": 1e-12})
            r, t4 = float(res.x[0]), float(res.x[1])
        impacts += f.n_impacts
        t2 = float(_theta2(problem, r, branch))
        try:
            v = verified_worst(problem, t2, t4, n_check=n_check)
        except ModelError:
            continue
        impacts += v.n_evaluated
        found.append((v.objective, r, t4, branch))
    if not found:
        raise ModelError("placement check: the other search found no valid placement")
    other = min(found)
    return PlacementCheck(optimum.worst_objective, other[0], other[1],
                          float((other[2] + math.pi) % (2 * math.pi) - math.pi), int(other[3]),
                          optimum.worst_objective - other[0], impacts)


def radial_placement_grid(problem, *, n_radius: int = 81, n_theta4: int = 24) -> pd.DataFrame:
    """The worst case over the ``n_phi`` φ samples on ``n_radius`` hole distances from
    the base axis (the feasible ones, :func:`feasible_radii`) × θ4 (one value, 0, with
    the contact on the joint-4 axis) × both elbow branches: the same columns as
    :func:`~.placement.placement_grid` with ``r_m`` instead of x, y (the worst case does
    not depend on θ1, so this is the whole information of a workspace map at a
    fraction of its impacts)."""
    lo, hi = feasible_radii(problem)
    one_d = problem.cond.dx_m == 0 and problem.cond.dy_m == 0
    radii = np.linspace(lo, hi, _v.positive_int("n_radius", n_radius))
    t4s = np.array([0.0]) if one_d else np.linspace(-math.pi, math.pi, _v.positive_int("n_theta4", n_theta4),
                                                     endpoint=False)
    frames = []
    for branch in (1, -1):
        R, T = (a.ravel() for a in np.meshgrid(radii, t4s, indexing="ij"))
        t2 = _theta2(problem, R, branch)
        w, wP, wg, gain = _worst_full(problem, t2, T)
        frames.append(pd.DataFrame({"r_m": R, "branch": branch, "theta4_deg": T / DEG, "theta2_deg": t2 / DEG,
                                    "worst_objective": w, "worst_Pn_Ns": wP, "worst_gamma_deg": wg / DEG,
                                    "energy_gain": gain}))
    df = pd.concat(frames, ignore_index=True)
    return df[np.isfinite(df.worst_objective)].reset_index(drop=True)


def radial_map(profile: pd.DataFrame, problem, n_xy: int, column: str = "worst_objective"):
    """A workspace map (x values, y values, Z with ``Z[i, j]`` at (x_j, y_i)) from a
    :func:`radial_placement_grid`: the best (over θ4 and elbow branch) worst case at each
    radius, linearly interpolated at each cell's distance from the base axis; NaN outside
    the feasible radii."""
    best = profile.groupby("r_m")[column].min()
    r, z = best.index.to_numpy(float), best.to_numpy(float)
    xs = np.linspace(*problem.x_range_m, n_xy)
    ys = np.linspace(*problem.y_range_m, n_xy)
    X, Y = np.meshgrid(xs, ys)
    rr = np.hypot(X, Y)
    Z = np.interp(rr, r, z)
    Z[(rr < r.min()) | (rr > r.max())] = np.nan
    return xs, ys, Z
