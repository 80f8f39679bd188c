"""The bench section of ``make study-strategies`` (private to the workflow): each
family's best path at the main ratio, and the paper's own Lissajous sweep, on the
chapter-4 bench (force-based strategy unchanged), ≥ 1,000 seeded trials per path, side
by side with the chapter-3 prediction for the same offsets."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from .._figures import legend_outside, new_figure, save_figure
from .._tables import write_csv
from ..paths.capture import CaptureRule, capture_times
from ..paths.lissajous import LissajousTrajectory
from .bench import bench_trials, predicted_times, summarise_bench
from .evaluate import OffsetModel
from .plots import family_color, finish_log_time_axis, plot_time_cdf
from .tables import csv_ready

_CHUNK = 50
_AGREE = 0.10


def _limit_list(ctx) -> list[tuple[str, int]]:
    return ctx.bench_runs  # the settings check the names and counts


def _why(pred_med, pred_p95, s, recs) -> str:
    over = int(sum(r["n_overshoots"] for r in recs))
    fails = s.n_trials - s.n_success
    parts = []
    if over:
        parts.append(f"{over} overshoots (the table carried the peg out of T1 during the stop "
                     "delay, the search resumed)")
    if fails:
        outs: dict[str, int] = {}
        for r in recs:
            if not r["success"]:
                outs[r["outcome"]] = outs.get(r["outcome"], 0) + 1
        parts.append(f"{fails} failed trials ("
                     + ", ".join(f"{v} {k}" for k, v in sorted(outs.items())) + "; a timeout "
                     "is an offset not found again after an overshoot before the bench's "
                     "t_max, a shutdown the force strategy's stop); bench figures are over the "
                     "successful trials only")
    if math.isfinite(pred_med) and s.median_s < pred_med:
        parts.append("detection at the T1 circle, which contains the T2 box, comes first")
    parts.append("detection waits for the next sensor sample")
    return "; ".join(parts)


def section_bench(ctx, df: pd.DataFrame, bests: dict, paper: dict) -> tuple[pd.DataFrame, Any]:
    """The chapter-4 bench Monte Carlo of every best path and the paper's choice: plan
    the chunks (common random offsets and seeds per path), run them in parallel, then
    one trials table and one summary row per path against the predicted times; written
    to ``bench_trials`` / ``bench_summary`` and merged into the comparison ``df``. Long
    because the plan, the parallel run and the per-path summary share the chunk
    bookkeeping (``plan``, ``keys``); a split would have to pass it between pieces."""
    from joblib import Parallel, delayed

    seed = ctx.bench_seed
    t_max = ctx.bench_t_max_s
    unc = ctx.scene(ctx.main_ratio, next(iter(ctx.limits))).uncertainty
    jobs, keys = [], []
    plan = []
    for limits, n in _limit_list(ctx):
        lim = ctx.limits[limits]
        bench_kw = {"peg_hole": ctx.parts, "stop_delay_s": lim.stop_delay_s,
                    "sample_rate_hz": lim.sensor_rate_hz}
        cases = [(fam, "optimised", bests[(limits, ctx.main_ratio, fam)]["path"], n)
                 for fam in ctx.families]
        if paper["row"]["limits"] == limits:
            cases.append(("lissajous", "paper choice", paper["path"],
                          ctx.bench_paper_n_trials))
        for fam, case, path, m in cases:
            if path is None:
                continue
            # the same offsets and seeds for every path (common random numbers)
            offsets = OffsetModel().sample(unc, m, np.random.default_rng(seed))
            seeds = seed * 1_000_003 + np.arange(m)
            plan.append((limits, fam, case, path, offsets))
            for s in range(0, m, _CHUNK):
                keys.append(len(plan) - 1)
                jobs.append(delayed(bench_trials)(path, offsets[s:s + _CHUNK],
                                                  seeds[s:s + _CHUNK], bench_kw=bench_kw,
                                                  t_max_s=t_max))
    res = Parallel(n_jobs=ctx.bench_n_jobs, backend="loky")(jobs)
    per_case: dict[int, list] = {}
    for k, chunk in zip(keys, res, strict=True):
        per_case.setdefault(k, []).extend(chunk)
    trial_frames, summaries = [], []
    tol = ctx.tol
    for i, (limits, fam, case, path, offsets) in enumerate(plan):
        recs = per_case.get(i, [])
        tb, tc = predicted_times(path, offsets, half_box_m=(tol.tx_m / 2, tol.ty_m / 2),
                                 capture_radius_m=ctx.parts.tolerance_circle_diameter_m / 2,
                                 t_max_s=t_max)
        tr = pd.DataFrame(recs)
        tr.insert(0, "limits", limits)
        tr.insert(1, "ratio_u_over_t", ctx.main_ratio)
        tr.insert(2, "family", fam)
        tr.insert(3, "case", case)
        tr["predicted_box_s"] = tb
        tr["predicted_circle_s"] = tc
        # the one stop rule of the bench and the field (paths.capture.CaptureRule:
        # detection on T1 at the sensor samples, stop t_d later, captured iff in T1,
        # search resumed after a failed stop), per trial offset
        lim = ctx.limits[limits]
        src = path.path if isinstance(path, LissajousTrajectory) else path
        ct = capture_times(src, offsets, CaptureRule.from_limits(lim), t_max_s=t_max)
        tr["predicted_capture_s"] = ct.search_time_s
        tr["predicted_overshoots"] = ct.n_overshoots
        tr["predicted_stop_inside"] = ct.first_stop_inside
        trial_frames.append(tr)
        s = summarise_bench(tr["success"].to_numpy(), tr["search_time_s"].to_numpy(), seed=seed)
        ok = tr["success"].to_numpy(bool)
        pb = tb[ok]
        pred_med = float(np.median(pb)) if pb.size else math.nan
        pred_p95 = float(np.percentile(pb, 95)) if pb.size else math.nan
        # within 10 % of the larger of the two (no division: a prediction can be 0 s)
        agree = bool(pb.size and math.isclose(s.median_s, pred_med, rel_tol=_AGREE)
                     and math.isclose(s.p95_s, pred_p95, rel_tol=_AGREE))
        row = {"limits": limits, "ratio_u_over_t": ctx.main_ratio, "family": fam, "case": case,
               **s.to_dict(),
               "pred_box_median_s": pred_med, "pred_box_p95_s": pred_p95,
               "pred_box_median_all_s": float(np.median(tb)),
               "pred_box_p95_all_s": float(np.percentile(tb, 95)),
               "pred_circle_median_s": float(np.median(tc[ok])) if ok.any() else math.nan,
               "pred_circle_p95_s": float(np.percentile(tc[ok], 95)) if ok.any() else math.nan,
               "bench_overshoots": int(tr["n_overshoots"].sum()),
               "pred_first_stop_inside_rate": float(np.mean(tr["predicted_stop_inside"])),
               "bench_no_overshoot_rate": float(np.mean(tr["n_overshoots"] == 0)),
               **_rule_agreement(tr, ok, 1.0 / lim.sensor_rate_hz),
               "bench_agree_10pct": agree,
               "bench_note": "agree within 10 % on median and P95" if agree
               else "differ: " + _why(pred_med, pred_p95, s, recs)}
        summaries.append(row)
    trials = pd.concat(trial_frames, ignore_index=True) if trial_frames else pd.DataFrame()
    summary = pd.DataFrame(summaries)
    write_csv(csv_ready(trials), ctx.out, "bench_trials")
    write_csv(csv_ready(summary), ctx.out, "bench_summary", markdown=True)
    _plots(ctx, trials)
    if len(summary):
        key = ["limits", "ratio_u_over_t", "family", "case"]
        cols = [c for c in summary.columns if c not in key]
        df = df.merge(summary, on=key, how="left",
                      suffixes=("", "_b"))
        df = df[[c for c in df.columns if not c.endswith("_b")]]
        assert all(c in df for c in cols)
        write_csv(csv_ready(_agreement_table(df)), ctx.out, "bench_field_agreement",
                  markdown=True)
    return df, summary


#: stated tolerances of the bench-vs-field agreement (capture fraction absolute, P95
#: relative): the bench's mount deflection, noise and false detections, and the field's
#: cell grid (min(T)/resolution_div) against the bench's Monte Carlo (Wilson half-width
#: ≈ 0.03 at 1,000 trials)
AGREE_FRACTION = 0.05
AGREE_P95 = 0.10


def _agreement_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per bench row: the capture fraction and the P95 of the search time on the bench, by
    the rule on the bench's own offsets, and by the rule on the field's grid over U (the
    figures every strategy row carries), with whether bench and field agree within
    :data:`AGREE_FRACTION` / :data:`AGREE_P95`."""
    rows = []
    for _, r in df[df["bench_n_trials"].notna()].iterrows() if "bench_n_trials" in df else []:
        bf, ff = r["bench_no_overshoot_rate"], r.get("capture_fraction", math.nan)
        bp, fp = r["bench_p95_s"], r.get("capture_p95_s", math.nan)
        rows.append({"limits": r["limits"], "family": r["family"], "case": r["case"],
                     "bench_capture_fraction": bf,
                     "rule_capture_fraction_bench_offsets": r["pred_first_stop_inside_rate"],
                     "field_capture_fraction": ff,
                     "bench_p95_s": bp, "rule_p95_bench_offsets_s": r["rule_capture_p95_s"],
                     "field_capture_p95_s": fp,
                     "rule_trials_agree": r["rule_trials_agree"],
                     "fraction_agree": bool(abs(bf - ff) <= AGREE_FRACTION),
                     "p95_agree": bool(math.isfinite(fp) and
                                       math.isclose(bp, fp, rel_tol=AGREE_P95))})
    return pd.DataFrame(rows)


