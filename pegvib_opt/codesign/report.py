"""Words and claims for the co-design study: designs spelled out, the claims table
(through :class:`~pegvib_opt.claims.ClaimsTable`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..claims import ClaimsTable
from ..units import DEG
from .problem import FRICTION_LAW, CoDesignProblem, DesignResult

__all__ = ["describe_design", "claims_table", "paper_position", "moving_placement_rows",
           "sensitivity_rows"]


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


def sensitivity_rows(problem: CoDesignProblem, paper: DesignResult, knees: pd.DataFrame
                     ) -> pd.DataFrame:
    """Worst Pn and γ of the paper's and the knee design under each pairing of contact
    side and hole velocity: at rest (as before issue 23), independent (every φ with every
    first-contact velocity; the default), and contact side within ±45°, ±15°, 0° of the
    direction the peg meets the chamfer from (see :func:`worst_case_impact`)."""
    from .problem import Design, evaluate_design

    designs = [("paper", paper.design)]
    if not knees.empty:
        k = knees[knees.role == "knee"].iloc[0]
        designs.append(("knee", Design(k.alpha_deg * DEG, k.chamfer_width_mm * 1e-3,
                                       float(k.omega_rad_s), float(k.k), k.theta_deg * DEG,
                                       float(k.hole_x_m), float(k.hole_y_m), int(k.elbow),
                                       k.theta4_deg * DEG)))
    pairings = [("at rest", dict(moving_hole=False)),
                ("independent (default)", dict(moving_hole=True, contact_spread_deg=180.0)),
                ("contact side ±45°", dict(moving_hole=True, contact_spread_deg=45.0)),
                ("contact side ±15°", dict(moving_hole=True, contact_spread_deg=15.0)),
                ("contact side exact", dict(moving_hole=True, contact_spread_deg=0.0))]
    rows = []
    for label, d in designs:
        for name, kw in pairings:
            r = evaluate_design(problem.replace(**kw), d)
            rows.append({"design": label, "pairing": name, "omega_rad_s": r.design.omega_rad_s,
                         "worst_Pn_Ns": r.impact.worst_Pn_Ns,
                         "worst_gamma_deg": r.impact.worst_gamma_rad / DEG,
                         "hole_speed_max_mm_s": r.hole_speed_max_m_s * 1e3,
                         "feasible": r.feasible, "violations": "; ".join(r.violations)})
    return pd.DataFrame(rows)


def moving_placement_rows(problem: CoDesignProblem, placements, knees: pd.DataFrame
                          ) -> pd.DataFrame:
    """The knee designs at the rest placement of their α (the table's position, as the
    placement step gave it before issue 23's point 3) and at the position the design
    uses (turned about the base axis for its own table velocities,
    :func:`~.moving_placement.choose_rotation`): worst Pn and γ with the hole moving,
    and the turn (deg)."""
    from .polish import _nearest_placement
    from .problem import Design, evaluate_design

    rows = []
    for _, k in knees.iterrows():
        pl = _nearest_placement(placements, float(k.alpha_deg))
        if pl is None:
            continue
        d = Design(k.alpha_deg * DEG, k.chamfer_width_mm * 1e-3, float(k.omega_rad_s),
                   float(k.k), k.theta_deg * DEG, float(k.hole_x_m), float(k.hole_y_m),
                   int(k.elbow), k.theta4_deg * DEG)
        rest = evaluate_design(problem, Design(d.alpha_rad, d.chamfer_width_m, d.omega_rad_s,
                                               d.k, d.theta_rad, pl.hole_x_m, pl.hole_y_m,
                                               pl.elbow, pl.theta4_rad))
        turn = (math.atan2(d.hole_y_m, d.hole_x_m) - math.atan2(pl.hole_y_m, pl.hole_x_m)) / DEG
        rows.append({"design": k.role, "alpha_deg": k.alpha_deg,
                     "rest_hole_x_m": pl.hole_x_m, "rest_hole_y_m": pl.hole_y_m,
                     "rest_elbow": pl.elbow, "hole_x_m": d.hole_x_m, "hole_y_m": d.hole_y_m,
                     "elbow": d.elbow, "turn_about_base_deg": (turn + 180) % 360 - 180,
                     "worst_Pn_rest_placement_Ns": rest.impact.worst_Pn_Ns,
                     "worst_Pn_Ns": float(k.worst_Pn_Ns),
                     "worst_gamma_rest_placement_deg": rest.impact.worst_gamma_rad / DEG,
                     "worst_gamma_deg": float(k.worst_gamma_deg),
                     "feasible_rest_placement": rest.feasible, "feasible": bool(k.feasible)})
    return pd.DataFrame(rows)


def claims_table(problem: CoDesignProblem, run, paper: DesignResult, knees: pd.DataFrame,
                 check: pd.DataFrame, *, hv: dict, bench: pd.DataFrame, sens: pd.DataFrame,
                 n_verify: int, law: dict | None = None,
                 moving: pd.DataFrame | None = None) -> pd.DataFrame:
    """Where the paper's design sits, what each objective gains or loses against it, the
    moving-hole impact, the resonance cap, the escape criteria, the verification and the
    bench. Long because it is a flat list of claims, each one ClaimsTable call with its
    own wording and reason; splitting it would only scatter that list."""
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
    wn = problem.omega_n_rad_s
    src = ("given (search.natural_frequency_rad_s)" if problem.natural_frequency_rad_s
           is not None else f"√(k/m) of the mount, k = {problem.mount_stiffness_n_m:g} N/m, "
           f"m = {problem.mount_mass_kg:g} kg")
    nres = int((run.front["omega_binding"] == "resonance (Eq 3.10)").sum()) \
        if not run.front.empty else 0
    ct.qualitative("The resonance limit of Eq 3.10 (ω < ω_n / 2) is applied",
                   paper="ω < ω_n/2, ω_n not given",
                   ours=f"applied by default: ω_n = {wn:.4g} rad/s ({src}), cap "
                        f"{wn / 2:.4g} rad/s; it binds at {nres} of {len(run.front)} front "
                        f"points (robot maximum {problem.omega_range_rad_s[1]:g} rad/s)",
                   verdict="holds",
                   reason="the mount parameters are choices of the study file (the paper "
                          "gives no ω_n): the bench's lateral mount stiffness (40 N/mm) and "
                          "the SCARA's link-3 mass (5 kg); omega_limit_resonance_eq3_10_rad_s "
                          "in every row", our_value=wn / 2, unit="rad/s")
    over = dict(paper.constraints)["omega_over_limit_rel"]
    ct.qualitative("The paper's ω = 4 rad/s is within Eqs 3.7, 3.9, 3.10",
                   paper="ω = 4 rad/s ('Eq 3.7 gives about 4 rad/s')",
                   ours=f"upper limit {lim.upper_rad_s:.4f} rad/s ({lim.binding}); ω exceeds it "
                        f"by {_pct(over)}" if over > 0 else f"ω is {_pct(-over)} below it",
                   verdict="partly" if over > 0 else "holds",
                   reason="the paper rounds Eq 3.7 to 4 rad/s",
                   paper_value=4.0, our_value=lim.upper_rad_s, unit="rad/s")
    im = paper.impact
    ct.qualitative("Moving hole: the paper's design's worst impact with the table's velocity "
                   "at first contact",
                   paper="hole at rest (chapter 2)",
                   ours=f"worst Pn {im.worst_Pn_Ns:.4f} N s ({_pct(im.worst_Pn_Ns / im.worst_Pn_at_rest_Ns - 1)} "
                        f"vs {im.worst_Pn_at_rest_Ns:.4f} at rest), worst γ "
                        f"{im.worst_gamma_rad / DEG:.1f}° (at rest {im.worst_gamma_at_rest_rad / DEG:.1f}°), "
                        f"table speed at first contact up to {paper.hole_speed_max_m_s * 1e3:.1f} mm/s",
                   verdict="n/a",
                   reason="relative velocity of the contact (ImpactModel hole_velocity_m_s); "
                          "velocities: the path velocity at the first-hit time of every offset "
                          "of U (uniform), pairing with φ " +
                          ("independent (every φ with every velocity)" if
                           problem.contact_spread_deg >= 180 else
                           f"by contact side ±{problem.contact_spread_deg:g}°") +
                          "; impact_sensitivity.csv for the other pairings")
    g_ok = im.worst_gamma_rad <= problem.gamma_escape_rad
    e39 = paper.design.omega_rad_s <= lim.chamfer_rad_s
    nf = len(run.front)
    if nf:
        fr = run.front
        n39 = int((fr["omega_binding"] == "chamfer escape (Eq 3.9)").sum())
        ng = int((fr["worst_gamma_deg"] >= problem.gamma_escape_rad / DEG - 0.5).sum())
        slack39 = float((fr["omega_rad_s"] / fr["omega_limit_chamfer_eq3_9_rad_s"]).max())
    else:
        n39 = ng = 0
        slack39 = math.nan
    ct.qualitative("Escape: Eq 3.9 and worst γ ≤ 90° (same relative velocity) agree",
                   paper="Eq 3.9 (v_t ≥ 0 before the impact, largest lateral speed)",
                   ours=f"paper's design: Eq 3.9 {'met' if e39 else 'violated'} (ω "
                        f"{paper.design.omega_rad_s:.3g} vs {lim.chamfer_rad_s:.3g} rad/s), "
                        f"worst γ {im.worst_gamma_rad / DEG:.1f}° "
                        f"({'≤' if g_ok else '>'} {problem.gamma_escape_rad / DEG:g}°); on the "
                        f"front Eq 3.9 binds ω at {n39} of {nf} points (largest ω / Eq 3.9 "
                        f"limit {slack39:.3f}), γ is within 0.5° of the limit at {ng}",
                   verdict="contradicted" if (e39 and not g_ok) else "holds",
                   reason="they do not agree: γ ≤ 90° binds. Eq 3.9 asks the pre-impact "
                          "along-slope relative velocity to be ≥ 0; γ ≤ 90° asks it of the "
                          "post-impact one, which friction (P_t = μ P_n against the slope) "
                          "and the hole's motion during the impact lower, so γ ≤ 90° is the "
                          "stricter test and the one the co-design applies; Eq 3.9 stays as "
                          "an ω limit")
    if run.empty:
        ct.qualitative("A feasible co-design exists within the part limits",
                       verdict="contradicted", paper="",
                       ours=f"no feasible design in {len(run.trials)} trials: the feasible set "
                            "is empty (no front reported)",
                       reason="every trial violates a constraint; see trials.csv, column "
                              "violations")
        return ct.frame()
    ct.qualitative("The paper's design is feasible under the moving-hole impact",
                   paper="the chosen design", ours="feasible" if paper.feasible else
                   "infeasible: " + "; ".join(paper.violations),
                   verdict="holds" if paper.feasible else "contradicted",
                   reason="same constraints as every design (problem.py)")
    pos = paper_position(run.front, cols, pobj)
    bi = pos["best_index"]
    best = run.front.iloc[bi]
    ct.qualitative("The paper's design is Pareto-optimal for (engagement time upper bracket, "
                   "worst Pn, worst γ)", paper="α = 45°, w = h = 2.2 mm, ω = 4 rad/s, k = 1.1, "
                   "θ = 0 (chosen, optimality not claimed)",
                   ours=(f"dominated by {pos['n_dominating']} of {len(run.front)} front points; "
                         f"the closest is better in every objective by at least "
                         f"{-100 * pos['eps_rel']:.1f} %" if pos["dominated"] else
                         f"not dominated by any of {len(run.front)} front points "
                         f"(ε-indicator {100 * pos['eps_rel']:+.1f} %)"),
                   verdict="contradicted" if pos["dominated"] else
                   "holds" if paper.feasible else "n/a",
                   reason=("" if paper.feasible or pos["dominated"] else
                           "n/a: the paper's design is infeasible here, so no feasible "
                           "design need dominate it; ") +
                          f"closest front point {bi}: " + describe_design(best, cols),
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
    ct.qualitative("Knee design against the paper's design (model)",
                   paper=", ".join(f"{c} {pobj[n]:.4g}" for n, c in enumerate(cols)),
                   ours=", ".join(f"{c} {kn[c]:.4g} ({_pct(kn[c] / pobj[n] - 1)})"
                                  for n, c in enumerate(cols)),
                   verdict="n/a", reason=describe_design(kn, cols))
    if len(bench) and "paper" in set(bench.design):
        pb = bench[bench.design == "paper"].iloc[0]
        for _, b in bench[bench.design != "paper"].iterrows():
            ct.qualitative(f"Bench speed-up of the {b.design} design over the paper's "
                           "(chapter-4 bench, search time P95)",
                           paper=f"paper's design: P95 {pb.bench_search_time_p95_s:.3g} s, "
                                 f"success {pb.bench_success_rate:.1%}",
                           ours=f"P95 {b.bench_search_time_p95_s:.3g} s (×"
                                f"{b.bench_search_time_p95_speedup_vs_paper:.2f} vs the paper's; "
                                f"the model's upper-bracket P95 says ×"
                                f"{b.model_p95_engagement_time_upper_speedup_vs_paper:.2f}), "
                                f"median {b.bench_search_time_median_s:.3g} s, success "
                                f"{b.bench_success_rate:.1%} of {int(b.bench_n_trials)} trials",
                           verdict="n/a",
                           reason="bench.csv: same offsets (seed), force strategy of Fig 4.4 "
                                  "on the simulated bench with the design's chamfer and path",
                           our_value=float(b.bench_search_time_p95_speedup_vs_paper),
                           unit="1 (speed-up)")
    if moving is not None and len(moving):
        m = moving[moving.design == "knee"]
        m = m.iloc[0] if len(m) else moving.iloc[0]
        ct.qualitative("Placement with the hole moving (knee design)",
                       paper="hole at rest (chapter 2)",
                       ours=f"rest placement: θ2 from the rest min-max; the hole turned "
                            f"{m.turn_about_base_deg:+.1f}° about the base axis for the "
                            f"design's own table velocities: worst Pn {m.worst_Pn_Ns:.4f} N s "
                            f"(at the rest position {m.worst_Pn_rest_placement_Ns:.4f}), worst "
                            f"γ {m.worst_gamma_deg:.1f}° ({m.worst_gamma_rest_placement_deg:.1f}°)",
                       verdict="n/a",
                       reason="at rest the worst case over φ depends on θ2 only (θ1, θ4 "
                              "free, checked per α); with the hole moving θ1 matters, chosen "
                              "per design (moving_placement.py); placement_moving_hole.csv")
    if law:
        la, lb = problem.cond.impact_law, ("stronge" if problem.cond.impact_law == "paper"
                                           else "paper")
        ks = law.get("knee_shift")
        kt = ("" if ks is None else
              f"; the knee polished under {lb}: α {ks['knee_shift_alpha_deg']:+.1f}°, w "
              f"{ks['knee_shift_chamfer_width_mm']:+.2f} mm, k {ks['knee_shift_k']:+.3f}, ω "
              f"{ks['knee_shift_omega_rad_s']:+.2f} rad/s; time "
              f"{_pct(ks['knee_shift_time_rel'])}, Pn {_pct(ks['knee_shift_worst_Pn_Ns_rel'])}, "
              f"γ {_pct(ks['knee_shift_worst_gamma_deg_rel'])}")
        ct.qualitative(f"The co-design's conclusions under {lb}'s law (re-evaluation)",
                       paper="paper's friction law (Eqs 2.12-2.13)",
                       ours=f"{law['n']} designs re-evaluated: feasible {law['n_feasible_a']} "
                            f"({la}) vs {law['n_feasible_b']} ({lb}); "
                            f"{law['n_lose_feasibility']} lose and {law['n_gain_feasibility']} "
                            f"gain feasibility, {law['n_leave_front']} leave and "
                            f"{law['n_join_front']} join the re-evaluated front; worst Pn "
                            f"changes {_pct(law['worst_Pn_Ns_change_min'])} to "
                            f"{_pct(law['worst_Pn_Ns_change_max'])}, worst γ "
                            f"{_pct(law['worst_gamma_deg_change_min'])} to "
                            f"{_pct(law['worst_gamma_deg_change_max'])}" + kt,
                       verdict="n/a",
                       reason="law_comparison.csv: front points spread along the front, the "
                              "paper's and the bench designs, same design under both laws "
                              "(the engagement time does not depend on the law); Stronge's "
                              "law costs ~100x per evaluation, so no Stronge NSGA-II")
    bad = int(check["beyond_target"].sum()) if len(check) else 0
    tgt = float(check["margin_target"].iloc[0]) if len(check) else math.nan
    mx = float(check["margin_rel"].max()) if len(check) else math.nan
    ct.qualitative(f"No front point is dominated by a verification design by more than "
                   f"{100 * tgt:g} %",
                   ours=f"{bad} of {len(check)} front points beyond it; largest margin "
                        f"{100 * mx:.2f} %; {int((check['n_dominating'] > 0).sum())} dominated "
                        f"at all; over {n_verify} verification designs. Hypervolume: front "
                        f"{hv['hv_front']:.4f}, verification {hv['hv_verification']:.4f}, "
                        f"union {hv['hv_union']:.4f}",
                   verdict="holds" if bad == 0 else "contradicted",
                   reason="verification.csv: dense grid + Sobol points + random placements, "
                          "the same evaluation (codesign/verify.py)",
                   our_value=bad, unit="points")
    return ct.frame()
