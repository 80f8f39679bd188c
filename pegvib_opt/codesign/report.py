"""Words and claims for the co-design study: designs spelled out, the claims table
(through :class:`~pegvib_opt.claims.ClaimsTable`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..claims import ClaimsTable
from ..units import DEG
from .problem import FRICTION_LAW, CoDesignProblem, DesignResult

__all__ = ["describe_design", "claims_table", "paper_position"]


def describe_design(row, columns) -> str:
    """One sentence naming every variable and objective of a design row."""
    t, pn, g = columns
    return (f"α = {row.alpha_deg:.1f}°, w = {row.chamfer_width_mm:.2f} mm "
            f"(h = {row.chamfer_height_mm:.2f} mm), ω = {row.omega_rad_s:.3f} rad/s "
            f"({row.omega_binding} binding), k = {row.k:.3f}, θ = {row.theta_deg:.1f}°, "
            f"hole at ({row.hole_x_m:.3f}, {row.hole_y_m:.3f}) m, elbow {int(row.elbow):+d} "
            f"(θ2 = {row.theta2_deg:.1f}°), θ4 = {row.theta4_deg:.1f}°: "
            f"{t.split('_')[0]} engagement time {row[t]:.3f} s, worst Pn {row[pn]:.4f} N s, "
            f"worst γ {row[g]:.2f}°")


def paper_position(front: pd.DataFrame, columns, paper_obj) -> dict:
    """Where the paper's objective vector sits against the front: the front points that
    dominate it, the ε-indicator (min over the front of max_i (f_i − p_i)/p_i; negative:
    a front point is better in every objective by at least its magnitude) and the front
    point attaining it."""
    p = np.asarray(paper_obj, float)
    if front.empty or not np.all(np.isfinite(p)):
        return {"n_dominating": 0, "eps_rel": math.nan, "best_index": None}
    F = front[list(columns)].to_numpy(float)
    dom = np.all(F <= p, axis=1) & np.any(F < p, axis=1)
    rel = ((F - p) / np.abs(p)).max(axis=1)
    i = int(np.argmin(rel))
    return {"n_dominating": int(dom.sum()), "eps_rel": float(rel[i]), "best_index": i,
            "dominated": bool(dom.any())}


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _alpha_rows(ct: ClaimsTable, problem: CoDesignProblem, trials: pd.DataFrame) -> None:
    """Chapter-2 trends along α at the IPOPT placement (Pn and γ depend on α alone)."""
    if "worst_Pn_Ns" not in trials or trials.worst_Pn_Ns.isna().all():
        return
    per = trials.dropna(subset=["worst_Pn_Ns"]).groupby("alpha_deg")[
        ["worst_Pn_Ns", "worst_gamma_deg"]].first().sort_index()
    a, pn, g = per.index.to_numpy(float), per.worst_Pn_Ns.to_numpy(), per.worst_gamma_deg.to_numpy()
    falls = np.diff(pn) < 0
    i = int(np.argmax(pn))
    ct.qualitative("Smaller chamfer angle gives larger Pn (chapter 2), in the worst case over φ "
                   "at the best placement", paper="smaller α, larger Pn (nominal point)",
                   ours=f"worst-case Pn falls with α in {falls.mean():.0%} of the {falls.size} "
                        f"α steps; it peaks at α = {a[i]:g}° ({pn[i]:.4f} N s) and is "
                        f"{pn[0]:.4f} N s at {a[0]:g}°, {pn[-1]:.4f} N s at {a[-1]:g}°",
                   verdict="holds" if falls.all() else "partly" if falls.any() else "contradicted",
                   reason="the worst case over φ is not the nominal φ = 45°; holds above the peak")
    esc = problem.gamma_escape_rad / DEG
    ok = g <= esc
    ct.qualitative(f"The peg stays on the chamfer (worst γ ≤ {esc:g}°) for every α in the part "
                   "limits", ours=("every α" if ok.all() else
                                   f"only α ≥ {a[ok].min():g}°" if ok.any() else "no α") +
                   f"; worst γ from {g.max():.1f}° (α = {a[int(np.argmax(g))]:g}°) to "
                   f"{g.min():.1f}° (α = {a[int(np.argmin(g))]:g}°)",
                   verdict="holds" if ok.all() else "partly" if ok.any() else "contradicted",
                   reason="escape criterion: Eq 3.8's v_t ≥ 0 applied to the post-impact "
                          "velocity, i.e. γ ≤ 90° (derived in codesign/problem.py)")


def claims_table(problem: CoDesignProblem, run, paper: DesignResult, knees: pd.DataFrame,
                 check: pd.DataFrame, *, n_grid: int) -> pd.DataFrame:
    """Where the paper's design sits, what each objective gains or loses against it,
    and whether the grid check holds. Long because it is a flat list of claims, each
    one ClaimsTable call with its own wording and reason; splitting it would only
    scatter that list."""
    ct = ClaimsTable()
    cols = list(problem.objective_columns)
    pobj = paper.objectives
    lim = paper.limits
    allow = problem.cond.allow_energy_gain
    ngain = (int(run.trials["n_phi_energy_gain"].gt(0).sum())
             if "n_phi_energy_gain" in run.trials else None)
    ct.qualitative("Friction law of the impact model (chapter 2)", paper="Eqs 2.12-2.13",
                   ours=FRICTION_LAW[allow] + f" (impact.allow_energy_gain = {str(allow).lower()}); "
                        f"the paper's design gains energy at {paper.impact.n_energy_gain} of "
                        f"{problem.n_phi} φ samples" +
                        ("" if ngain is None else f", {ngain} of {len(run.trials)} trials at "
                                                  "one or more"),
                   verdict="n/a",
                   reason="the fixed-direction friction of Eqs 2.12-2.13 can add kinetic "
                          "energy; a strict law makes such a design infeasible")
    ct.number("Eq 3.7 delay limit at the paper's design (t_d 0.19 s, k 1.1)", paper_value=4.0,
              our_value=lim.delay_rad_s, unit="rad/s", decimals=0,
              reason="same entry point as the chapter-3 study (frequency_limits)")
    ct.number("Eq 3.9 chamfer-escape limit at the paper's design (v_i 50 mm/s, α 45°)",
              paper_value=8.4, our_value=lim.chamfer_rad_s, unit="rad/s", decimals=1,
              reason="sign of Eq 3.8 corrected (PAPER-GUIDE.md)")
    over = dict(paper.constraints)["omega_over_limit_rel"]
    ct.qualitative("The paper's ω = 4 rad/s is within Eqs 3.7, 3.9, 3.10",
                   paper="ω = 4 rad/s ('Eq 3.7 gives about 4 rad/s')",
                   ours=f"upper limit {lim.upper_rad_s:.4f} rad/s ({lim.binding}); ω exceeds it "
                        f"by {_pct(over)}" if over > 0 else f"ω is {_pct(-over)} below it",
                   verdict="partly" if over > 0 else "holds",
                   reason="the paper rounds Eq 3.7 to 4 rad/s; strictly the design is just "
                          "infeasible, so the comparisons below use its objectives as they are",
                   paper_value=4.0, our_value=lim.upper_rad_s, unit="rad/s")
    if run.empty:
        ct.qualitative("A feasible co-design exists within the part limits",
                       verdict="contradicted", paper="",
                       ours=f"no feasible design in {len(run.trials)} trials: the feasible set "
                            "is empty (no front reported)",
                       reason="every trial violates a constraint; see trials.csv, column "
                              "violations")
        return ct.frame()
    pos = paper_position(run.front, cols, pobj)
    bi = pos["best_index"]
    best = run.front.iloc[bi]
    ct.qualitative("The paper's design is Pareto-optimal for (engagement time, worst Pn, "
                   "worst γ)", paper="α = 45°, w = h = 2.2 mm, ω = 4 rad/s, k = 1.1, θ = 0 "
                   "(chosen, optimality not claimed)",
                   ours=(f"dominated by {pos['n_dominating']} of {len(run.front)} front points; "
                         f"the closest is better in every objective by at least "
                         f"{-100 * pos['eps_rel']:.1f} %" if pos["dominated"] else
                         f"not dominated by any of {len(run.front)} front points "
                         f"(ε-indicator {100 * pos['eps_rel']:+.1f} %)"),
                   verdict="contradicted" if pos["dominated"] else "holds",
                   reason=f"front point {bi}: " + describe_design(best, cols),
                   our_value=pos["eps_rel"], unit="1 (ε-indicator)")
    for j, c in enumerate(cols):
        k = int(run.front[c].to_numpy(float).argmin())
        r = run.front.iloc[k]
        others = ", ".join(f"{o}: {_pct(r[o] / pobj[n] - 1)}" for n, o in enumerate(cols) if n != j)
        ct.qualitative(f"Best {c} on the front against the paper's design",
                       paper=f"{pobj[j]:.4g}", ours=f"{r[c]:.4g} ({_pct(r[c] / pobj[j] - 1)}); "
                       f"the others change {others}", verdict="n/a",
                       reason=describe_design(r, cols), paper_value=pobj[j], our_value=r[c],
                       unit=c.rsplit("_", 1)[-1])
    kn = knees[knees.role == "knee"].iloc[0]
    ct.qualitative("Knee design against the paper's design",
                   paper=", ".join(f"{c} {pobj[n]:.4g}" for n, c in enumerate(cols)),
                   ours=", ".join(f"{c} {kn[c]:.4g} ({_pct(kn[c] / pobj[n] - 1)})"
                                  for n, c in enumerate(cols)),
                   verdict="n/a", reason=describe_design(kn, cols))
    _alpha_rows(ct, problem, run.trials)
    bad = int(check["dominated_beyond_rtol"].sum()) if len(check) else 0
    rtol = float(check["rtol"].iloc[0]) if len(check) else math.nan
    ct.qualitative(f"No front point is dominated by a grid point beyond {100 * rtol:g} %",
                   ours=f"{bad} of {len(check)} front points dominated; min ε-indicator "
                        f"{check['eps_rel'].min():+.3f} over {n_grid} search points × the "
                        "placement grid",
                   verdict="holds" if bad == 0 else "contradicted",
                   reason="exhaustive over the product grid (grid_check.csv)",
                   our_value=bad, unit="points")
    return ct.frame()
