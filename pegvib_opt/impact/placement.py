"""Min–max hole placement for the SCARA impact model (IPOPT through ``casadi.nlpsol``).

* :func:`optimise_placement` — choose the hole position ``(x, y)`` in a rectangle of the
  table (within the reachable annulus, inverse kinematics on both elbow branches) and
  ``θ4`` to minimise the *worst case* over the contact location φ: an epigraph variable
  ``s`` with ``f(φ_k) ≤ s`` for ``n_phi`` samples of φ ∈ [0, 2π); multistart.
  :func:`refine_placement` refines it by the exchange method towards the continuous
  worst case; :func:`worst_over_phi` evaluates the worst case over given φ samples and
  :func:`placement_grid` on a dense grid (for maps and to check the NLP).

The worst case over φ does not depend on θ1 (rotational symmetry about the base axis),
and with the contact on the joint-4 axis (``d_x = d_y = 0``) not on θ4 either: then
only the distance of the hole from the base axis matters. The configuration problem
(:mod:`.configuration`) is re-exported here for backward compatibility.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import casadi as ca
import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ModelError, ParameterError
from ..units import DEG
from .configuration import (  # noqa: F401  (re-exported)
    _IPOPT,
    ConfigurationBounds,
    ConfigurationOptimum,
    ImpactConditions,
    _eval,
    _objective_check,
    configuration_grid,
    objective_value,
    optimise_configuration,
    pareto_front,
    require_smooth_law,
)
from .model import ENERGY_RTOL
from .nominal import D3_NOMINAL_M
from .phi_worst import evaluate_phis, verified_worst
from .placement_problem import (  # noqa: F401  (re-exported)
    PlacementOptimum,
    PlacementProblem,
    _feasible_region_check,
    _worst,
    _worst_full,
    inverse_kinematics,
    worst_over_phi,
)
from .scara import scara_impact_model

__all__ = [
    "ImpactConditions",
    "ConfigurationBounds",
    "ConfigurationOptimum",
    "PlacementProblem",
    "PlacementOptimum",
    "optimise_configuration",
    "pareto_front",
    "configuration_grid",
    "optimise_placement",
    "refine_placement",
    "placement_grid",
    "inverse_kinematics",
    "worst_over_phi",
    "placement_map",
]


# ---------------------------------------------------------------------------- placement
def placement_grid(problem: PlacementProblem = PlacementProblem(), *, n_xy: int = 41,  # noqa: B008 (frozen)
                   n_theta4: int = 24) -> pd.DataFrame:
    """Worst case over the ``n_phi`` φ samples on a grid of hole positions (reachable,
    within the θ2 margin) × θ4 × both branches. Columns x_m, y_m, branch, theta4_deg,
    theta1_deg, theta2_deg, worst_objective, worst_Pn_Ns, worst_gamma_deg, energy_gain
    (some sample adds kinetic energy; paper's law only)."""
    prm = problem.cond.params
    xs = np.linspace(*problem.x_range_m, _v.positive_int("n_xy", n_xy))
    ys = np.linspace(*problem.y_range_m, n_xy)
    t4s = np.linspace(-math.pi, math.pi, _v.positive_int("n_theta4", n_theta4), endpoint=False)
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys))
    c = (X * X + Y * Y - prm.a1_m ** 2 - prm.a2_m ** 2) / (2 * prm.a1_m * prm.a2_m)
    cmax = math.cos(problem.theta2_min_deg * DEG)
    inside = np.abs(c) <= cmax
    X, Y = X[inside], Y[inside]
    if X.size == 0:
        raise ModelError(f"placement grid: none of the {n_xy}x{n_xy} hole positions is in the feasible annulus")
    frames = []
    for branch in (1, -1):
        t1, t2 = inverse_kinematics(X, Y, prm, branch=branch)
        T2, T4 = np.repeat(t2, t4s.size), np.tile(t4s, t2.size)
        w, wP, wg, gain = _worst_full(problem, T2, T4)
        frames.append(pd.DataFrame({
            "x_m": np.repeat(X, t4s.size), "y_m": np.repeat(Y, t4s.size), "branch": branch,
            "theta4_deg": T4 / DEG, "theta1_deg": np.repeat(t1, t4s.size) / DEG, "theta2_deg": T2 / DEG,
            "worst_objective": w, "worst_Pn_Ns": wP, "worst_gamma_deg": wg / DEG, "energy_gain": gain}))
    df = pd.concat(frames, ignore_index=True)
    return df[np.isfinite(df.worst_objective)].reset_index(drop=True)


