"""Workflow of ``make study-frequency-ratio``: chapter 3 end to end.

Config → library calls (:mod:`pegvib_opt.search`) → tidy tables (CSV, one row per
evaluation, units in column names), figures (PNG + PDF), the reproduction table
(:func:`pegvib_opt.search.reproduction.reproduction_table`) and a provenance file
under ``results/frequency_ratio/``. Grid chunks are cached (keyed by problem and code) and the
Optuna studies live in a storage, so an interrupted run loses nothing: run it again
and it carries on. With ``[run] n_jobs`` >= 2 the Optuna studies start at once in a
background process (:mod:`pegvib_opt.runs.optuna_background`) while the maps and
figures are computed on the other n_jobs - 1; the Optuna section then reads them. Every
setting has a default (the study's schema,
:mod:`pegvib_opt.schemas.frequency_ratio`), and the config is read in one place
(:func:`pegvib_opt.schemas.frequency_ratio.settings`, at the top of :func:`run`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._figures import draw_figure, legend_outside, new_figure
from .._tables import blank_non_finite, write_csv
from ..runs.optuna_background import Background
from ..runs.provenance import Provenance, write_provenance
from ..schemas._base import grid_axis as axis
from ..schemas.frequency_ratio import OptunaPlan, Settings, settings
from ..search import analysis as an
from ..search import study_tables as tb
from ..search.frequency_search import grid_sweep_times
from ..search.optuna_search import optimise_k_theta_many, start_k_theta_studies
from ..search.plots import (
    plot_engagement_cdf,
    plot_kt_map,
    plot_ratio_map,
    plot_regret,
    plot_sweep_path,
)
from ..search.reproduction import KThetaMap, reproduction_table

__all__ = ["run", "main", "axis"]

_MAP_TITLES = {"fig3_8": "Sweep time over k and θ (Fig 3.8)",
               "fig3_9": "Sweep time over k and θ, zoom (Fig 3.9)",
               "fig3_10": "Sweep time near the best k (Fig 3.10)",
               "fig3_11": "Sweep time over k and θ, Example 2 (Fig 3.11)",
               "fig3_10_coverage": "Fig 3.10 with the exact coverage criterion"}


def _section_maps(s: Settings, memory) -> tuple[dict[str, KThetaMap], dict[str, KThetaMap]]:
    """The k-θ maps, and each again at the next finer grid (half the k and θ steps; half
    the k step only for the coverage map, whose cells cost ~1000× more) for the
    reproduction table's sensitivity column; the finer maps are not drawn."""
    maps: dict[str, KThetaMap] = {}
    finer: dict[str, KThetaMap] = {}
    for name, spec in s.maps.items():
        prob = s.problem(spec.half_mm, spec.criterion)
        k, th = spec.k, spec.theta_deg
        times = grid_sweep_times(prob, k, np.radians(th), n_jobs=s.n_jobs,
                                 progress=s.progress, memory=memory, desc=name)
        write_csv(tb.kt_map_frame(name, s.columns(prob), k, th, times), s.out, f"{name}_map")
        crit = ("paper's criterion" if prob.criterion == "paper"
                else f"{100 * s.q:g} % of U covered")
        title = (f"{_MAP_TITLES.get(name, name)}\nU = ±{spec.half_mm:g} mm, "
                 f"ω = {s.omega:g} rad/s, {crit}")

        # ties: exact under the paper criterion, within the precision for coverage estimates
        tie_tol = s.rtol if prob.criterion == "coverage" else None

        def draw(k=k, th=th, times=times, title=title, tie_tol=tie_tol):
            fig, ax = new_figure(width="one", aspect=1.15)
            plot_kt_map(k, th, times, t_max_s=s.t_max, ax=ax, title=title,
                        tie_rel_tol=tie_tol)
            return fig

        draw_figure(s.out, name, (k, th, times, prob, spec.half_mm, tie_tol), draw)
        maps[name] = KThetaMap(k, th, times)
        k2, th2 = spec.k_finer, spec.theta_deg_finer
        t2 = tb.finer_times(prob, (k, th, times), k2, th2, n_jobs=s.n_jobs,
                            progress=s.progress, memory=memory, desc=f"{name} (finer grid)")
        write_csv(tb.kt_map_frame(name, s.columns(prob), k2, th2, t2), s.out,
                  f"{name}_map_finer")
        finer[name] = KThetaMap(k2, th2, t2)
    return maps, finer


def _section_examples(s: Settings) -> pd.DataFrame:
    k, th = s.example_k, s.example_theta_rad
    cases = [("example1", s.problem(s.example1_half_mm)),
             ("example2", s.problem(s.example2_half_mm))]
    df = tb.example_table(cases, s.columns, s.tol, k, th, t_max_s=s.t_max, resolution_m=s.res,
                          exact_safety_factor=s.exact_safety_factor, rtol=s.rtol)
    write_csv(tb.examples_csv(df), s.out, "examples")
    return df


