"""Reproduction rows of the strategies study (:mod:`pegvib_opt.claims`): the paper's
Eq 3.7 / 3.9 frequency limits from the generalised speed limits, its ω = 4 rad/s
against the stop-delay limit, Example 1's sweep time against exact coverage, and
whether its k = 1.1 Lissajous sweep is efficient next to the best tuned pattern of
each limit set. A pure function of the comparison table and the paper case."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from ..claims import ClaimsTable
from ..geometry import PegHole
from ..search.vibration import frequency_limits

__all__ = ["strategy_claims"]


def strategy_claims(parts: PegHole, limit_names: Iterable[str], comparison: pd.DataFrame,
                    paper_row: Mapping[str, Any], paper_limits, paper_report, *,
                    main_ratio: float, target_fraction: float) -> pd.DataFrame:
    """The claims table (ClaimsTable frame). ``comparison`` is the study's comparison
    table (one row per limit set × ratio × family, plus the paper choice);
    ``paper_row`` the paper choice's row, ``paper_limits`` its
    :class:`~pegvib_opt.paths.RobotLimits` and ``paper_report`` their report on its path;
    ``main_ratio`` the U/T of the best-pattern claims, ``target_fraction`` the coverage
    fraction q of the Example 1 claim."""
    ct = ClaimsTable()
    lim = paper_limits
    norm = math.hypot(4e-3, 1.1 * 4e-3)
    ref = frequency_limits(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=lim.stop_delay_s,
                           insertion_speed_m_s=lim.insertion_speed_m_s,
                           chamfer=lim.chamfer, peg_hole=parts)
    ct.number("Eq 3.7 delay limit from the generalised D/t_d (A = B = 4 mm, k 1.1)",
              paper_value=4.0, our_value=lim.delay_speed_limit_m_s / norm, unit="rad/s",
              decimals=0, reason=f"D/t_d = {lim.delay_speed_limit_m_s * 1e3:.2f} mm/s over "
              f"√(A²+(kB)²); Eq 3.7 itself gives {ref.delay_rad_s:.4f} rad/s")
    ct.number("Eq 3.9 chamfer-escape limit from v_i tan α (v_i 50 mm/s, α 45°)",
              paper_value=8.4, our_value=lim.chamfer_speed_limit_m_s / norm, unit="rad/s",
              decimals=1, reason=f"Eq 3.9 itself gives {ref.chamfer_rad_s:.4f} rad/s")
    rep = paper_report
    ok = rep.stop_travel_m <= lim.capture_diameter_m
    ct.qualitative("ω = 4 rad/s respects the stop-delay limit (paper: 'Eq 3.7 gives about 4')",
                   verdict="holds" if ok else "contradicted",
                   paper="ω = 4 rad/s chosen", ours=f"largest travel in any {lim.stop_delay_s:g} s "
                   f"window {rep.stop_travel_m * 1e3:.3f} mm vs D = "
                   f"{lim.capture_diameter_m * 1e3:.2f} mm",
                   reason="Eq 3.7' (windowed arc length) holds; the constant-speed form "
                   f"ω√(A²+(kB)²) t_d = {rep.peak_speed_m_s * lim.stop_delay_s * 1e3:.3f} mm "
                   "exceeds D by 0.4 %, as the paper's 'about 4' suggests",
                   our_value=rep.stop_travel_m * 1e3, unit="mm")
    pr = paper_row
    ct.number("Example 1 sweep time (ω 4, k 1.1, θ 0) vs exact time to cover "
              f"{target_fraction:g} of U", paper_value=4.71, our_value=pr["coverage_s"],
              unit="s", decimals=2, our_decimals=2,
              reason=f"bracket [{pr['coverage_lower_s']:.2f}, {pr['coverage_upper_s']:.2f}] s; "
              f"P95 engagement {pr['p95_s']:.2f} s; the paper's 4.71 s is Section 3.5's "
              "line-crossing proxy, not coverage")
    for limits in limit_names:
        _claim_best(ct, comparison, pr, limits, main_ratio)
    return ct.frame()


def _claim_best(ct: ClaimsTable, df: pd.DataFrame, pr: Mapping[str, Any], limits: str,
                main_ratio: float) -> None:
    """Is the paper's k = 1.1 sweep an efficient pattern next to the best of each family
    under ``limits``? Judged on P95 of the first-hit field and, where the bench ran, on
    bench success too."""
    main = df[(df.case == "optimised") & (df.ratio_u_over_t == main_ratio)
              & (df.limits == limits)]
    main = main[np.isfinite(pd.to_numeric(main.get("p95_s"), errors="coerce"))]
    if not len(main):
        return
    best = main.loc[main["p95_s"].astype(float).idxmin()]
    factor = pr["p95_s"] / float(best["p95_s"])
    bs = float(best.get("bench_success", math.nan))
    ps = float(pr.get("bench_success", math.nan))
    bench_txt = ""
    verdict = "holds" if factor <= 1.1 else "partly" if factor <= 1.5 else "contradicted"
    if math.isfinite(bs) and math.isfinite(ps):
        bench_txt = (f"; bench success {best['family']} {bs:.1%} vs paper's sweep {ps:.1%} "
                     f"(its own limits, {pr['limits']})")
        if bs < ps - 0.02 and verdict == "contradicted":
            verdict = "partly"
    paper_legal = limits == pr["limits"] or not str(pr.get("note", ""))
    ct.qualitative(f"A Lissajous sweep with k = 1.1 is an efficient search pattern ({limits})",
                   verdict=verdict, paper="k = 1.1 (the paper uses no other pattern)",
                   ours=f"P95 {pr['p95_s']:.2f} s vs best {best['family']} "
                   f"{float(best['p95_s']):.2f} s ({factor:.2f}×), lower bound "
                   f"{float(best['lb_p95_s']):.2f} s{bench_txt}",
                   reason="exact first-hit field, offsets uniform over U, every family held to "
                   f"the same limits ({limits}); 'partly' where the faster pattern loses on the "
                   "bench (constant speed at the Eq 3.7 limit overshoots T1 on most detections)"
                   + ("" if paper_legal else "; the paper's ω = 4 rad/s itself breaks this "
                      "limit set, the comparison is with its own"),
                   our_value=factor, unit="×")
