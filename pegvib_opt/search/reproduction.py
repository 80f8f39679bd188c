"""The chapter-3 reproduction table: each number or statement of paper Section 3.6 beside
ours, through :class:`pegvib_opt.claims.ClaimsTable` (one column layout for every
chapter). Inputs are the study's results as explicit arguments (tables and maps), so
the table can be rebuilt and tested without rerunning the study.

Rules used: ``paper_precision`` for quoted numbers; ``qualitative`` (holds / partly /
contradicted) for ranges and statements, with the number we find in ``our_value``
where there is one; ``reference`` for our number where the paper states none.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..claims import ClaimsTable, verdict_paper_precision, with_sensitivity
from ..geometry import Chamfer, PegHole
from .analysis import (
    RobustKStudy,
    TieSet,
    best_point,
    best_theta_at_best_k,
    mirror_symmetry,
    near_optimal_k,
    nearest_repeat,
    tie_set,
    tie_sets_by_side,
)
from .vibration import frequency_limits

__all__ = ["KThetaMap", "read_table", "reproduction_table"]


@dataclass(frozen=True)
class KThetaMap:
    """A sweep-time map: ``times[i, j]`` (s, ``inf`` = not covered) at ``k[i]``,
    ``theta_deg[j]``."""

    k: np.ndarray
    theta_deg: np.ndarray
    times: np.ndarray


_FLAG_OF = {"covered": "sweep_time_s", "repeats": "repeat_time_s"}


def read_table(path) -> pd.DataFrame:
    """Read a CSV of the frequency-ratio study back with ``inf`` where a time was not
    reached: in the CSVs such a cell is empty and a boolean flag column says why
    (``covered`` for ``sweep_time_s``, ``repeats`` for ``repeat_time_s``,
    ``<q>_covered`` for ``<q>_s``); the Python API and :func:`reproduction_table` use
    ``inf``."""
    df = pd.read_csv(path)
    for flag in df.columns:
        col = _FLAG_OF.get(flag) or (f"{flag[:-len('_covered')]}_s"
                                     if flag.endswith("_covered") else None)
        if col in df.columns and df[flag].dtype == bool:
            df[col] = df[col].astype(float).where(df[flag], np.inf)
    return df


def _fmt(x: float, unit: str = "", nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "not covered"
    return f"{x:.{nd}f}{(' ' + unit) if unit else ''}"


def _step(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(f"{a[1] - a[0]:.6g}") if a.size > 1 else math.nan


def _grid(label: str, m: KThetaMap) -> str:
    """The numerical setting a map's rows rest on: its grid steps, in words."""
    return f"{label} grid Δk = {_step(m.k):g}, Δθ = {_step(m.theta_deg):g}°"


def _holds(ok: bool) -> str:
    return "holds" if ok else "contradicted"


def _inputs_rows(t: ClaimsTable, parts: PegHole, examples: pd.DataFrame) -> None:
    tol = parts.tolerance_box()
    d_t1 = parts.tolerance_circle_diameter_m * 1e3
    t.number("Table 3.1: T1 diameter 2(2.2 + 0.05)", paper_value=4.5, our_value=d_t1,
             unit="mm", decimals=1, reason="direct from Table 3.1")
    t.number("T2 inscribed square Tx = Ty = 3.18 mm", paper_value=3.18,
             our_value=tol.tx_m * 1e3, unit="mm", decimals=2,
             reason="4.5/√2 = 3.1820 (paper rounds)")
    ex1 = examples[examples.example == "example1"].iloc[0]
    t.number("Example 1 amplitudes A = B (Eq 3.3, U = 5.59 mm)", paper_value=4.0,
             our_value=float(ex1.a_mm), unit="mm", decimals=0,
             reason="5.59 − 3.182/2; the paper rounds Tx to 3.18 first")
    lim = frequency_limits(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer=Chamfer.from_angle(math.radians(45)), peg_hole=parts)
    t.number("Eq 3.7 delay limit (t_d 0.19 s, A = B = 4 mm, k 1.1)", paper="≈ 4 rad/s",
             paper_value=4.0, our_value=lim.delay_rad_s, unit="rad/s", decimals=0,
             our_decimals=3, reason="closed form")
    t.number("Eq 3.9 chamfer-escape limit (v_i 50 mm/s, α 45°)", paper_value=8.4,
             our_value=lim.chamfer_rad_s, unit="rad/s", decimals=1, our_decimals=3,
             reason="closed form")


