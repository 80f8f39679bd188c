"""Polish of the front: each front point pushed towards the true front (issue 23).

With the hole moving, Pn and γ depend on the whole search (the table's velocities at
first contact), not on α alone, so the front is a surface and every one of its points
needs its own refinement. :func:`polish_point` evaluates a front point f at
``polish_k_scan`` values of k over its range (the other variables kept: a k multi-start,
since the engagement time is rugged in k and a simplex started in one valley never
reaches the next), starts at the best of them and f, and minimises, by Nelder–Mead over
(α, w, k, θ, u) scaled to the unit box, the augmented achievement function

    s(x) = max_i (F_i(x) − f_i) / f_i + ρ Σ_i (F_i(x) − f_i) / f_i ,  ρ = 0.05,

(infeasible points: 1 + the largest constraint value) — negative exactly where a
design dominates f, so a converged s ≥ 0 says no nearby design dominates it, and the
ρ term keeps improving an objective that can move while the others are tied.
:func:`polish_all` repeats it for
``polish_restarts`` rounds on the current front (at most ``polish_trials`` points per
round, spread along the front, those not polished in an earlier round first), in
parallel and cached per point. Every evaluated
point is a row; the front is taken again from all rows, so the polish can only move
the front towards the true one.
"""

from __future__ import annotations

import math

import numpy as np

from ..units import DEG, MM
from .problem import CoDesignProblem

__all__ = ["polish_point", "polish_all", "polish_widths"]

_RHO = 0.05


def polish_widths(problem: CoDesignProblem, settings, alpha_deg: float
                  ) -> tuple[float, float]:
    """The width interval (mm) whose height h = w tan α fits the part limit at α."""
    wl, wh = (w / MM for w in problem.chamfer_width_range_m)
    wh = min(wh, problem.chamfer_height_max_m / MM / math.tan(alpha_deg * DEG))
    return wl, wh


def k_scan_fractions(k_lo: float, k_hi: float, n: int, q_max: int = 6) -> np.ndarray:
    """The k of the polish's multi-start as fractions of [k_lo, k_hi]: ``n`` evenly
    spaced values and every ratio p/q with q ≤ ``q_max`` inside the range — the Lissajous
    path of a ratio with a small denominator closes after q x-periods, so the first-hit
    field changes abruptly there and the valleys of the time over k sit at and between
    them (a uniform scan alone steps over 4/5 with 16 values on [0.5, 1.5])."""
    from fractions import Fraction

    span = k_hi - k_lo
    if n <= 0:
        return np.zeros(0)
    if span <= 0:
        return np.zeros(1)
    rat = {Fraction(p, q) for q in range(1, q_max + 1)
           for p in range(int(np.floor(k_lo * q)), int(np.ceil(k_hi * q)) + 1)}
    ks = sorted(float(r) for r in rat if k_lo <= float(r) <= k_hi)
    return np.unique(np.round(np.concatenate([np.linspace(0.0, 1.0, n),
                                              (np.array(ks) - k_lo) / span]), 12))


def _nearest_placement(placements, alpha_deg):
    alphas = sorted(a for a, p in placements.items() if p is not None)
    if not alphas:
        return None
    return placements[min(alphas, key=lambda a: abs(a - alpha_deg))]


def polish_point(problem: CoDesignProblem, placements, settings,
                 start: tuple[float, float, float, float, float],
                 target: tuple[float, float, float]) -> list[dict]:
    """Every evaluated row of the refinement of one front point: ``start`` = (α deg,
    w mm, k, θ deg, u), ``target`` its objectives f. α is continuous here; the hole's
    placement is the rest placement of the nearest α of the table (a placement is a
    decision variable like any other, so this stays inside the design space); w is
    searched as a fraction of the widths whose height fits at that α. Pure (for joblib
    and the cache)."""
    from scipy.optimize import minimize

    from .space import evaluate_point, point_row

    al, ah = (a / DEG for a in problem.alpha_range_rad)
    kl, kh = problem.k_range
    tl, th = (t / DEG for t in problem.theta_range_rad)
    lo = np.array([al, 0.0, kl, tl, 0.0])
    span = np.array([ah - al, 1.0, kh - kl, th - tl, 1.0])
    span[span <= 0] = 1.0
    f = np.asarray(target, float)
    rows: list[dict] = []

    def decode(z):
        x = lo + np.clip(z, 0.0, 1.0) * span
        wl, wh = polish_widths(problem, settings, x[0])
        return x, wl + x[1] * max(wh - wl, 0.0)

    def fun(z):
        x, w = decode(z)
        pl = _nearest_placement(placements, x[0])
        r = evaluate_point(problem, pl, alpha_deg=float(x[0]), chamfer_width_mm=float(w),
                           k=float(x[2]), theta_deg=float(x[3]), u=float(x[4]))
        rows.append(point_row(problem, r, "polish Nelder-Mead"))
        if r is None:
            return 10.0
        if not r.feasible:
            return 1.0 + max(0.0, max(g for _, g in r.constraints))
        rel = (np.asarray(r.objectives, float) - f) / np.abs(f)
        if not np.all(np.isfinite(rel)):
            return 10.0
        return float(rel.max() + _RHO * rel.sum())

    a0, w0, k0, t0, u0 = (float(v) for v in start)
    wl, wh = polish_widths(problem, settings, a0)
    s0 = (w0 - wl) / (wh - wl) if wh > wl else 0.0
    z0 = np.clip((np.array([a0, s0, k0, t0, u0]) - lo) / span, 0.0, 1.0)
    # k multi-start: the engagement time is rugged in k (the narrow valleys of Figs
    # 3.8-3.11), so a simplex started in one valley never reaches the next; the point is
    # first evaluated at the k of :func:`k_scan_fractions` (the other variables kept) and
    # the simplex starts from the best of them and the point itself
    n_scan = int(getattr(settings, "polish_k_scan", 0))
    if n_scan > 0:
        best_z, best_s = z0, 0.0
        for zk in k_scan_fractions(kl, kh, n_scan):
            z = z0.copy()
            z[2] = zk
            v = fun(z)
            if v < best_s:
                best_z, best_s = z, v
        z0 = best_z
    step = 0.06
    simplex = [z0] + [z0 + d if z0[i] + step <= 1 else z0 - d
                      for i, d in enumerate(step * np.eye(5))]
    minimize(fun, z0, method="Nelder-Mead",
             options={"maxfev": settings.polish_nm_evals, "xatol": 1e-4, "fatol": 1e-7,
                      "initial_simplex": np.array(simplex)})
    return rows


