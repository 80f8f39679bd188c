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


def _trials(summ) -> str:
    return f"Monte Carlo n = {int(summ['n_trials'])} trials"


def _band(bands: pd.DataFrame | None, col: str) -> tuple[float, float, str]:
    """(lo, hi, text) of a prediction over the one-at-a-time bands."""
    if bands is None or not len(bands):
        return math.nan, math.nan, ""
    v = bands[col].to_numpy(float)
    parts = [f"{r['parameter']} {r['value']:g}: {r[col]:.1f}" for _, r in bands.iterrows()
             if r["parameter"] != "nominal"]
    return float(np.nanmin(v)), float(np.nanmax(v)), (
        f"band {np.nanmin(v):.1f}-{np.nanmax(v):.1f} over " + "; ".join(parts))


def reproduction_table(*, a_m: float, limits, omega_rad_s: float, predicted: dict[str, float],
                       reading_label: str, bench_params, strategy, comp: dict[str, Any],
                       press: dict[str, Any] | None = None, cf: pd.DataFrame,
                       pts: pd.DataFrame, abl: pd.DataFrame, summ: dict[str, Any], fzs: float,
                       sens: pd.DataFrame, bands: pd.DataFrame | None = None,
                       readings: pd.DataFrame | None = None,
                       conv: pd.DataFrame | None = None,
                       with_settings: bool = False) -> pd.DataFrame:
    """Every chapter-4 claim of PAPER-GUIDE.md against the study's results (explicit
    arguments: the setup's numbers and the experiments' tables). (Long: one
    statement per row, in the table's order.) The Monte Carlo rows name their trial
    count as their numerical setting; ``with_settings`` keeps the private column
    :func:`pegvib_opt.claims.with_sensitivity` reads (the workflow compares the table
    with the same one from the first half of the trials)."""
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
             reason=f"pegvib_opt.search.sweep.paper_sweep_time (default reading "
                    f"{reading_label}) at the omega used; {predicted['at_4']:.3f} s at 4 rad/s; the sweep "
                    "engine's reading of 3.5 gives more than the paper's number")
    k_rim = bench_params.rim_stiffness_n_m
    t.restated("0.1 mm deeper gives about 42 N", kind="input", paper="42 N",
               ours=f"{k_rim * 1e-4:.2f} N", paper_value=42.0, our_value=k_rim * 1e-4,
               unit="N", reason="bench calibration: contact spring chosen so a rim contact in "
               "series with the mount gives 42 N per 0.1 mm")
    h_lim = bench_params.shutdown_force_n / k_rim / _MM
    t.restated("h_t limit (280/42)*0.1 mm", kind="input", paper="0.67 mm",
               ours=f"{h_lim:.3f} mm", paper_value=0.67, our_value=h_lim, unit="mm",
               reason=f"280 N over the input stiffness (42 N/0.1 mm): restates two inputs; "
                      f"we use h_t = {strategy.h_t_m / _MM:g} mm")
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
        lo, hi, txt = _band(bands, "ptv_fz_true_n")
        t.number("peak-to-valley fz at A = 8 mm, 0.2 mm deep (N)", paper_value=65.0,
                 our_value=v, unit="N", tol=0.15, our_decimals=1,
                 ours=f"{v:.1f} N (band {lo:.1f}-{hi:.1f} N)",
                 reason="prediction of the bench (tilt calibrated at 4 mm only); mean over "
                        f"omega; noise-free {txt} N")
    spread = max((float(g["ptv_fz_true_n"].max() - g["ptv_fz_true_n"].min())
                  for _, g in cf.groupby("amplitude_mm")), default=math.nan)
    t.restated("peak-to-valley fz independent of omega (4, 5, 6 rad/s): spread (N)",
               kind="model", paper="0 N", ours=f"{spread:.2f} N", paper_value=0.0,
               our_value=spread, unit="N",
               reason="built into the quasi-static bench (speed enters only through the "
                      "friction direction), so it cannot confirm the paper; largest "
                      "noise-free spread over omega at one amplitude")
    p5 = pts[pts["point"] == 5].iloc[0]
    v5 = float(p5["first_contact_fz_n"])
    lo, hi, txt = _band(bands, "point_first_contact_fz_n")
    t.number("point 5 first-contact fz (N)", paper_value=115.0, our_value=v5, unit="N",
             tol=0.15, our_decimals=1, ours=f"{v5:.1f} N (band {lo:.1f}-{hi:.1f} N)",
             reason=f"depends on h_t (ours {strategy.h_t_m / _MM:g} mm, paper's not given) "
                    f"and the surface height at the point; sensed, {txt} N")
    t.restated("point 5 search time (s)", kind="model", paper="0.172 s",
               ours=f"{float(p5['search_time_s']):.3f} s", paper_value=0.172,
               our_value=float(p5["search_time_s"]), unit="s",
               reason="point 5 is placed at (A, B), the direction the table first moves, "
                      "so that a time like 0.172 s is reachable: a modelling choice (Fig 4.6 "
                      "is lost); 25 Hz samples quantise the time to 0.04 s")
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
                    "(stop delay carries the peg out of the mouth) add search time; "
                    f"reading step9_return = {strategy.step9_return}"
                    + _readings_note(readings, "points_engaged", "d"))
    _strategy_rows(t, abl, summ, sens, readings, conv)
    _compliance_rows(t, strategy, comp, press, pts, abl, fzs)
    return t.frame(with_settings=with_settings)


