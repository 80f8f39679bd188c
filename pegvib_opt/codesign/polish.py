"""Per-α polish of the engagement time (see :mod:`.solve` for why it is sound).

At one α the placement — hence Pn and γ — is fixed, so the front can hold one design of
that α only: the fastest feasible (w, k, θ). :func:`polish_alpha` minimises that time by
``polish_restarts`` seeded TPE studies (in memory; the first one also starts from
NSGA-II's best at that α and from the widest chamfer with the paper's k = 1.1 and its
Fig 3.9–3.10 best k = 1.19, θ = 0), then a Nelder–Mead refinement of (k, θ) at the best
width (SciPy, at most ``polish_nm_evals`` evaluations). It is a pure function of its
arguments, so the workflow caches each α on disk (resume) and runs them in parallel.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..units import DEG, MM
from .problem import FEASIBILITY_TOL, CoDesignProblem, evaluate_design
from .search_space import _lattice, design_from_search

__all__ = ["polish_alpha", "polish_all", "polish_widths"]

_PRIOR_K = (1.1, 1.19)


def polish_widths(problem: CoDesignProblem, settings, alpha_deg: float) -> np.ndarray:
    """The lattice widths (mm) whose height h = w tan α fits the part limit."""
    wl, wh = (round(w / MM, 9) for w in problem.chamfer_width_range_m)
    ws = _lattice("width_step_mm", wl, wh, settings.width_step_mm)
    h = ws * MM * np.tan(alpha_deg * DEG)
    return ws[(h - problem.chamfer_height_max_m) / MM <= FEASIBILITY_TOL]


def _evaluator(problem, placement, alpha_deg, rows, stage):
    def f(w, k, th):
        d = design_from_search(problem, placement, alpha_deg=alpha_deg, chamfer_width_mm=w,
                               k=k, theta_deg=th)
        try:
            r = evaluate_design(problem, d)
        except ParameterError:
            return 2 * problem.t_max_s
        rows.append({"stage": stage[0], "trial": len(rows), **r.to_row()})
        t = r.objectives[0]
        return t if r.feasible and math.isfinite(t) else 2 * problem.t_max_s

    return f


def polish_alpha(problem: CoDesignProblem, placement, settings, alpha_deg: float,
                 start: tuple[float, float, float] | None) -> list[dict]:
    """Every evaluated row of the polish at one α (``start``: (w mm, k, θ deg) or None)."""
    import optuna
    from scipy.optimize import minimize

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    ws = polish_widths(problem, settings, alpha_deg)
    if placement is None or ws.size == 0:
        return []
    rows: list[dict] = []
    stage = ["polish TPE"]
    f = _evaluator(problem, placement, alpha_deg, rows, stage)
    k_lo, k_hi = problem.k_range
    t_lo, t_hi = (t / DEG for t in problem.theta_range_rad)
    for r in range(settings.polish_restarts):
        stage[0] = f"polish TPE {r}"
        seed = int(settings.seed) * 7919 + 101 * r + int(round(alpha_deg * 10))
        study = optuna.create_study(sampler=optuna.samplers.TPESampler(
            seed=seed, multivariate=True, n_startup_trials=10))
        if r == 0:
            if start is not None:
                w0 = float(min(ws, key=lambda w: abs(w - start[0])))
                study.enqueue_trial({"chamfer_width_mm": w0, "k": start[1], "theta_deg": start[2]})
            for k0 in _PRIOR_K:
                if k_lo <= k0 <= k_hi:
                    study.enqueue_trial({"chamfer_width_mm": float(ws[-1]), "k": k0,
                                         "theta_deg": t_lo})
        study.optimize(lambda tr: f(tr.suggest_float("chamfer_width_mm", float(ws[0]),
                                                     float(ws[-1]), step=settings.width_step_mm),
                                    tr.suggest_float("k", k_lo, k_hi),
                                    tr.suggest_float("theta_deg", t_lo, t_hi)),
                       n_trials=settings.polish_trials, gc_after_trial=False)
    feas = [r for r in rows if r["feasible"]]
    if settings.polish_nm_evals and feas:
        b = min(feas, key=lambda r: r[problem.objective_columns[0]])
        w = b["chamfer_width_mm"]
        stage[0] = "polish Nelder-Mead"
        minimize(lambda x: f(w, float(np.clip(x[0], k_lo, k_hi)), float(np.clip(x[1], t_lo, t_hi))),
                 x0=[b["k"], b["theta_deg"]], method="Nelder-Mead",
                 options={"maxfev": settings.polish_nm_evals, "xatol": 1e-4, "fatol": 1e-6,
                          "initial_simplex": [[b["k"], b["theta_deg"]],
                                              [b["k"] + 0.02, b["theta_deg"]],
                                              [b["k"], b["theta_deg"] + 5.0]]})
    return rows


def polish_all(problem: CoDesignProblem, placements, settings, rows, *, n_jobs: int = 1,
               memory=None) -> list[dict]:
    """Polish every α of the placement table whose γ meets the escape limit (seen in any
    NSGA-II row at that α), from NSGA-II's best feasible design there when it has one."""
    from joblib import Parallel, delayed

    col = problem.objective_columns[0]
    jobs = []
    for a, pl in placements.items():
        here = [r for r in rows if np.isclose(r.get("alpha_deg", np.nan), a)]
        # γ depends on α and the placement only: skip an α whose γ violates the escape limit
        if pl is None or not any(r.get("g_gamma_over_escape_deg", 1.0) <= FEASIBILITY_TOL
                                 for r in here):
            continue
        at = [r for r in here if r.get("feasible")]
        b = min(at, key=lambda r: r[col]) if at else None
        jobs.append((a, pl, None if b is None else (float(b["chamfer_width_mm"]), float(b["k"]),
                                                   float(b["theta_deg"]))))
    fn = memory.cache(polish_alpha) if memory is not None else polish_alpha
    out = Parallel(n_jobs=n_jobs)(delayed(fn)(problem, pl, settings, a, st) for a, pl, st in jobs)
    return [r for part in out for r in part]
