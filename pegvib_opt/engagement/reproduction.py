"""The chapter-4 reproduction table (through :class:`pegvib_opt.claims.ClaimsTable`).

Verdict rules: ``relative(tol)`` for numbers measured on the paper's physical bench
against our simulated one; ``paper_precision`` for counts; ``qualitative`` for the
strategy's claims (holds / contradicted, with the evidence); ``input`` / ``model``
for rows that restate what we put in, which cannot confirm the paper.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..claims import ClaimsTable
from ..units import MM as _MM

__all__ = ["reproduction_table", "sensitivity_note"]


def sensitivity_note(sens: pd.DataFrame, col: str, fmt: str) -> str:
    """One clause per sensitivity row: 'gamma 0.5 deg/s 0.2/omega 3.98: <value>'."""
    parts = []
    for _, r in sens.iterrows():
        parts.append(f"gamma {r['angular_error_max_deg']:g} deg/s {r['safety_factor']:g}/"
                     f"omega {r['omega_rad_s']:.2f}: {format(r[col], fmt)}")
    return "; ".join(parts)


def reproduction_table(*, a_m: float, limits, omega_rad_s: float, predicted: dict[str, float],
                       reading_label: str, bench_params, strategy, comp: dict[str, Any],
                       cf: pd.DataFrame, pts: pd.DataFrame, abl: pd.DataFrame,
                       summ: dict[str, Any], fzs: float, sens: pd.DataFrame) -> pd.DataFrame:
    """Every chapter-4 claim of PAPER-GUIDE.md against the study's results (explicit
    arguments: the setup's numbers and the experiments' tables)."""
    t = ClaimsTable()
    a_mm = a_m / _MM
    t.number("amplitude A = B = (11.18 - 3.18)/2 mm", paper_value=4.0, our_value=a_mm,
             unit="mm", tol=0.01, reason="Eq 3.3 with the 11.18 mm square and T2 = 3.18 mm")
    t.number("omega from Eq 3.7 (rad/s)", paper_value=4.0, our_value=limits.delay_rad_s,
             unit="rad/s", tol=0.02, our_decimals=3, reason="paper rounds 3.98 to 4")
    t.number("omega from Eq 3.9 (rad/s)", paper_value=8.4, our_value=limits.chamfer_rad_s,
             unit="rad/s", tol=0.02, our_decimals=3, reason="v_i tan(45 deg)/sqrt(A^2+(kB)^2)")
    t.number("omega used (rad/s)", paper_value=4.0, our_value=omega_rad_s, unit="rad/s",
             tol=0.02, our_decimals=3,
             reason=f"Eq 3.11, binding limit: {limits.binding}; we use the unrounded value")
    t.number("predicted sweep time (s)", paper_value=4.71, our_value=predicted["at_omega"],
             unit="s", tol=0.05, our_decimals=3,
             reason=f"pegvib_opt.sweep.paper_sweep_time (default reading {reading_label}) at "
                    f"the omega used; {predicted['at_4']:.3f} s at 4 rad/s; the sweep "
                    "engine's reading of 3.5 gives more than the paper's number")
    k_rim = bench_params.rim_stiffness_n_m
    t.restated("0.1 mm deeper gives about 42 N", kind="input", paper="42 N",
               ours=f"{k_rim * 1e-4:.2f} N", paper_value=42.0, our_value=k_rim * 1e-4,
               unit="N", reason="bench calibration: contact spring chosen so a rim contact in "
               "series with the mount gives 42 N per 0.1 mm")
    h_lim = bench_params.shutdown_force_n / k_rim / _MM
    t.number("h_t limit (280/42)*0.1 mm", paper_value=0.67, our_value=h_lim, unit="mm",
             tol=0.02, our_decimals=3,
             reason=f"follows from the 42 N/0.1 mm input; we use h_t = "
                    f"{strategy.h_t_m / _MM:g} mm")
    a4 = cf[np.isclose(cf["amplitude_mm"], 4.0)]
    a8 = cf[np.isclose(cf["amplitude_mm"], 8.0)]
    if len(a4):
        v = float(a4["ptv_fz_n"].max())
        t.restated("peak-to-valley fz at A = 4 mm, 0.2 mm deep (N)", kind="input",
                   paper="42 N", ours=f"{v:.1f} N", paper_value=42.0, our_value=v, unit="N",
                   reason=f"calibrated: surface slope chosen so the noise-free value at "
                          f"omega = 4 is 42 N; sensed (1 N noise) range over omega "
                          f"{a4['ptv_fz_n'].min():.1f}-{a4['ptv_fz_n'].max():.1f} N; "
                          f"F_z,s used = {fzs:.1f} N")
    if len(a8):
        v = float(a8["ptv_fz_n"].mean())
        t.number("peak-to-valley fz at A = 8 mm, 0.2 mm deep (N)", paper_value=65.0,
                 our_value=v, unit="N", tol=0.15, our_decimals=1,
                 reason="prediction of the bench (tilt calibrated at 4 mm only); mean over "
                        "omega")
    spread = max((float(g["ptv_fz_true_n"].max() - g["ptv_fz_true_n"].min())
                  for _, g in cf.groupby("amplitude_mm")), default=math.nan)
    t.qualitative("peak-to-valley fz independent of omega (4, 5, 6 rad/s): spread (N)",
                  verdict="holds" if spread < 3.0 else "contradicted", paper="0 N",
                  ours=f"{spread:.2f} N", paper_value=0.0, our_value=spread, unit="N",
                  reason="largest noise-free spread over omega at one amplitude (holds if "
                         "< 3 N); quasi-static bench, so speed enters only through the "
                         "friction direction")
    p5 = pts[pts["point"] == 5].iloc[0]
    t.number("point 5 first-contact fz (N)", paper_value=115.0,
             our_value=float(p5["first_contact_fz_n"]), unit="N", tol=0.15, our_decimals=1,
             reason=f"depends on h_t (ours {strategy.h_t_m / _MM:g} mm, paper's not given) "
                    "and the surface height at the point")
    t.number("point 5 search time (s)", paper_value=0.172, our_value=float(p5["search_time_s"]),
             unit="s", tol=0.25, our_decimals=3,
             reason="point 5 placed at (A, B), the direction the table first moves; 25 Hz "
                    "samples quantise the time to 0.04 s")
    for pt, moves in ((3, 3), (8, 2)):
        row = pts[pts["point"] == pt].iloc[0]
        t.number(f"point {pt} search movements", paper_value=moves,
                 our_value=int(row["n_search_movements"]), unit="", decimals=0, our_decimals=0,
                 reason="our point numbering is a reconstruction (Fig 4.6 lost), so the "
                        "per-point count is not comparable one to one; total over 8 points: "
                        f"{int(pts['n_search_movements'].sum())}")
    nb = int(pts["below_paper_4p71"].sum())
    t.number("each of the 8 points engaged below the predicted 4.71 s", paper_value=8,
             our_value=nb, unit="points", decimals=0, our_decimals=0,
             reason=f"{int(pts['success'].sum())}/8 engaged; {int(pts['below_predicted'].sum())}"
                    f"/8 below our predicted {predicted['at_omega']:.2f} s; false detections "
                    "(stop delay carries the peg out of the mouth) add search time")
    _strategy_rows(t, abl, summ, sens)
    t.restated("identified c33 fed to Eq 4.3 (m/N)", kind="input", paper="c33",
               ours=f"{comp['estimate'].c33_m_per_n:.4g}",
               our_value=comp["estimate"].c33_m_per_n, unit="m/N",
               reason=f"true {comp['c33_true']:.4g}; whole-matrix scaled error "
                      f"{comp['error']:.3%}")
    return t.frame()


def _strategy_rows(t: ClaimsTable, abl: pd.DataFrame, summ: dict, sens: pd.DataFrame) -> None:
    full = abl[abl["variant"] == "full"].iloc[0]
    noh2 = abl[abl["variant"] == "no_h2_check"].iloc[0]
    nomu = abl[abl["variant"] == "no_move_up"].iloc[0]
    t.qualitative(
        "strategy removes Problem 1 (false detection); success rate without / with h2 check",
        verdict="holds" if full["success_rate"] > noh2["success_rate"] + 0.1 else "contradicted",
        paper="solved", ours=f"{noh2['success_rate']:.3f} / {full['success_rate']:.3f}",
        reason=f"holds if the h2 check raises the success rate by > 0.1; no-h2 false "
               f"insertions {noh2['false_insert']:.3f} of trials")
    t.qualitative(
        "strategy removes Problem 2 (force, deflection); peak force without / with move-up (N)",
        verdict="holds" if nomu["peak_force_n_max"] > full["peak_force_n_max"] else "contradicted",
        paper="solved", ours=f"{nomu['peak_force_n_max']:.0f} / {full['peak_force_n_max']:.0f}",
        reason=f"holds if the move-up lowers the peak force; shutdowns without move-up "
               f"{nomu['shutdown']:.3f}, with {full['shutdown']:.3f}; max lateral deflection "
               f"{nomu['max_lateral_deflection_mm_max']:.2f} vs "
               f"{full['max_lateral_deflection_mm_max']:.2f} mm")
    t.number(
        "engagement always succeeds within the calculated sweep time (ch. 5)", paper_value=1.0,
        our_value=summ["fraction_search_below_predicted"], unit="", tol=0.02, our_decimals=3,
        reason=f"Monte Carlo n = {summ['n_trials']}: success {summ['success_rate']:.3f} "
        f"[{summ['success_ci95_lo']:.3f}, {summ['success_ci95_hi']:.3f}], search time mean "
        f"{summ['search_time_s_mean']:.2f} s, P95 {summ['search_time_s_p95']:.2f} s; failures "
        f"are timeouts near the edges of U where the table carries the peg out of the "
        f"mouth during t_d each time (overshoots per trial "
        f"{summ['overshoots_per_trial']:.2f}); success rate by setting: "
        + sensitivity_note(sens, "success_rate", ".3f"))
    pk = summ["peak_force_n_max"]
    t.qualitative(
        "vertical force stays below 280 N during the search (ch. 5)",
        verdict="holds" if pk <= 280.0 else "contradicted", paper="280 N", ours=f"{pk:.1f} N",
        paper_value=280.0, our_value=pk, unit="N",
        reason="largest true contact force over all Monte Carlo trials: brief peaks after the "
               "h2 move-down of a false detection (no shutdown: it needs ~5 s above 280 N); "
               "largest force by setting: " + sensitivity_note(sens, "peak_force_n_max", ".0f"))