def _front_points(problem, rows, n_max, exclude=frozenset()):
    """Up to ``n_max`` front points of ``rows`` spread along the front (every m-th in
    order of the time objective), those whose start is in ``exclude`` (polished in an
    earlier round) left out first."""
    import pandas as pd

    from .pareto import front_of

    df = pd.DataFrame(rows)
    if df.empty or "feasible" not in df:
        return df.iloc[:0]
    df["feasible"] = df["feasible"].fillna(False).astype(bool)
    fr = front_of(df, problem.objective_columns)
    if exclude and len(fr) > n_max:
        keep = np.array([_start_key(r) not in exclude for _, r in fr.iterrows()], bool)
        fr = fr[keep] if keep.sum() >= n_max else fr
    if len(fr) > n_max:
        fr = fr.iloc[np.unique(np.linspace(0, len(fr) - 1, n_max).round().astype(int))]
    return fr


def polish_all(problem: CoDesignProblem, placements, settings, rows, *, n_jobs: int = 1,
               memory=None) -> list[dict]:
    """``polish_restarts`` rounds of :func:`polish_point` on up to ``polish_trials`` front
    points of ``rows`` (and of the rows the earlier rounds added); returns the new rows."""
    from joblib import Parallel, delayed

    cols = problem.objective_columns
    fn = memory.cache(polish_point) if memory is not None else polish_point
    done: set = set()
    new: list[dict] = []
    for _ in range(settings.polish_restarts):
        fr = _front_points(problem, list(rows) + new, settings.polish_trials, done)
        jobs = []
        for _, r in fr.iterrows():
            start = _start(r)
            key = _start_key(r)
            if key in done:
                continue
            done.add(key)
            jobs.append((start, tuple(float(r[c]) for c in cols)))
        if not jobs:
            break
        out = Parallel(n_jobs=n_jobs)(delayed(fn)(problem, placements, settings, st, f)
                                      for st, f in jobs)
        new += [row for part in out for row in part]
    fr = _front_points(problem, list(rows) + new, 10**9)
    jobs = [j for j in (_snapped(problem, settings, r) for _, r in fr.iterrows()) if j]
    sfn = memory.cache(_evaluate_snapped) if memory is not None else _evaluate_snapped
    chunks = [jobs[i:i + 32] for i in range(0, len(jobs), 32)]
    out = Parallel(n_jobs=n_jobs)(delayed(sfn)(problem, placements, c) for c in chunks)
    return new + [row for part in out for row in part]


def _start(r) -> tuple:
    return tuple(float(r[c]) for c in ("alpha_deg", "chamfer_width_mm", "k", "theta_deg")) + (
        float(r.get("omega_fraction_log", 1.0)),)


def _start_key(r) -> tuple:
    return tuple(np.round(_start(r), 9))


_SNAP = 0.1


def _snapped(problem, settings, r) -> dict | None:
    """The front point ``r`` with every bound it is near (width fraction, ω fraction
    within 10 % of 0 or 1, θ within 10 % of its lower end) made active — the polish's
    simplex rarely lands exactly on a bound, where the front often lies (the widest
    chamfer, the slowest or fastest ω). None when nothing is near a bound."""
    a = float(r["alpha_deg"])
    wl, wh = polish_widths(problem, settings, a)
    sw = (float(r["chamfer_width_mm"]) - wl) / (wh - wl) if wh > wl else 1.0
    u = float(r.get("omega_fraction_log", 1.0))
    tl, th = (t / DEG for t in problem.theta_range_rad)
    t = float(r["theta_deg"])
    sw2 = 1.0 if sw > 1 - _SNAP else 0.0 if sw < _SNAP else sw
    u2 = 1.0 if u > 1 - _SNAP else 0.0 if u < _SNAP else u
    t2 = tl if t - tl < _SNAP * (th - tl) else t
    if (sw2, u2, t2) == (sw, u, t):
        return None
    return {"alpha_deg": a, "chamfer_width_mm": wl + sw2 * max(wh - wl, 0.0), "k": float(r["k"]),
            "theta_deg": t2, "u": u2}


def _evaluate_snapped(problem, placements, jobs) -> list[dict]:
    from .space import evaluate_point, point_row

    rows = []
    for j in jobs:
        pl = _nearest_placement(placements, j["alpha_deg"])
        r = evaluate_point(problem, pl, alpha_deg=j["alpha_deg"],
                           chamfer_width_mm=j["chamfer_width_mm"], k=j["k"],
                           theta_deg=j["theta_deg"], u=j["u"])
        rows.append(point_row(problem, r, "polish bound snap"))
    return rows
