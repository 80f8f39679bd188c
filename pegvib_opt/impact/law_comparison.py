"""Chapter 2 under both impact laws (issue 26): which conclusions change when the
paper's fixed-direction friction (Eqs 2.12-2.13) is replaced by Stronge's energetic
stick-slip law (:mod:`.stronge`).

* :func:`claims_comparison` — the Section 2.5 claims table under each law side by side,
  ``flips`` where the verdict differs;
* :func:`placement_radius_optimum` — the min–max hole placement with the contact on the
  joint-4 axis, where the worst case over φ depends only on the hole's distance ``r``
  from the base axis (rotational symmetry about it; θ4 only turns the contact frame):
  a scan of ``r`` over the feasible annulus on both elbow branches, the worst case over
  ``n_phi`` φ samples, a bounded 1-D refinement (Brent) around the best scan point, then
  the worst case verified over the continuous φ (:func:`~.phi_worst.verified_worst`).
  The same method for both laws (the placement study's ``placement_law_comparison``
  has the full (hole, θ4) placement under both, :func:`placement_law_row`);
* :func:`law_comparison_table` — one tidy table: claims, the nominal impact and the
  placement optimum under both laws, with the differences.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..units import DEG
from .configuration import ImpactConditions
from .phi_worst import verified_worst
from .placement import PlacementProblem, worst_over_phi

__all__ = ["RadiusOptimum", "placement_radius_optimum", "claims_comparison", "law_comparison_table",
           "placement_law_row", "placement_under_both_laws"]


@dataclass(frozen=True)
class RadiusOptimum:
    """Best hole distance from the base axis (m) for the min–max placement with the
    contact on the joint-4 axis: elbow ``branch``, θ2 (rad), the verified worst case of
    the objective over φ (its unit), worst Pn (N s) and γ (rad) there, the best scan
    value and the scan step (m)."""

    impact_law: str
    objective: str
    radius_m: float
    branch: int
    theta2_rad: float
    worst_objective: float
    worst_Pn_Ns: float
    worst_gamma_rad: float
    scan_best_objective: float
    scan_step_m: float


def _theta2(r, a1, a2):
    c = (r * r - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    return np.arccos(np.clip(c, -1.0, 1.0))


def placement_radius_optimum(cond: ImpactConditions, *, objective: str = "Pn", n_radius: int = 41,
                             n_phi: int = 36, theta2_min_deg: float = 15.0,
                             n_check: int = 360) -> RadiusOptimum:
    """The min–max placement radius under ``cond`` (its ``impact_law``); requires the
    contact on the joint-4 axis (``dx_m = dy_m = 0``), where only the radius matters."""
    from scipy.optimize import minimize_scalar

    if cond.dx_m != 0 or cond.dy_m != 0:
        raise ValueError("placement_radius_optimum needs the contact on the joint-4 axis (dx_m = dy_m = 0)")
    n_radius = _v.positive_int("n_radius", n_radius)
    prob = PlacementProblem(cond=cond, theta2_min_deg=theta2_min_deg, n_phi=n_phi, objective=objective)
    a1, a2 = cond.params.a1_m, cond.params.a2_m
    cmax = math.cos(theta2_min_deg * DEG)
    r_lo = math.sqrt(a1 * a1 + a2 * a2 - 2 * a1 * a2 * cmax)
    r_hi = math.sqrt(a1 * a1 + a2 * a2 + 2 * a1 * a2 * cmax)
    radii = np.linspace(r_lo, r_hi, n_radius)
    best = None
    for branch in (1, -1):
        t2 = branch * _theta2(radii, a1, a2)
        w, _, _ = worst_over_phi(prob, t2, np.zeros_like(t2))
        w = np.where(np.isfinite(w), w, np.inf)
        k = int(np.argmin(w))
        if best is None or w[k] < best[0]:
            best = (float(w[k]), branch, k)
    scan_best, branch, k = best
    step = (r_hi - r_lo) / (n_radius - 1)

    def f(r):
        t2 = branch * _theta2(np.array([r]), a1, a2)
        v = worst_over_phi(prob, t2, np.zeros(1))[0][0]
        return float(v) if np.isfinite(v) else math.inf

    lo, hi = max(r_lo, radii[k] - step), min(r_hi, radii[k] + step)
    res = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    r = float(res.x) if res.fun <= scan_best else float(radii[k])
    t2 = float(branch * _theta2(np.array([r]), a1, a2)[0])
    v = verified_worst(prob, t2, 0.0, n_check=n_check)
    return RadiusOptimum(cond.impact_law, objective, r, branch, t2, v.objective, v.Pn_Ns, v.gamma_rad,
                         scan_best, step)


def claims_comparison(claims: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """The claims tables of the two laws (``{"paper": df, "stronge": df}``, columns of
    :mod:`pegvib_opt.claims`) side by side: one row per claim, the verdict and our
    value under each law, ``flips`` where the verdicts differ."""
    a, b = claims["paper"], claims["stronge"]
    m = a[["claim", "verdict", "ours", "our_value"]].merge(
        b[["claim", "verdict", "ours", "our_value"]], on="claim", how="outer",
        suffixes=("_paper", "_stronge"), sort=False)
    m["flips"] = m["verdict_paper"] != m["verdict_stronge"]
    return m


def law_comparison_table(claims: dict[str, pd.DataFrame], nominal: dict[str, dict],
                         placement: dict[str, dict[str, RadiusOptimum]]) -> pd.DataFrame:
    """One tidy table (``kind`` = ``claim``, ``nominal`` or ``placement``): per row the
    item, its value under each law, the change and whether a verdict flips. ``nominal``:
    law → ImpactResult-like dict (Pn_Ns, Pt_Ns, Ptp_Ns, gamma_deg, energy ratio);
    ``placement``: objective → law → :class:`RadiusOptimum`. The two elbow branches are
    mirror images (same worst case over the full φ circle), so the branch is reported,
    never counted as a flip."""
    rows = []
    for _, r in claims_comparison(claims).iterrows():
        rows.append({"kind": "claim", "item": r.claim, "unit": "", "paper": r.verdict_paper,
                     "stronge": r.verdict_stronge, "change": "flips" if r.flips else "same",
                     "flips": bool(r.flips), "detail_paper": r.ours_paper, "detail_stronge": r.ours_stronge})
    for key, unit in (("Pn_Ns", "N s"), ("Pt_Ns", "N s"), ("Ptp_Ns", "N s"), ("gamma_deg", "deg"),
                      ("energy_ratio", "1 (K'/K)")):
        p, s = nominal["paper"][key], nominal["stronge"][key]
        rows.append({"kind": "nominal", "item": f"nominal impact {key}", "unit": unit, "paper": p,
                     "stronge": s, "change": s - p, "flips": False,
                     "detail_paper": "", "detail_stronge": nominal["stronge"].get("regime", "")})
    for obj, d in placement.items():
        p, s = d["paper"], d["stronge"]
        scale, unit = (1.0, "N s") if obj == "Pn" else (1 / DEG, "deg")
        rows.append({"kind": "placement", "item": f"min-max {obj}: optimal hole distance from the base axis",
                     "unit": "m", "paper": p.radius_m, "stronge": s.radius_m, "change": s.radius_m - p.radius_m,
                     "flips": False,  # the elbow branches are mirror images: equal worst cases, a tie
                     "detail_paper": f"elbow {p.branch:+d}, theta2 {p.theta2_rad / DEG:.2f} deg, scan step "
                                     f"{1000 * p.scan_step_m:.1f} mm",
                     "detail_stronge": f"elbow {s.branch:+d}, theta2 {s.theta2_rad / DEG:.2f} deg"})
        rows.append({"kind": "placement", "item": f"min-max {obj}: verified worst case over phi", "unit": unit,
                     "paper": p.worst_objective * scale, "stronge": s.worst_objective * scale,
                     "change": (s.worst_objective - p.worst_objective) * scale, "flips": False,
                     "detail_paper": "", "detail_stronge": ""})
        # the paper's optimum judged by the consistent law: how much it loses there
        rows.append({"kind": "placement", "item": f"min-max {obj}: paper's optimum under Stronge's law",
                     "unit": unit, "paper": p.worst_objective * scale,
                     "stronge": d.get("paper_at_stronge", math.nan) * scale,
                     "change": (d.get("paper_at_stronge", math.nan) - s.worst_objective) * scale,
                     "flips": False, "detail_paper": "",
                     "detail_stronge": "change = loss against Stronge's own optimum"})
    return pd.DataFrame(rows)


def with_law(cond: ImpactConditions, impact_law: str) -> ImpactConditions:
    """A copy of ``cond`` under another impact law (μ' set to μ: Stronge's is isotropic)."""
    return replace(cond, impact_law=impact_law, mu_prime=None if impact_law == "stronge" else cond.mu_prime)


def placement_law_row(scenario: str, objective: str, unit: str, problems: dict, optima: dict, checks: dict,
                      cross: dict) -> dict:
    """One row of ``placement_law_comparison``: the min-max placement of one scenario and
    objective under both laws (``optima``: law -> :class:`~.placement.PlacementOptimum`,
    ``checks``: law -> :class:`~.placement_search.PlacementCheck`, ``cross``: law -> the
    *other* law's optimum judged by this law, verified over φ), and how far the optimum
    moves. The worst case depends on the hole only through its distance ``r`` from the
    base axis (θ1 is free: the reported x, y is one point of the rectangle at that
    distance), and with the contact on the joint-4 axis not on θ4 either (then
    ``delta_theta4_deg`` is blank); the elbow branches are mirror images. Values in the
    objective's ``unit`` (γ in rad)."""
    row = {"scenario": scenario, "objective": objective, "unit": unit}
    for law in ("paper", "stronge"):
        o, c = optima[law], checks[law]
        row.update({f"{law}_method": "IPOPT epigraph NLP" if law == "paper" else "compass search",
                    f"{law}_r_m": math.hypot(o.x_m, o.y_m), f"{law}_x_m": o.x_m, f"{law}_y_m": o.y_m,
                    f"{law}_theta2_deg": o.theta2_rad / DEG, f"{law}_theta4_deg": o.theta4_rad / DEG,
                    f"{law}_branch": o.branch, f"{law}_worst": o.worst_objective,
                    f"{law}_worst_phi_deg": o.worst_phi_rad / DEG, f"{law}_converged": o.refine_converged,
                    f"{law}_check_worst": c.other_objective, f"{law}_check_gap": c.gap,
                    f"{law}_check_relative_gap": c.relative_gap})
    on_axis = problems["paper"].cond.dx_m == 0 and problems["paper"].cond.dy_m == 0
    d4 = (optima["stronge"].theta4_rad - optima["paper"].theta4_rad + math.pi) % (2 * math.pi) - math.pi
    row.update({"delta_r_mm": 1000 * (row["stronge_r_m"] - row["paper_r_m"]),
                "delta_theta2_deg": abs(row["stronge_theta2_deg"]) - abs(row["paper_theta2_deg"]),
                "delta_theta4_deg": math.nan if on_axis else d4 / DEG,
                "delta_worst": row["stronge_worst"] - row["paper_worst"],
                "paper_optimum_under_stronge": cross["stronge"],
                "loss_of_paper_optimum_under_stronge": cross["stronge"] - row["stronge_worst"],
                "stronge_optimum_under_paper": cross["paper"],
                "loss_of_stronge_optimum_under_paper": cross["paper"] - row["paper_worst"]})
    return row


def placement_under_both_laws(scenario: str, objective: str, problems: dict, main_law: str, main_optimum, *,
                              n_starts: int = 6, seed: int = 0, refine: bool = True, n_check: int = 720) -> dict:
    """:func:`placement_law_row` of one scenario and objective: ``problems`` (law ->
    :class:`~.placement.PlacementProblem`, the same but for the law), ``main_optimum``
    the optimum under ``main_law``; the other law's optimum is solved here
    (:func:`~.placement.optimise_placement`: IPOPT for the paper's law, the
    derivative-free search for Stronge's), both checked by
    :func:`~.placement_search.verify_placement` and each judged by the other law."""
    from .configuration import objective_unit
    from .placement import optimise_placement
    from .placement_search import verify_placement

    other = "stronge" if main_law == "paper" else "paper"
    opts = {main_law: main_optimum,
            other: optimise_placement(problems[other], n_starts=n_starts, seed=seed, refine=refine,
                                      n_check=n_check)}
    checks = {law: verify_placement(problems[law], opts[law], n_check=n_check) for law in opts}
    cross = {law: verified_worst(problems[law], opts[o].theta2_rad, opts[o].theta4_rad, n_check=n_check).objective
             for law, o in (("stronge", "paper"), ("paper", "stronge"))}
    return placement_law_row(scenario, objective, objective_unit(objective), problems, opts, checks, cross)