def _rule_agreement(tr: pd.DataFrame, ok: np.ndarray, period_s: float) -> dict[str, Any]:
    """The bench against the one capture rule on the same offsets: capture fraction (no
    overshoot before the capture), P95 and median of the search time over the engaged
    trials, and the share of trials whose search time agrees within two sensor periods
    with the same overshoot count (what the rule leaves out: the mount's deflection, noise
    and the false detections that move the sampling phase)."""
    pc = tr["predicted_capture_s"].to_numpy(float)
    bt = tr["search_time_s"].to_numpy(float)
    both = ok & np.isfinite(pc) & np.isfinite(bt)
    gap = np.full(pc.shape, np.inf)
    gap[both] = np.abs(bt[both] - pc[both])
    same = both & (gap <= 2.0 * period_s + 1e-9) \
        & (tr["n_overshoots"].to_numpy() == tr["predicted_overshoots"].to_numpy())

    def q(a, p):  # no interpolation: a time that was not reached stays inf
        return float(np.percentile(a, p, method="inverted_cdf")) if a.size else math.nan

    return {"rule_capture_p95_s": q(pc[ok], 95), "rule_capture_median_s": q(pc[ok], 50),
            "rule_capture_p95_all_s": q(pc, 95),
            "rule_trials_agree": float(np.mean(same[ok])) if ok.any() else math.nan}