def _example1_row(t: ClaimsTable, examples: pd.DataFrame, reading_label: str) -> None:
    e1 = examples[(examples.example == "example1")]
    default = e1[(e1.criterion == "paper") & (e1.reading == reading_label)].iloc[0]
    others = "; ".join(f"{r.reading}: {_fmt(r.sweep_time_s, 's', 2)}"
                       for r in e1[e1.criterion == "paper"].itertuples()
                       if r.reading != reading_label)
    cov = "; ".join(f"coverage {r.reading}: {_fmt(r.sweep_time_s, 's', 2)} "
                    f"[{_fmt(r.time_lower_s, '', 2)}, {_fmt(r.time_upper_s, '', 2)}]"
                    for r in e1[e1.criterion == "coverage"].itertuples())
    t_def = float(default.sweep_time_s)
    t.number(
        "Example 1 sweep time (ω 4 rad/s, k 1.1, θ 0)", paper_value=4.71, our_value=t_def,
        unit="s", decimals=2,
        ours=f"{_fmt(t_def, 's', 2)} ({reading_label}); other readings {others}; {cov}",
        reason="every reading of Section 3.5 we could defend gives a later time; 4.71 s = "
               "6π/ω is the crossing of the centre line x = 0 at ωt = 6π, so the paper's "
               "lines or boundary values must differ from ours in a way the text does not "
               "specify")


def _fig3_8_rows(t: ClaimsTable, m: KThetaMap) -> None:
    setting = _grid("Fig 3.8", m)
    unc = float(np.mean(np.isinf(m.times)))
    t.qualitative("Fig 3.8: 60 s plateau means 'not covered in 60 s'", paper="plateau at 60 s",
                  ours=f"{unc:.1%} of the map not covered within t_max (reported as such, "
                       "not as 60 s)",
                  verdict=_holds(unc > 0), our_value=unc, unit="fraction of cells",
                  setting=setting,
                  reason="uncovered cells exist (k = 1 among them); kept distinct from times")
    sk, st = mirror_symmetry(m.k, m.theta_deg, m.times)
    t.qualitative("Fig 3.8 map about symmetric in k about 1 and in θ about 90°",
                  paper="approximately symmetric",
                  ours=f"mirror agreement within 10 %: k→2−k {sk:.0%}, θ→180°−θ {st:.0%} "
                       "of cells",
                  verdict="partly" if min(sk, st) < 0.8 else "holds",
                  our_value=min(sk, st), unit="fraction of cells", setting=setting,
                  reason="θ → 180° − θ is the time-reversed, mirrored path, so only "
                         "approximate symmetry is expected; k → 2 − k has no exact symmetry "
                         "either")
    ts = tie_set(m.k, m.theta_deg, m.times)
    if ts is not None:
        t.restated("Fig 3.8 best points of the wide map (tie set)", kind="reference",
                   paper="(not stated)",
                   ours=f"{ts.describe()}; the paper's choice k = 1.1, θ = 0° "
                        f"{'is' if ts.contains(1.1, 0.0) else 'is not'} among them",
                   our_value=ts.time_s, unit="s", setting=setting,
                   reason="the paper states no number for this; every point at the "
                          "minimum is listed, since the criterion's times are quantised")


_RANGES = {"lt": (0.805, 0.82), "gt": (1.18, 1.195)}
_TIE_WORDS = ("judged on the tie set (every grid point at the minimum), not on one "
              "arbitrary best")


def _range_verdict(sides: Mapping[str, TieSet], keys) -> tuple[str, list[str]]:
    """holds: every tied best of every side lies in the paper's range for that side;
    partly: some side's tie set meets its range; contradicted: none does."""
    parts, inside, meet = [], 0, 0
    for key in keys:
        ts = sides[key]
        lo, hi = _RANGES[key]
        share = ts.share_in_k_range(lo, hi)
        inside += share == 1.0
        meet += share > 0.0
        parts.append(f"k {'<' if key == 'lt' else '>'} 1: {ts.describe()}; "
                     f"{share:.0%} of them in {lo:g}–{hi:g}")
    verdict = ("holds" if inside == len(keys) else "partly" if meet else "contradicted")
    return verdict, parts