def _section_ratio(s: Settings, memory) -> tuple[an.RobustKStudy, an.RobustKStudy]:
    """The Fig 3.12 map and robust-k study, and the study again at half the k step (for
    the sensitivity column; not drawn)."""
    k = s.ratio_k
    th = s.ratio_theta_rad
    ratios = s.ratio_axis
    problems = [s.problem(1.0).with_ratio(float(rho)) for rho in ratios]
    times = tb.ratio_times(problems, ratios, k, th, memory)
    df = tb.ratio_frame(s.columns, problems, ratios, k, th, times)
    write_csv(blank_non_finite(df, "sweep_time_s", "covered"), s.out, "fig3_12_ratio_map")

    def draw_ratio_map():
        fig, ax = new_figure(width="one", aspect=1.15)
        plot_ratio_map(k, ratios, times, t_max_s=s.t_max, ax=ax,
                       title=f"Sweep time over k and U/T (Fig 3.12)\nθ = "
                             f"{math.degrees(th):g}°, ω = {s.omega:g} rad/s, paper's criterion")
        return fig

    draw_figure(s.out, "fig3_12", (k, ratios, times, th, s.omega, s.t_max), draw_ratio_map)
    lo, hi = s.robust_k_range
    st = an.robust_k_study(times, k, ratios, s.ratio_values, k_range=(lo, hi), theta_rad=th)
    sel = np.asarray(s.ratio_values, dtype=float)
    rows = an.robust_k_rows(st, k, sel, k_range=(lo, hi), theta_rad=th)
    write_csv(blank_non_finite(pd.DataFrame(rows), "regret", "regret_finite"), s.out, "robust_k")
    write_csv(pd.DataFrame({"ratio_u_over_t": np.unique(sel)}), s.out, "robust_k_ratios")

    def draw_regret():
        fig, ax = new_figure(width="one", aspect=0.95)
        plot_regret(k, st.overall.regret, ax=ax, k_best=st.in_range.k_minimax,
                    title=f"Worst regret of k over {st.n_ratios} ratios U/T = "
                          f"{sel.min():g}–{sel.max():g}\n(θ = {math.degrees(th):g}°; robust k "
                          f"sought in [{lo:g}, {hi:g}])")
        return fig

    draw_figure(s.out, "robust_k", (k, st, s.ratio_values, (lo, hi), th), draw_regret)
    k2 = s.ratio_k_finer
    times2 = tb.ratio_times(problems, ratios, k2, th, memory)
    write_csv(blank_non_finite(tb.ratio_frame(s.columns, problems, ratios, k2, th, times2),
                               "sweep_time_s", "covered"), s.out, "fig3_12_ratio_map_finer")
    st2 = an.robust_k_study(times2, k2, ratios, s.ratio_values, k_range=(lo, hi), theta_rad=th)
    return st, st2


def _section_optuna(s: Settings, memory, seeds: dict[str, int], plan: OptunaPlan,
                    background: Background | None) -> pd.DataFrame:
    probs, names, kw = plan
    seeds["optuna"] = kw["seed"]
    kg, thg = s.optuna_grid(kw)
    grids = [grid_sweep_times(prob, kg, np.radians(thg), n_jobs=s.n_jobs, memory=memory,
                              progress=s.progress, desc=f"grid ρ={rho:g}")
             for rho, prob in zip(s.optuna_ratios, probs, strict=True)]
    if background is not None:
        background.wait(progress=s.progress, desc="optuna (background)")
    # the studies are independent (own names, trial-seeded samplers): run what is left
    # side by side; each gives the same trials in a worker process as in this one
    opts = optimise_k_theta_many(probs, names, n_jobs=s.n_jobs, progress=s.progress, **kw)
    df = pd.DataFrame(tb.optuna_rows(s.columns, s.optuna_ratios, probs, grids, names, opts, kg, thg,
                                     seed=kw["seed"], storage=kw["storage"],
                                     local_patch=kw["local_patch"]))
    write_csv(tb.optuna_csv(df), s.out, "optuna")
    return df