def placement_map(grid: pd.DataFrame, column: str = "worst_objective"):
    """Best achievable worst case (over θ4 and elbow branch) at each hole position of a
    :func:`placement_grid`: (x values, y values, Z) with ``Z[i, j]`` at (x_j, y_i), NaN
    where the position is unreachable or too close to the stretched/folded arm."""
    best = grid.groupby(["x_m", "y_m"])[column].min().reset_index()
    xs, ys = np.unique(grid.x_m), np.unique(grid.y_m)
    Z = np.full((ys.size, xs.size), np.nan)
    ix, iy = np.searchsorted(xs, best.x_m), np.searchsorted(ys, best.y_m)
    Z[iy, ix] = best[column]
    return xs, ys, Z


def _placement_solver(problem: PlacementProblem, branch: int, n_slots: int):
    """IPOPT solver of the epigraph NLP on one elbow branch with ``n_slots`` φ samples as
    NLP parameters (with the strict friction law also ``K' ≤ K`` at every sample), built
    once: ``solve(z0, phis)`` takes up to ``n_slots`` samples and pads the rest with the
    first one (a repeated constraint changes nothing), so the exchange method re-solves
    without rebuilding the NLP and its derivatives."""
    cond, prm = problem.cond, problem.cond.params
    require_smooth_law(cond, "optimise_placement")
    a1, a2 = prm.a1_m, prm.a2_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    z = ca.SX.sym("z", 4)  # x, y, θ4, s
    X, Y, T4, S = z[0], z[1], z[2], z[3]
    c = (X * X + Y * Y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    m = scara_impact_model()
    K = int(n_slots)
    P = ca.SX.sym("phi", K)
    t2 = branch * ca.acos(ca.fmin(ca.fmax(c, -1 + 1e-12), 1 - 1e-12))
    t1 = ca.atan2(Y, X) - ca.atan2(a2 * ca.sin(t2), a1 + a2 * ca.cos(t2))
    q = ca.vertcat(t1, t2, D3_NOMINAL_M, T4)
    res = m.function.map(K)(ca.repmat(q, 1, K), ca.repmat(ca.DM(cond.qd), 1, K), cond.alpha_rad,
                            P.T, cond.dx_m, cond.dy_m, cond.e, cond.mu, cond.mup,
                            ca.repmat(ca.DM(prm.vector()), 1, K))
    out = dict(zip(m.output_names, res, strict=True))
    f = problem.combine(out["Pn"], out["gamma"])
    g = [c, (f - S).T, out["den"].T]
    lbg = [-cmax] + [-ca.inf] * K + [1e-12] * K
    ubg = [cmax] + [0.0] * K + [ca.inf] * K
    if not cond.allow_energy_gain:
        g.append((out["K_post"] - out["K_pre"] * (1 + ENERGY_RTOL)).T)
        lbg += [-ca.inf] * K
        ubg += [0.0] * K
    solver = ca.nlpsol("place", "ipopt", {"x": z, "f": S, "g": ca.vertcat(*g), "p": P}, _IPOPT)
    lbx = [problem.x_range_m[0], problem.y_range_m[0], -2 * math.pi, -ca.inf]
    ubx = [problem.x_range_m[1], problem.y_range_m[1], 2 * math.pi, ca.inf]

    def solve(z0, phis):
        phis = np.asarray(phis, float)
        if not 1 <= phis.size <= K:
            raise ModelError(f"placement solver: {phis.size} phi samples for {K} slots")
        pv = np.concatenate([phis, np.full(K - phis.size, phis[0])])
        t0 = time.perf_counter()
        r = solver(x0=z0, p=pv, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        dt = time.perf_counter() - t0
        st = solver.stats()
        zv = np.array(r["x"]).ravel()
        zv[:2] = np.clip(zv[:2], lbx[:2], ubx[:2])  # IPOPT relaxes bounds by ~1e-8
        return zv, bool(st["success"]), st["return_status"], int(st["iter_count"]), dt

    return solve


def _joints(problem, zv, branch):
    t1, t2 = inverse_kinematics(zv[0], zv[1], problem.cond.params, branch=branch)
    return float(t1), float(t2), float((zv[2] + math.pi) % (2 * math.pi) - math.pi)


def _optimum(problem, zv, branch, phis, dt, starts, n_phi_used, *, n_check, converged=True):
    """The optimum at ``zv`` with its worst case verified over the continuous φ."""
    t1, t2, t4 = _joints(problem, zv, branch)
    ws, _, _ = worst_over_phi(problem, np.array([t2]), np.array([t4]), phis)
    v = verified_worst(problem, t2, t4, n_check=n_check)
    return PlacementOptimum(float(zv[0]), float(zv[1]), t1, t2, t4, int(branch),
                            v.objective, v.Pn_Ns, v.gamma_rad, dt, float(starts.solve_time_s.mean()),
                            len(starts), starts, n_phi_used, float(ws[0]), v.phi_rad, v.n_evaluated,
                            converged, v.energy_gain)



def optimise_placement(problem: PlacementProblem = PlacementProblem(), *, n_starts: int = 6,  # noqa: B008 (frozen)
                       seed: int = 0, refine: bool = True, n_check: int = 720,
                       max_refine: int = 10, max_draws: int = 200,
                       extra_starts: tuple = ()) -> PlacementOptimum:
    """Min–max placement. Under Stronge's law (``problem.cond.impact_law ==
    "stronge"``) by the bounded derivative-free search of :mod:`.placement_search`
    (``n_starts`` compass searches from the best points of a coarse grid; ``seed``,
    ``refine`` and ``max_draws`` unused there: the exchange refinement always runs).
    Under the paper's law by IPOPT: variables (x, y, θ4, s), minimise s subject to
    f(x, y, θ4; φ_k) ≤ s for every φ sample, |cos θ2| ≤ cos(θ2_min) (reachable, away from
    singularities) and the table rectangle; θ2 from IK on each elbow branch. ``n_starts``
    seeded random starts per branch, each drawn in the feasible region (at most
    ``max_draws`` draws per start, else :class:`ModelError`; an unreachable rectangle is a
    :class:`ParameterError` before any work). The best converged solution is refined by
    the exchange method (``refine``, :func:`refine_placement`, at most ``max_refine``
    re-solves) and its worst case **verified** over the continuous φ
    (:func:`~.phi_worst.verified_worst` with ``n_check`` dense angles). With ``refine``
    the best converged solution of each elbow branch is refined and the one with the
    lower verified worst case returned (the best sampled optimum is not always the best
    continuous one). ``extra_starts``: more starts ``(x_m, y_m, theta4_rad, branch)``,
    e.g. the best point of a :func:`placement_grid`. Long because it is one pipeline
    (validate, seeded feasible starts per branch, IPOPT solves, refine and verify the
    best of each branch) whose steps share the start and solution lists; each heavy
    step is already its own function."""
    n_starts = _v.positive_int("n_starts", n_starts)
    max_draws = _v.positive_int("max_draws", max_draws)
    max_refine = _v.positive_int("max_refine", max_refine)
    if not isinstance(refine, bool):
        raise ParameterError(f"refine must be True or False (got {refine!r})")
    _feasible_region_check(problem)
    if problem.cond.impact_law != "paper":
        # Stronge's piecewise-smooth law has no smooth graph for the epigraph NLP: the
        # bounded derivative-free search over (hole radius, θ4), same verified worst case
        from .placement_search import search_placement

        return search_placement(problem, n_starts=n_starts, n_check=n_check, max_refine=max_refine,
                                extra_starts=extra_starts)
    prm = problem.cond.params
    a1, a2 = prm.a1_m, prm.a2_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    rng = np.random.default_rng(seed)
    rows, per_branch, solvers = [], {}, {}
    extra = [tuple(float(v) for v in st) for st in extra_starts]
    for st in extra:
        if len(st) != 4 or st[3] not in (1.0, -1.0):
            raise ParameterError(f"extra_starts entries must be (x_m, y_m, theta4_rad, branch=+1/-1) (got {st})")
    for branch in (1, -1):
        solve = _placement_solver(problem, branch, problem.n_phi + (max_refine if refine else 0))
        solvers[branch] = solve
        for x0, y0, t40, _ in (st for st in extra if st[3] == branch):
            _, t20 = inverse_kinematics(x0, y0, prm, branch=branch)
            w0, _, _ = worst_over_phi(problem, np.array([t20]), np.array([t40]))
            if np.isfinite(w0[0]):
                zv, ok, status, iters, dt = solve([x0, y0, t40, float(w0[0])], problem.phis)
                rows.append({"branch": branch, "x0_m": x0, "y0_m": y0, "theta4_0_deg": t40 / DEG,
                             "x_m": zv[0], "y_m": zv[1], "theta4_deg": zv[2] / DEG, "s": zv[3],
                             "success": ok, "status": f"extra start: {status}", "iterations": iters,
                             "solve_time_s": dt})
                if ok and (branch not in per_branch or zv[3] < per_branch[branch][0] - 1e-12):
                    per_branch[branch] = (zv[3], branch, zv, dt)
        n_done, n_draws = 0, 0
        while n_done < n_starts:
            n_draws += 1
            if n_draws > max_draws * n_starts:
                raise ModelError(
                    f"placement optimisation: found {n_done} of {n_starts} valid starts on branch {branch} in "
                    f"{n_draws - 1} draws (a start must be in the feasible region and give a valid impact at "
                    "every phi sample); enlarge the region, lower theta2_min_deg or raise max_draws")
            x0, y0 = rng.uniform(*problem.x_range_m), rng.uniform(*problem.y_range_m)
            c0 = (x0 * x0 + y0 * y0 - a1 * a1 - a2 * a2) / (2 * a1 * a2)
            if abs(c0) > cmax:
                continue  # start inside the feasible region
            t40 = rng.uniform(-math.pi, math.pi)
            _, t20 = inverse_kinematics(x0, y0, prm, branch=branch)
            w0, _, _ = worst_over_phi(problem, np.array([t20]), np.array([t40]))
            if not np.isfinite(w0[0]):
                continue
            zv, ok, status, iters, dt = solve([x0, y0, t40, float(w0[0])], problem.phis)
            n_done += 1
            rows.append({"branch": branch, "x0_m": x0, "y0_m": y0, "theta4_0_deg": t40 / DEG,
                         "x_m": zv[0], "y_m": zv[1], "theta4_deg": zv[2] / DEG, "s": zv[3],
                         "success": ok, "status": status, "iterations": iters, "solve_time_s": dt})
            if ok and (branch not in per_branch or zv[3] < per_branch[branch][0] - 1e-12):
                per_branch[branch] = (zv[3], branch, zv, dt)
    starts = pd.DataFrame(rows)
    if not per_branch:
        raise ModelError("placement optimisation: IPOPT converged from no start")
    best = min(per_branch.values(), key=lambda b: b[0])
    if not refine:
        _, branch, zv, dt = best
        return _optimum(problem, zv, branch, problem.phis, dt, starts, problem.n_phi, n_check=n_check)
    cands = [_exchange(problem, zv, branch, problem.phis, starts, n_check=n_check, max_iter=max_refine,
                       solve=solvers[branch])
             for _, branch, zv, _ in sorted(per_branch.values(), key=lambda b: b[0])]
    return min(cands, key=lambda o: o.worst_objective)


def refine_placement(problem: PlacementProblem, optimum: PlacementOptimum, *, n_check: int = 720,
                     max_iter: int = 10, rtol: float = 1e-6) -> PlacementOptimum:
    """Exchange (cutting-plane) refinement of a sampled min–max optimum towards the
    continuous worst case over φ: evaluate the optimum on ``n_check`` values of φ, add
    the worst one (or one where the impact is invalid) to the samples and re-solve from
    the current optimum on its branch, until the dense worst case is within ``rtol`` of
    the epigraph value or ``max_iter`` re-solves were made (``refine_converged`` says
    which). The returned worst case is verified (:func:`~.phi_worst.verified_worst`)."""
    zv = np.array([optimum.x_m, optimum.y_m, optimum.theta4_rad, optimum.worst_objective])
    phis = problem.phis
    starts = optimum.starts if optimum.starts is not None else pd.DataFrame(
        [{"solve_time_s": optimum.solve_time_s}])
    return _exchange(problem, zv, optimum.branch, phis, starts, n_check=n_check, max_iter=max_iter, rtol=rtol)


def _exchange(problem, zv, branch, phis, starts, *, n_check, max_iter, rtol=1e-6, solve=None):
    n_check = _v.positive_int("n_check", n_check)
    max_iter = _v.positive_int("max_iter", max_iter)
    if solve is None:
        solve = _placement_solver(problem, branch, len(phis) + max_iter)
    dense = np.arange(n_check) * 2 * math.pi / n_check
    phis, rows, converged = np.asarray(phis, float).copy(), [starts], False
    for _ in range(max_iter):
        _, t2, t4 = _joints(problem, zv, branch)
        o = evaluate_phis(problem, t2, zv[2], dense)
        bad = o["status"] != 0
        fd = np.where(bad, np.inf, o["objective"])
        k = int(np.argmax(fd))
        ws, _, _ = worst_over_phi(problem, np.array([t2]), np.array([zv[2]]), phis)
        if not bad.any() and fd[k] <= ws[0] * (1 + rtol):
            converged = True
            break
        phis = np.append(phis, dense[k])
        s0 = float(np.nanmax(o["objective"][~bad])) if (~bad).any() else float(zv[3])
        zn, ok, status, iters, dt = solve([zv[0], zv[1], zv[2], s0], phis)
        rows.append(pd.DataFrame([{"branch": branch, "x0_m": zv[0], "y0_m": zv[1], "theta4_0_deg": zv[2] / DEG,
                                   "x_m": zn[0], "y_m": zn[1], "theta4_deg": zn[2] / DEG, "s": zn[3],
                                   "success": ok, "status": f"refine {phis.size} phi: {status}",
                                   "iterations": iters, "solve_time_s": dt}]))
        if not ok:
            break
        zv = zn
    starts = pd.concat(rows, ignore_index=True)
    return _optimum(problem, zv, branch, phis, float(starts.solve_time_s.iloc[-1]), starts, phis.size,
                    n_check=n_check, converged=converged)


def with_conditions(problem: PlacementProblem, **kw) -> PlacementProblem:
    """A copy of ``problem`` with some :class:`ImpactConditions` fields replaced."""
    return replace(problem, cond=replace(problem.cond, **kw))
