"""Figures of ``make study-strategies`` (private to the workflow): engagement-time
CDFs per family, each best path over U and T, P95 against the ratio U/T, for every
limit set, in the house style (:mod:`pegvib_opt._figures`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .._figures import legend_outside, new_figure, save_figure
from .plots import (
    family_style,
    finish_log_time_axis,
    plot_figure_vs_ratio,
    plot_path_over_u,
    plot_time_cdf,
)

__all__ = ["limits_caption", "section_figures"]


def limits_caption(ctx, name: str) -> str:
    """The limit set in words for a figure title: its name, t_d, sensor rate, speed."""
    lim = ctx.limits[name]
    return (f"limits '{name.replace('_', ' ')}' (t_d {lim.stop_delay_s:g} s, "
            f"{lim.sensor_rate_hz:g} Hz, ≤ {lim.design_speed_m_s * 1e3:.3g} mm/s)")


_OBJ_WORDS = {"mean": "mean given complete coverage",
              "median": "median given complete coverage",
              "p95": "P95 given complete coverage",
              "coverage": "coverage time given complete coverage",
              "p95_partial": "P95, partial coverage allowed (conditional)",
              "median_partial": "median, partial coverage allowed (conditional)"}


def _searched(f) -> float:
    """Share of the field's cells (uniform offsets) searched within t_max."""
    f = np.asarray(f, float)
    return float(np.isfinite(f).mean()) if f.size else math.nan


def objective_words(ctx) -> str:
    return f"tuned for {_OBJ_WORDS.get(ctx.objective, ctx.objective)}"


def section_figures(ctx, df: pd.DataFrame, bests: dict, paper: dict) -> None:
    """Every figure of the comparison, per limit set (run inside the house style)."""
    for limits in ctx.limits:
        fams = [f for f in ctx.families if bests[(limits, ctx.main_ratio, f)]["path"] is not None]
        _figure_cdf(ctx, limits, fams, bests, paper)
        _figure_paths(ctx, limits, fams, bests, paper)
        fig, ax = new_figure(width="two", aspect=0.4)
        sub = df[(df.limits == limits) & (df.case == "optimised")]
        if len(sub) and "p95_s" in sub:
            plot_figure_vs_ratio(sub, ax=ax, figure="p95")
        fig.suptitle("P95 engagement time given complete coverage of each family's best path\n"
                     f"({objective_words(ctx)}) against U/T, offsets uniform over U;\n"
                     "bars = guaranteed bracket, top edge = part of U never searched;\n"
                     f"{limits_caption(ctx, limits)}")
        save_figure(fig, ctx.out, f"p95_vs_ratio_{limits}")


def _figure_cdf(ctx, limits, fams, bests, paper) -> None:
    from .evaluate import first_hit_field

    scene = ctx.scene(ctx.main_ratio, limits)
    fig, ax = new_figure(width="two", aspect=0.4)
    allf = []
    for fam in fams:
        path = bests[(limits, ctx.main_ratio, fam)]["path"]
        _, _, f, _ = first_hit_field(path, scene, t_max_s=ctx.t_max, resolution_m=ctx.res)
        plot_time_cdf(f, ax=ax, label=f"{fam} (best), searches {_searched(f):.1%} of U",
                      **family_style(fam, marker=False))
        allf.append(f.ravel())
    if paper["row"]["limits"] == limits:
        _, _, f, _ = first_hit_field(paper["path"], scene, t_max_s=ctx.t_max,
                                     resolution_m=ctx.res)
        plot_time_cdf(f, ax=ax, label="Lissajous k = 1.1 (paper's choice),\n"
                      f"searches {_searched(f):.1%} of U", ls="--", color="k")
        allf.append(f.ravel())
    finish_log_time_axis(ax, np.concatenate(allf) if allf else [])
    fig.suptitle(f"Engagement-time CDF of each family's best path ({objective_words(ctx)}),\n"
                 f"exact first-hit field; offsets uniform over U, U/T = {ctx.main_ratio:g};\n"
                 f"{limits_caption(ctx, limits)}")
    legend_outside(ax)
    save_figure(fig, ctx.out, f"cdf_{limits}")


def _figure_paths(ctx, limits, fams, bests, paper) -> None:
    scene = ctx.scene(ctx.main_ratio, limits)
    cases = [(fam, bests[(limits, ctx.main_ratio, fam)]["path"],
              bests[(limits, ctx.main_ratio, fam)]["row"].get("p95_s", math.nan),
              bests[(limits, ctx.main_ratio, fam)]["row"].get("fraction_searched", math.nan))
             for fam in fams]
    own = paper["row"]["limits"]
    cases.append(("paper's k = 1.1" + ("" if own == limits else
                                       f" (under '{own.replace('_', ' ')}')"),
                  paper["path"], paper["row"]["p95_s"],
                  paper["row"].get("fraction_searched", math.nan)))
    ncols = 3
    nrows = math.ceil(len(cases) / ncols)
    fig, axes = new_figure(nrows, ncols, width="two", aspect=1.0, squeeze=False)
    for i, (name, path, p95, frac) in enumerate(cases):
        ax = axes[i // ncols][i % ncols]
        t_end = min(getattr(path, "duration_s", math.inf), ctx.t_max,
                    p95 if math.isfinite(p95) else ctx.t_max)
        if not math.isfinite(t_end):
            t_end = 10.0
        p95_txt = f"{p95:.2f} s" if math.isfinite(p95) else "none (U not all searched)"
        plot_path_over_u(path, scene, ax=ax, t_end_s=t_end,
                         title=f"{name}: P95 {p95_txt},\nsearches {frac:.1%} of U")
    for j in range(len(cases), nrows * ncols):
        axes[j // ncols][j % ncols].set_axis_off()
    if nrows * ncols > len(cases):  # the legend in the free panel
        axes[-1][-1].legend(*axes[0][0].get_legend_handles_labels(), loc="center")
    else:
        legend_outside(axes[-1][0], where="below", ncols=3)
    fig.suptitle(f"Best path of each family ({objective_words(ctx)}) over U (grey) and T "
                 f"(dashed), U/T = {ctx.main_ratio:g},\ndrawn up to its P95 time; "
                 f"{limits_caption(ctx, limits)}")
    save_figure(fig, ctx.out, f"best_paths_{limits}")