def _section_paths(s: Settings) -> pd.DataFrame:
    ks = s.path_ks
    prob = s.problem(s.paths_half_mm)
    t_end = s.paths_t_end_s
    ncols = 3
    nrows = int(math.ceil(len(ks) / ncols))
    rows = tb.path_rows(prob, ks, s.columns, s.tol, t_max_s=s.t_max, reading=s.reading,
                        omega=s.omega)

    def draw():
        fig, axes = new_figure(nrows, ncols, width="two", aspect=1.12, squeeze=False)
        for i, k in enumerate(ks):
            plot_sweep_path(prob.path(float(k), 0.0), s.tol, prob.uncertainty, t_end_s=t_end,
                            ax=axes[i // ncols][i % ncols], title=f"({chr(97 + i)}) k = {k:g}")
        for j in range(len(ks), nrows * ncols):
            axes[j // ncols][j % ncols].set_visible(False)
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=3)
        fig.suptitle(f"Paths of the peg centre over the first {t_end:g} s for six k (Fig 3.13); "
                     f"θ = 0°, U = ±{s.paths_half_mm:g} mm, ω = {s.omega:g} rad/s")
        return fig

    draw_figure(s.out, "fig3_13_paths", (ks, prob, t_end, s.t_max), draw)
    df = pd.DataFrame(rows)
    csv = blank_non_finite(df, "repeat_time_s", "repeats")
    write_csv(blank_non_finite(csv, "sweep_time_s"), s.out, "fig3_13_paths")
    return df


def _section_engagement(s: Settings, maps: Mapping[str, KThetaMap]) -> pd.DataFrame:
    prob = s.problem(s.example1_half_mm)
    cases = tb.engagement_cases(maps.get("fig3_10"))
    rows, curves = tb.engagement_rows(prob, cases, s.columns, s.tol, t_max_s=s.t_max,
                                      resolution_m=s.res, rtol=s.rtol)

    def draw():
        fig, ax = new_figure(width="one", aspect=0.95)
        for f, label in curves:
            plot_engagement_cdf(f, ax=ax, label=label)
        legend_outside(ax, where="below", ncols=1)
        ax.set_title(f"Engagement time of a hole offset uniform over U\n(Example 1: U = "
                     f"±{s.example1_half_mm:g} mm, ω = {s.omega:g} rad/s)")
        return fig

    draw_figure(s.out, "engagement_time_cdf", (cases, prob, s.res, s.t_max), draw)
    df = pd.DataFrame(rows)
    write_csv(tb.engagement_csv(df), s.out, "engagement_time")
    return df


def run(cfg: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the study described by ``cfg`` (the parsed TOML; missing keys take
    the schema's defaults) into ``out_dir``."""
    from ..runs import log
    from ..runs.parallel import DataCache

    t0 = time.perf_counter()
    out = Path(out_dir)
    s = settings(cfg, out, progress)  # every setting is read here, before any work
    out.mkdir(parents=True, exist_ok=True)
    memory = DataCache(out / ".cache")  # data only (.npz, no pickle), keyed by code + inputs
    seeds: dict[str, int] = {}
    plan = s.optuna_plan()
    # with n_jobs >= 2 the Optuna studies start at once in a background process (the maps
    # and figures run meanwhile, on one process fewer); the section then only reads them
    background = start_k_theta_studies(plan.problems, plan.names, **plan.options) \
        if plan and s.n_jobs >= 2 else None
    log.plan(["examples", "k-theta maps"] + ["ratio"] * s.ratio_enabled
             + ["paths"] * s.paths_enabled + ["engagement times"]
             + ["optuna"] * bool(plan) + ["reproduction"])
    try:
        examples = log.staged("examples", _section_examples, s)
        maps, finer = log.staged("k-theta maps", _section_maps,
                                 replace(s, n_jobs=s.n_jobs - 1) if background else s, memory)
        robust, robust_finer = (log.staged("ratio", _section_ratio, s, memory)
                                if s.ratio_enabled else (None, None))
        paths = log.staged("paths", _section_paths, s) if s.paths_enabled else None
        eng = log.staged("engagement times", _section_engagement, s, maps)
        opt = log.staged("optuna", _section_optuna, s, memory, seeds, plan, background) \
            if plan else None
    finally:
        if background is not None:
            background.cancel()
    log.stage("reproduction")
    repro = reproduction_table(parts=s.parts, reading_label=s.reading.label, examples=examples,
                               maps=maps, robust=robust, paths=paths,
                               coverage_tie_rel_tol=s.rtol, finer_maps=finer,
                               finer_robust=robust_finer)
    write_csv(repro, out, "reproduction", markdown=True)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("frequency_ratio", s.cfg, seeds=seeds,
                                           wall_time_s=wall))
    return {"examples": examples, "optuna": opt, "engagement": eng, "reproduction": repro,
            "wall_time_s": wall}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/frequency_ratio.py`` and ``pegvib-opt study-frequency-ratio``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-frequency-ratio",
        description="Chapter-3 frequency-ratio study (Figs 3.8-3.13, Optuna, reproduction table).",
        default_config="studies/frequency_ratio.toml", default_out="results/frequency_ratio",
        run=run,
        summary=lambda res: res["reproduction"][["claim", "verdict"]].to_string(index=False),
    )