def _readings_note(readings: pd.DataFrame | None, col: str, fmt: str) -> str:
    if readings is None or not len(readings):
        return ""
    parts = [f"{r['step9_return']}/zero {r['zero_force_n']:g} N: {format(r[col], fmt)}"
             for _, r in readings.iterrows()]
    agree = [f"{r['step9_return']}/{r['zero_force_n']:g} N" for _, r in readings.iterrows()
             if r["agrees_with_paper"]]
    return ("; by reading (readings.csv): " + "; ".join(parts) + "; readings that agree "
            "with the paper (8/8 below the predicted time, vertical force below 280 N): "
            + (", ".join(agree) if agree else "none"))


def _conv_note(conv: pd.DataFrame | None) -> str:
    if conv is None or not len(conv):
        return ""
    return "; by physics step (convergence.csv): " + "; ".join(
        f"{r['max_step_ms']:g} ms: {r['success_rate']:.3f}" for _, r in conv.iterrows())


def _strategy_rows(t: ClaimsTable, abl: pd.DataFrame, summ: dict, sens: pd.DataFrame,
                   readings: pd.DataFrame | None = None,
                   conv: pd.DataFrame | None = None) -> None:
    full = abl[abl["variant"] == "full"].iloc[0]
    noh2 = abl[abl["variant"] == "no_h2_check"].iloc[0]
    nomu = abl[abl["variant"] == "no_move_up"].iloc[0]
    t.qualitative(
        "strategy removes Problem 1 (false detection); success rate without / with h2 check",
        verdict="holds" if full["success_rate"] > noh2["success_rate"] + 0.1 else "contradicted",
        paper="solved", ours=f"{noh2['success_rate']:.3f} / {full['success_rate']:.3f}",
        reason=f"holds if the h2 check raises the success rate by > 0.1; no-h2 false "
               f"insertions {noh2['false_insert']:.3f} of trials; but with the chamfer "
               f"modelled the check also rejects true detections (peg in the mouth, the "
               f"h2 move-down meets the cone and reads > 5 N): "
               f"{full.get('true_stops_rejected_per_trial', math.nan):.2f} per trial, "
               f"against {full['lost_contact_outside_per_trial'] + full['overshoots_per_trial']:.2f} "
               f"wrong stops; without move-up and h2 check ('neither') "
               f"{abl[abl['variant'] == 'neither'].iloc[0]['success_rate']:.3f}")
    pf_ok = nomu["peak_force_n_mean"] > full["peak_force_n_mean"]
    dl_ok = nomu["max_lateral_deflection_mm_mean"] > full["max_lateral_deflection_mm_mean"]
    t.qualitative(
        "strategy removes Problem 2 (force, deflection); mean peak force and lateral "
        "deflection without / with move-up",
        verdict="holds" if pf_ok and dl_ok else ("partly" if pf_ok or dl_ok else "contradicted"),
        paper="solved",
        ours=f"{nomu['peak_force_n_mean']:.0f} / {full['peak_force_n_mean']:.0f} N, "
             f"{nomu['max_lateral_deflection_mm_mean']:.2f} / "
             f"{full['max_lateral_deflection_mm_mean']:.2f} mm",
        reason=f"holds if the move-up lowers both the trials' mean peak force and mean "
               f"largest lateral deflection (the largest values are capped by the robot's "
               f"500 N force limit: {nomu['peak_force_n_max']:.0f} / "
               f"{full['peak_force_n_max']:.0f} N); the depth limit clamps the h2 "
               f"move-downs; a crash is never counted as engaged. Without move-up: "
               f"engaged {nomu['success_rate']:.3f}, shutdowns {nomu['shutdown']:.3f} "
               f"(force limit {nomu.get('shutdown_force_limit', 0):.3f}, 280 N held "
               f"{nomu.get('shutdown_force_hold', 0):.3f}), timeouts {nomu['timeout']:.3f}, "
               f"depth-limited targets per trial {nomu.get('depth_limited_per_trial', 0):.2f}; "
               f"with move-up shutdowns {full['shutdown']:.3f}")
    t.number(
        "engagement always succeeds within the calculated sweep time (ch. 5)", paper_value=1.0,
        our_value=summ["fraction_search_below_predicted"], unit="", tol=0.02, our_decimals=3,
        reason=f"Monte Carlo n = {summ['n_trials']}: success {summ['success_rate']:.3f} "
        f"[{summ['success_ci95_lo']:.3f}, {summ['success_ci95_hi']:.3f}], search time mean "
        f"{summ['search_time_s_mean']:.2f} s, P95 {summ['search_time_s_p95']:.2f} s; outcomes "
        f"false insertion {summ['false_insert']:.3f}, shutdown {summ['shutdown']:.3f}, timeout "
        f"{summ['timeout']:.3f} (overshoots per trial {summ['overshoots_per_trial']:.2f}, "
        f"zero-force stops outside the mouth {summ['lost_contact_outside_per_trial']:.2f}); "
        f"success rate by setting: "
        + sensitivity_note(sens, "success_rate", ".3f")
        + _readings_note(readings, "success_rate", ".3f") + _conv_note(conv),
        setting=_trials(summ))
    pk = summ.get("peak_search_fz_n_max", summ["peak_force_n_max"])
    t.qualitative(
        "vertical force stays below 280 N during the search (ch. 5)",
        verdict="holds" if pk <= 280.0 else "contradicted", paper="280 N", ours=f"{pk:.1f} N",
        paper_value=280.0, our_value=pk, unit="N", setting=_trials(summ),
        reason="largest true vertical force f_z before Step 10 over all Monte Carlo "
               f"trials (largest |f| including the insertion: "
               f"{summ['peak_force_n_max']:.0f} N); largest |f| by setting: "
               + sensitivity_note(sens, "peak_force_n_max", ".0f")
               + _readings_note(readings, "peak_search_fz_n_max", ".0f"))


