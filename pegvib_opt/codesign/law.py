"""The co-design under the other impact law (issue 26, point 4): where its conclusions
change.

The front is optimised under one law (``impact.impact_law``, the paper's by default);
Stronge's energetic law (:mod:`pegvib_opt.impact.stronge`) is not affine in the hole's
velocity, so every (φ, velocity) pair is one stick–slip integration and a Stronge-law
evaluation costs ~100× a paper-law one — a Stronge-law NSGA-II does not fit the study's
time budget. What is measured instead (:func:`law_comparison`):

* a *re-evaluation*: up to ``n_points`` front points spread along the front (every m-th
  in order of the time objective), the knee and bench designs and the paper's design,
  each evaluated under both laws with the same design (α, w, ω, k, θ and the placement of
  the row; the engagement time does not depend on the law, Pn and γ and the feasibility
  do);
* which of them are non-dominated among the re-evaluated set under each law (``on_front_*``)
  and which change feasibility (the escape test γ ≤ 90° and the energy test differ
  between the laws);
* a *polish of the knee under the other law*: the knee of the re-evaluated set under the
  other law, refined by Nelder–Mead on the achievement function
  (:func:`~.polish.polish_point`, ``polish_nm_evals`` evaluations) — how far the knee
  moves (in the design variables and the objectives).

The rows (``law_comparison.csv``) carry the design, both laws' objectives and
feasibility, the relative changes and the role of the row.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from ..units import DEG
from .pareto import pareto_mask
from .problem import CoDesignProblem, Design, evaluate_design

__all__ = ["other_law", "law_comparison", "law_summary"]

_OBJ = ("worst_Pn_Ns", "worst_gamma_deg")


def other_law(problem: CoDesignProblem) -> CoDesignProblem:
    """The problem under the other impact law (paper's ↔ Stronge's; μ' as given)."""
    law = "stronge" if problem.cond.impact_law == "paper" else "paper"
    return problem.replace(cond=replace(problem.cond, impact_law=law))


def _design(row) -> Design:
    return Design(float(row["alpha_deg"]) * DEG, float(row["chamfer_width_mm"]) * 1e-3,
                  float(row["omega_rad_s"]), float(row["k"]), float(row["theta_deg"]) * DEG,
                  float(row["hole_x_m"]), float(row["hole_y_m"]), int(row["elbow"]),
                  float(row["theta4_deg"]) * DEG)


def _evaluate_rows(problem: CoDesignProblem, rows: list[dict]) -> list[dict]:
    """Each row's design under ``problem``'s law (pure, for joblib and the cache)."""
    out = []
    for r in rows:
        res = evaluate_design(problem, _design(r))
        o = res.to_row()
        out.append({"feasible": bool(res.feasible), "violations": o["violations"],
                    **{c: o[c] for c in _OBJ},
                    "time": res.objectives[0]})
    return out


def _picks(front: pd.DataFrame, cols, n_points: int, extra: list[tuple[str, dict]]):
    picks = []
    if len(front):
        fr = front.sort_values(cols[0]).reset_index(drop=True)
        idx = np.unique(np.linspace(0, len(fr) - 1, min(n_points, len(fr))).round().astype(int))
        picks += [(f"front {i}", fr.iloc[i].to_dict()) for i in idx]
    picks += extra
    return picks


def law_comparison(problem: CoDesignProblem, front: pd.DataFrame, extra: list[tuple[str, dict]],
                   *, n_points: int = 12, polish_nm_evals: int = 12, n_jobs: int = 1,
                   memory=None, placements=None, settings=None) -> pd.DataFrame:
    """The re-evaluation and the knee's polish under the other law (module docstring).
    ``extra``: (label, row) designs re-evaluated besides the front points (the paper's,
    the knees). One row per design: ``role``, the design, ``<objective>_<law>``,
    ``feasible_<law>``, ``on_front_<law>`` (non-dominated among the feasible re-evaluated
    designs, time objective included), ``<objective>_change_rel``."""
    from joblib import Parallel, delayed

    cols = list(problem.objective_columns)
    other = other_law(problem)
    la, lb = problem.cond.impact_law, other.cond.impact_law
    picks = _picks(front, cols, n_points, extra)
    if not picks:
        return pd.DataFrame()
    rows = [r for _, r in picks]
    fn = memory.cache(_evaluate_rows) if memory is not None else _evaluate_rows
    m = max(1, min(n_jobs, len(rows)))
    size = -(-len(rows) // m)
    parts = Parallel(n_jobs=m)(delayed(fn)(other, rows[i:i + size])
                               for i in range(0, len(rows), size))
    ev = [e for p in parts for e in p]
    out = []
    for (label, r), e in zip(picks, ev, strict=True):
        d = {"role": label, **{c: r[c] for c in ("alpha_deg", "chamfer_width_mm", "omega_rad_s",
                                                 "k", "theta_deg", "hole_x_m", "hole_y_m",
                                                 "elbow", "theta4_deg")},
             cols[0]: r[cols[0]], f"feasible_{la}": bool(r["feasible"]),
             f"feasible_{lb}": e["feasible"], f"violations_{lb}": e["violations"]}
        for c in _OBJ:
            d[f"{c}_{la}"] = float(r[c])
            d[f"{c}_{lb}"] = e[c]
            d[f"{c}_change_rel"] = e[c] / float(r[c]) - 1.0 if float(r[c]) else math.nan
        out.append(d)
    df = pd.DataFrame(out)
    for law in (la, lb):
        F = np.column_stack([df[cols[0]].to_numpy(float)] +
                            [df[f"{c}_{law}"].to_numpy(float) for c in _OBJ])
        ok = df[f"feasible_{law}"].to_numpy(bool) & np.all(np.isfinite(F), axis=1)
        on = np.zeros(len(df), bool)
        if ok.any():
            on[np.flatnonzero(ok)[pareto_mask(F[ok])]] = True
        df[f"on_front_{law}"] = on
    if polish_nm_evals and placements is not None and settings is not None:
        df = pd.concat([df, _knee_polish(other, df, cols, lb, placements, settings,
                                         polish_nm_evals)], ignore_index=True)
    return df


def _knee_of(df, cols, law):
    ok = df[f"on_front_{law}"].to_numpy(bool)
    if not ok.any():
        return None
    F = np.column_stack([df[cols[0]].to_numpy(float)] +
                        [df[f"{c}_{law}"].to_numpy(float) for c in _OBJ])[ok]
    lo, hi = F.min(axis=0), F.max(axis=0)
    Z = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    return int(np.flatnonzero(ok)[int(np.argmin(np.sqrt((Z ** 2).sum(axis=1))))])


def _knee_polish(other, df, cols, law, placements, settings, nm_evals):
    """The knee of the re-evaluated set under ``law``, polished under it."""
    from .polish import polish_point

    i = _knee_of(df, cols, law)
    if i is None:
        return pd.DataFrame()
    k = df.iloc[i]
    target = (float(k[cols[0]]),) + tuple(float(k[f"{c}_{law}"]) for c in _OBJ)
    s = replace(settings, polish_nm_evals=int(nm_evals), polish_k_scan=0)
    lim_u = _u_of(other, k)
    rows = polish_point(other, placements, s, (float(k.alpha_deg), float(k.chamfer_width_mm),
                                                float(k.k), float(k.theta_deg), lim_u), target)
    feas = [r for r in rows if r.get("feasible")]
    if not feas:
        return pd.DataFrame()
    F = np.array([[r[cols[0]], r[_OBJ[0]], r[_OBJ[1]]] for r in feas], float)
    rel = (F - np.asarray(target)) / np.abs(np.asarray(target))
    j = int(np.argmin(rel.max(axis=1) + 0.05 * rel.sum(axis=1)))
    b = feas[j]
    out = {"role": f"knee polished under {law}",
           **{c: b[c] for c in ("alpha_deg", "chamfer_width_mm", "omega_rad_s", "k", "theta_deg",
                                "hole_x_m", "hole_y_m", "elbow", "theta4_deg")},
           cols[0]: b[cols[0]], f"feasible_{law}": True,
           **{f"{c}_{law}": b[c] for c in _OBJ}, f"on_front_{law}": True,
           "polished_from": k.role, "polish_evaluations": len(rows),
           "knee_shift_alpha_deg": b["alpha_deg"] - k.alpha_deg,
           "knee_shift_chamfer_width_mm": b["chamfer_width_mm"] - k.chamfer_width_mm,
           "knee_shift_k": b["k"] - k.k, "knee_shift_omega_rad_s": b["omega_rad_s"] - k.omega_rad_s,
           "knee_shift_time_rel": b[cols[0]] / k[cols[0]] - 1.0,
           **{f"knee_shift_{c}_rel": b[c] / float(k[f"{c}_{law}"]) - 1.0 for c in _OBJ}}
    return pd.DataFrame([out])


def _u_of(problem, row) -> float:
    from .problem import omega_limits

    lim = omega_limits(problem, float(row.alpha_deg) * DEG, float(row.chamfer_width_mm) * 1e-3,
                       float(row.k))
    up = problem.omega_fraction * lim.upper_rad_s
    if up <= lim.lower_rad_s:
        return 0.0
    return float(min(1.0, max(0.0, math.log(float(row.omega_rad_s) / lim.lower_rad_s)
                              / math.log(up / lim.lower_rad_s))))


def law_summary(df: pd.DataFrame, law_a: str, law_b: str) -> dict:
    """Counts for the claims: designs re-evaluated, feasibility flips, front changes, the
    largest changes of Pn and γ, the knee's shift."""
    base = df[~df.role.astype(str).str.startswith("knee polished")]
    out = {"n": len(base)}
    if not len(base):
        return out
    fa, fb = base[f"feasible_{law_a}"].astype(bool), base[f"feasible_{law_b}"].astype(bool)
    out.update(n_feasible_a=int(fa.sum()), n_feasible_b=int(fb.sum()),
               n_lose_feasibility=int((fa & ~fb).sum()), n_gain_feasibility=int((~fa & fb).sum()),
               n_leave_front=int((base[f"on_front_{law_a}"] & ~base[f"on_front_{law_b}"]).sum()),
               n_join_front=int((~base[f"on_front_{law_a}"] & base[f"on_front_{law_b}"]).sum()))
    for c in _OBJ:
        v = base[f"{c}_change_rel"].to_numpy(float)
        v = v[np.isfinite(v)]
        out[f"{c}_change_min"] = float(v.min()) if v.size else math.nan
        out[f"{c}_change_max"] = float(v.max()) if v.size else math.nan
    pol = df[df.role.astype(str).str.startswith("knee polished")]
    if len(pol):
        out["knee_shift"] = pol.iloc[0].to_dict()
    return out