def _plots(ctx, trials: pd.DataFrame) -> None:
    if trials.empty:
        return
    for limits, g in trials.groupby("limits", sort=False):
        fig, ax = new_figure(width="two", aspect=0.45)
        for (fam, case), h in g.groupby(["family", "case"], sort=False):
            c = "k" if case != "optimised" else family_color(fam)
            lab = fam if case == "optimised" else f"{fam} ({case})"
            plot_time_cdf(h["search_time_s"].to_numpy(), ax=ax, label=f"{lab}: bench", color=c,
                          ls="-")  # solid, as the title says (the house cycle would vary it)
            plot_time_cdf(h["predicted_box_s"].to_numpy(), ax=ax, label=f"{lab}: chapter 3",
                          color=c, ls="--")
        finish_log_time_axis(ax, np.concatenate([g["search_time_s"].to_numpy(float),
                                                 g["predicted_box_s"].to_numpy(float)]))
        from .figure_section import limits_caption

        fig.suptitle("Search time on the chapter-4 bench (solid) and chapter-3 first hit of T "
                     "(dashed);\nsame seeded offsets uniform over U, U/T = "
                     f"{ctx.main_ratio:g}, {limits_caption(ctx, limits)}")
        legend_outside(ax)
        save_figure(fig, ctx.out, f"bench_vs_field_{limits}")