def _best_k_rows(t: ClaimsTable, maps: Mapping[str, KThetaMap], cov_rel_tol: float) -> None:
    for name, paper_range in (("fig3_9", "0.805–0.82 or 1.18–1.195"),
                              ("fig3_10", "1.18–1.195")):
        m = maps.get(name)
        if m is None or best_point(m.k, m.theta_deg, m.times) is None:
            continue
        sides = tie_sets_by_side(m.k, m.theta_deg, m.times)
        keys = [key for key in ("lt", "gt") if key in sides]
        verdict, parts = _range_verdict(sides, keys)
        lo_k, hi_k = near_optimal_k(m.k, m.times)
        t.qualitative(f"Fig {name[3:].replace('_', '.')}: best k", paper=paper_range,
                      ours="; ".join(parts) + f"; k within 2 % of best: {lo_k:.3f}–{hi_k:.3f}",
                      verdict=verdict,
                      our_value=float(sides["gt"].k[0]) if "gt" in sides else None,
                      setting=_grid(f"Fig {name[3:].replace('_', '.')}", m),
                      reason="best over the map's (k, θ) grid with the paper criterion, "
                             + _TIE_WORDS)
    m = maps.get("fig3_10")
    ts = None if m is None else tie_set(m.k, m.theta_deg, m.times)
    if ts is not None:
        th0 = float(m.theta_deg[0])
        at0 = np.abs(ts.theta_deg - th0) <= 1e-9
        k0 = ts.k[at0]
        first, _ = best_theta_at_best_k(m.k, m.theta_deg, m.times)
        ours = (f"{ts.describe()}; {int(at0.sum())} of them at θ = {th0:g}°"
                + (f" (k {k0.min():.3f}–{k0.max():.3f})" if at0.any() else "")
                + f"; the first in grid order, k = {first.k:.3f}, has θ = {first.theta_deg:g}°")
        t.qualitative("Fig 3.10: θ = 0 gives the smallest sweep time at the best k",
                      paper="θ = 0", ours=ours, verdict=_holds(bool(at0.any())),
                      paper_value=0.0, our_value=float(k0.min()) if at0.any() else None,
                      unit="", setting=_grid("Fig 3.10", m), reason="same map; " + _TIE_WORDS + ": θ = 0 holds when some "
                                      "tied best has θ = 0 (our_value: its smallest k)")
    m = maps.get("fig3_10_coverage")
    ts = None if m is None else tie_set(m.k, m.theta_deg, m.times, rel_tol=cov_rel_tol)
    if ts is not None:
        lo_k, hi_k = near_optimal_k(m.k, m.times)
        verdict, parts = _range_verdict({"gt": ts}, ["gt"])
        t.qualitative(
            "Fig 3.10 region under the exact criterion (99.9 % of U covered): best k",
            paper="1.18–1.195",
            ours=parts[0].split(": ", 1)[1] + f"; k within 2 % of best: {lo_k:.3f}–{hi_k:.3f}",
            verdict=verdict, our_value=float(ts.k[0]),
            setting=_grid("Fig 3.10 coverage", m),
            reason="same k range as Fig 3.10 with our exact coverage criterion instead of "
                   f"Section 3.5's; its map values are estimates, so ties are taken within "
                   f"{cov_rel_tol:g} of the minimum; " + _TIE_WORDS)


def _example2_row(t: ClaimsTable, maps: Mapping[str, KThetaMap]) -> None:
    m = maps.get("fig3_11")
    if m is None or best_point(m.k, m.theta_deg, m.times) is None:
        return
    sides = tie_sets_by_side(m.k, m.theta_deg, m.times)
    parts = [f"k {'<' if key == 'lt' else '>'} 1: {sides[key].describe()}"
             for key in ("lt", "gt") if key in sides]
    w2 = near_optimal_k(m.k, m.times)
    m1 = maps.get("fig3_9")
    w1 = near_optimal_k(m1.k, m1.times) if m1 is not None else (math.nan, math.nan)
    wider = (w2[1] - w2[0]) > (w1[1] - w1[0])
    near = any(bool(np.any(np.abs(sides[key].k - v) <= 0.01))
               for key, v in (("lt", 0.81), ("gt", 1.19)) if key in sides)
    t.qualitative(
        "Example 2 (U = 4.59 mm): optimum k about 0.810 and 1.19, wider best range",
        paper="0.810 and 1.19; range wider than Example 1",
        ours="; ".join(parts) + f"; 2 % range {w2[0]:.3f}–{w2[1]:.3f} vs Example 1 "
             f"{w1[0]:.3f}–{w1[1]:.3f}",
        verdict=_holds(wider and near), paper_value=1.19,
        our_value=float(sides["gt"].k[0]) if "gt" in sides else None,
        setting=_grid("Fig 3.11", m) + (f"; {_grid('Fig 3.9', m1)}" if m1 is not None else ""),
        reason="same k range and grid as the Fig 3.9 analogue; 'about' = some tied best "
               "within 0.01 of 0.810 or 1.19; " + _TIE_WORDS)


def _robust_row(t: ClaimsTable, robust: RobustKStudy) -> None:
    rk = robust.in_range
    tied = rk.k_values[rk.regret <= rk.worst_regret_minimax * (1 + 1e-9)]
    verdicts = {verdict_paper_precision(1.1, 1, float(x)) for x in tied}
    t.number("Fig 3.12: robust k when the ratio is unknown", paper="≈ 1.1", paper_value=1.1,
             our_value=rk.k_minimax, unit="", decimals=1,
             ours=f"minimax regret k = {rk.k_minimax:.3f} (worst regret "
                  f"{rk.worst_regret_minimax:.2f}; {tied.size} k tied at it, "
                  f"{tied.min():.3f}–{tied.max():.3f}"
                  + ("" if len(verdicts) == 1 else ", not all judged alike")
                  + f"); mean regret k = {rk.k_mean:.3f}; "
                  f"regret at k = 1.1: {robust.regret_at(1.1):.2f}",
             setting=f"ratio-study k grid Δk = {_step(robust.overall.k_values):g}",
             reason="criterion: minimise over k the worst ratio t(k, ρ)/t*(ρ) over the "
                    "configured ratios, θ = 0, k in robust_k_range")