def _compliance_rows(t: ClaimsTable, strategy, comp: dict, press: dict | None,
                     pts: pd.DataFrame, abl: pd.DataFrame, fzs: float) -> None:
    """Eq 4.3's compliance (effective from press tests vs the mount's c33) and what
    the move-up does with each; the engagement rule against the old circle rule."""
    c_eff = press["compliance_m_per_n"] if press else math.nan
    t.restated("compliance in Eq 4.3 (m/N): effective (press test) vs mount c33 (cvxpy)",
               kind="input", paper=f"{0.1e-3 / 42:.4g} (0.1 mm / 42 N)",
               ours=f"{strategy.c33_m_per_n:.4g} used; effective {c_eff:.4g}, mount c33 "
                    f"{comp['estimate'].c33_m_per_n:.4g}",
               paper_value=0.1e-3 / 42, our_value=strategy.c33_m_per_n, unit="m/N",
               reason=f"press tests into the flat surface give the series compliance "
                      f"(mount + contact); mount c33 identified from a calibration record, "
                      f"true {comp['c33_true']:.4g}, whole-matrix scaled error "
                      f"{comp['error']:.3%}")
    lift = float(pts["fz_after_lift_n"].max())
    full = abl[abl["variant"] == "full"].iloc[0]
    alt = abl[abl["variant"] == "full_mount_c33"]
    alt_txt = ""
    if len(alt):
        a = alt.iloc[0]
        alt_txt = (f"; with the mount c33 instead: force after the lift up to "
                   f"{a['points_fz_after_lift_n_max']:.1f} N at the 8 points, Monte Carlo "
                   f"success {a['success_rate']:.3f} [{a['success_ci95_lo']:.3f}, "
                   f"{a['success_ci95_hi']:.3f}] vs {full['success_rate']:.3f} "
                   f"[{full['success_ci95_lo']:.3f}, {full['success_ci95_hi']:.3f}] "
                   f"(n = {int(a['n_trials'])}, same seeds)")
    t.qualitative("after the Step-4 move-up (Eq 4.3) the force is below the safe value F_z,s",
                  verdict="holds" if lift < fzs else "contradicted",
                  paper="below F_z,s", ours=f"max {lift:.1f} N at the 8 points",
                  paper_value=fzs, our_value=lift, unit="N",
                  reason=f"holds if the largest sensed f_z when the table starts after a lift "
                         f"is below F_z,s = {fzs:.1f} N, with the effective compliance"
                         + alt_txt)
    agree = full.get("circle_rule_agreement", math.nan)
    t.restated("engagement judged by the peg entering the bore (old rule: |e| <= w + c)",
               kind="model", paper="chamfer guides the peg in within w + c",
               ours=f"entry rule and circle rule agree on {agree:.3f} of committed trials",
               our_value=agree, unit="",
               reason=f"the insertion is simulated against the chamfer cone and bore; circle "
                      f"rule success rate {full.get('circle_rule_success_rate', math.nan):.3f} "
                      f"vs entry {full['success_rate']:.3f} (full strategy, ablation runs)")