def _paths_rows(t: ClaimsTable, paths: pd.DataFrame) -> None:
    k1 = paths[np.isclose(paths.k, 1.0)]
    if len(k1):
        covered = bool(k1.covered.iloc[0])
        t.qualitative("Fig 3.13(a): k = 1 gives a straight line (never covers)",
                      paper="straight line",
                      ours="not covered within t_max" if not covered else "covered",
                      verdict=_holds(not covered), reason="θ = 0, A = B: x = y for all t")
    # k = 1 is the straight line of (a); it "repeats" trivially and is not a pattern
    rep = paths[np.isfinite(paths.repeat_time_s) & ~np.isclose(paths.k, 1.0)]
    listed = ", ".join(f"k = {r.k:g}: {r.repeat_time_s:.2f} s" for r in rep.itertuples())
    for fig, target in (("e", 2.92), ("f", 1.58)):
        near = nearest_repeat(rep.k, rep.repeat_time_s, target)
        if near is not None:
            k_near, nearest = near
            ours = f"nearest: k = {k_near:g} repeats after {nearest:.3f} s ({listed})"
        else:
            nearest, ours = math.inf, "no configured k repeats"
        t.number(f"Fig 3.13({fig}): pattern repeats after {target} s", paper=f"{target} s",
                 paper_value=target, our_value=nearest, unit="s", decimals=2, ours=ours,
                 reason="a path with k = p/q repeats after 2πq/ω (A = B = 4 mm, ω = 4 "
                        "rad/s); the figure's k values are lost, so the comparison is with "
                        "the nearest configured k in [paths]")


def reproduction_table(
    *,
    parts: PegHole,
    reading_label: str,
    examples: pd.DataFrame,
    maps: Mapping[str, KThetaMap],
    robust: RobustKStudy | None = None,
    paths: pd.DataFrame | None = None,
    coverage_tie_rel_tol: float = 0.01,
    finer_maps: Mapping[str, KThetaMap] | None = None,
    finer_robust: RobustKStudy | None = None,
) -> pd.DataFrame:
    """The reproduction table (:data:`pegvib_opt.claims.COLUMNS`).

    ``examples``: the study's ``examples`` table (columns example, criterion, reading,
    a_mm, sweep_time_s, time_lower_s, time_upper_s); ``maps``: the k-θ maps by name
    (``fig3_8`` … ``fig3_11``, ``fig3_10_coverage``; absent ones skip their rows);
    ``robust``: the Fig 3.12 robust-k study; ``paths``: the Fig 3.13 table (k,
    repeat_time_s, covered). ``reading_label`` names the default reading of Section 3.5.
    Rows about a best k or θ judge the paper's claim on the tie set of the map (every
    grid point at its minimum: exact ties of the quantised paper criterion; within
    ``coverage_tie_rel_tol`` of the minimum for the coverage map, whose values are
    estimates).

    ``finer_maps`` / ``finer_robust``: the same maps and robust-k study at the next finer
    grid (half the steps); with them the ``sensitivity`` column of every row that rests on
    a grid holds both values and a verdict that changes reads ``unstable``
    (:func:`pegvib_opt.claims.with_sensitivity`).
    """
    table = _table(parts=parts, reading_label=reading_label, examples=examples, maps=maps,
                   robust=robust, paths=paths, cov_rel_tol=coverage_tie_rel_tol)
    if finer_maps is None and finer_robust is None:
        return table[[c for c in table.columns if c != "_setting"]]
    finer = _table(parts=parts, reading_label=reading_label, examples=examples,
                   maps={**maps, **(finer_maps or {})}, robust=finer_robust or robust,
                   paths=paths, cov_rel_tol=coverage_tie_rel_tol)
    return with_sensitivity(table, finer)


def _table(*, parts, reading_label, examples, maps, robust, paths,
           cov_rel_tol) -> pd.DataFrame:
    t = ClaimsTable()
    _inputs_rows(t, parts, examples)
    _example1_row(t, examples, reading_label)
    if "fig3_8" in maps:
        _fig3_8_rows(t, maps["fig3_8"])
    _best_k_rows(t, maps, cov_rel_tol)
    _example2_row(t, maps)
    if robust is not None:
        _robust_row(t, robust)
    if paths is not None:
        _paths_rows(t, paths)
    return t.frame(with_settings=True)
