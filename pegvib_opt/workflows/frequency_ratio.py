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

from .. import _validate as _v
from .._figures import draw_figure, legend_outside, new_figure
from .._tables import blank_non_finite, write_csv
from ..runs.optuna_background import Background
from ..runs.provenance import Provenance, write_provenance
from ..schemas._base import grid_axis as axis
from ..schemas.frequency_ratio import OptunaPlan, Settings, settings
from ..search import analysis as an
from ..search.coverage import engagement_time_stats, engagement_times
from ..search.frequency_search import grid_sweep_times
from ..search.optuna_search import optimise_k_theta_many, start_k_theta_studies, trial_values
from ..search.plots import (
    plot_engagement_cdf,
    plot_kt_map,
    plot_ratio_map,
    plot_regret,
    plot_sweep_path,
)
from ..search.reproduction import KThetaMap, reproduction_table
from ..search.sweep import paper_sweep_time

__all__ = ["run", "main", "axis"]

_MAP_TITLES = {"fig3_8": "Sweep time over k and θ (Fig 3.8)",
               "fig3_9": "Sweep time over k and θ, zoom (Fig 3.9)",
               "fig3_10": "Sweep time near the best k (Fig 3.10)",
               "fig3_11": "Sweep time over k and θ, Example 2 (Fig 3.11)",
               "fig3_10_coverage": "Fig 3.10 with the exact coverage criterion"}


def _halved(spec) -> list[float]:
    """An axis [start, stop, step] at half the step (the next finer grid); a single value
    stays as it is."""
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        return spec
    lo, hi, step = spec
    return [lo, hi, step / 2.0]


def _finer_times(s: Settings, memory, prob, name, coarse, k2, th2) -> np.ndarray:
    """The map on the finer grid k2 × th2; when θ is unchanged (the coverage map) the
    coarse map's columns are reused (same k, same θ, same numbers) and only the new k
    are computed."""
    k, th, times = coarse
    shared = np.isin(k2, k)
    if not (np.array_equal(th2, th) and shared.any()):
        return grid_sweep_times(prob, k2, np.radians(th2), n_jobs=s.n_jobs,
                                progress=s.progress, memory=memory, desc=f"{name} (finer grid)")
    t2 = np.empty((k2.size, th2.size))
    t2[shared] = times[np.searchsorted(k, k2[shared])]
    if (~shared).any():
        t2[~shared] = grid_sweep_times(prob, k2[~shared], np.radians(th2), n_jobs=s.n_jobs,
                                       progress=s.progress, memory=memory,
                                       desc=f"{name} (finer grid)")
    return t2


def _section_maps(s: Settings, memory) -> tuple[dict[str, KThetaMap], dict[str, KThetaMap]]:
    """The k-θ maps, and each again at the next finer grid (half the k and θ steps; half
    the k step only for the coverage map, whose cells cost ~1000× more) for the
    reproduction table's sensitivity column; the finer maps are not drawn."""
    maps: dict[str, KThetaMap] = {}
    finer: dict[str, KThetaMap] = {}
    specs = {name: (spec, None) for name, spec in s.cfg["maps"].items()}
    cov = s.cfg["coverage_map"]
    if cov["enabled"]:
        specs["fig3_10_coverage"] = (cov, "coverage")
    for name, (spec, criterion) in specs.items():
        prob = s.problem(spec["half_mm"], criterion)
        k = axis(f"maps.{name}.k", spec["k"])
        th = axis(f"maps.{name}.theta_deg", spec["theta_deg"])
        times = grid_sweep_times(prob, k, np.radians(th), n_jobs=s.n_jobs,
                                 progress=s.progress, memory=memory, desc=name)
        K, TH = np.meshgrid(k, th, indexing="ij")
        df = pd.DataFrame({"figure": name, **s.columns(prob), "k": K.ravel(),
                           "theta_deg": TH.ravel(), "sweep_time_s": times.ravel()})
        write_csv(blank_non_finite(df, "sweep_time_s", "covered"), s.out, f"{name}_map")
        crit = ("paper's criterion" if prob.criterion == "paper"
                else f"{100 * s.q:g} % of U covered")
        title = (f"{_MAP_TITLES.get(name, name)}\nU = ±{spec['half_mm']:g} mm, "
                 f"ω = {s.omega:g} rad/s, {crit}")

        # ties: exact under the paper criterion, within the precision for coverage estimates
        tie_tol = s.rtol if prob.criterion == "coverage" else None

        def draw(k=k, th=th, times=times, title=title, tie_tol=tie_tol):
            fig, ax = new_figure(width="one", aspect=1.15)
            plot_kt_map(k, th, times, t_max_s=s.t_max, ax=ax, title=title,
                        tie_rel_tol=tie_tol)
            return fig

        draw_figure(s.out, name, (k, th, times, prob, spec, tie_tol), draw)
        maps[name] = KThetaMap(k, th, times)
        k2 = axis(f"maps.{name}.k", _halved(spec["k"]))
        th2 = th if criterion == "coverage" else axis(f"maps.{name}.theta_deg",
                                                      _halved(spec["theta_deg"]))
        t2 = _finer_times(s, memory, prob, name, (k, th, times), k2, th2)
        K2, TH2 = np.meshgrid(k2, th2, indexing="ij")
        df2 = pd.DataFrame({"figure": name, **s.columns(prob), "k": K2.ravel(),
                            "theta_deg": TH2.ravel(), "sweep_time_s": t2.ravel()})
        write_csv(blank_non_finite(df2, "sweep_time_s", "covered"), s.out,
                  f"{name}_map_finer")
        finer[name] = KThetaMap(k2, th2, t2)
    return maps, finer


def _section_examples(s: Settings) -> pd.DataFrame:
    ex = s.cfg["examples"]
    k, th = ex["k"], math.radians(ex["theta_deg"])
    rows = []
    for label, half in (("example1", ex["example1_half_mm"]), ("example2", ex["example2_half_mm"])):
        prob = s.problem(half)
        base = {"example": label, **s.columns(prob), "k": k, "theta_deg": math.degrees(th)}
        rows += [{**base, **r} for r in an.example_readings(
            prob, s.tol, k, th, t_max_s=s.t_max, resolution_m=s.res,
            exact_safety_factor=ex["exact_safety_factor"], rtol=s.rtol)]
    df = pd.DataFrame(rows)
    csv = blank_non_finite(df, "sweep_time_s", "covered")
    csv = blank_non_finite(csv, "time_lower_s", "time_lower_covered")
    write_csv(blank_non_finite(csv, "time_upper_s", "time_upper_covered"), s.out, "examples")
    return df


def _ratio_times(problems, ratios, k, th, memory) -> np.ndarray:
    """Sweep times (k, ratio) at θ = ``th`` (rad)."""
    return np.stack([grid_sweep_times(prob, k, np.array([th]), n_jobs=1, memory=memory,
                                      desc=f"ratio {rho:g}")[:, 0]
                     for rho, prob in zip(ratios, problems, strict=True)], axis=1)


def _section_ratio(s: Settings, memory) -> tuple[an.RobustKStudy, an.RobustKStudy]:
    """The Fig 3.12 map and robust-k study, and the study again at half the k step (for
    the sensitivity column; not drawn)."""
    rc = s.cfg["ratio"]
    k = axis("ratio.k", rc["k"])
    th = math.radians(rc["theta_deg"])
    dense = axis("ratio.ratios", [min(rc["ratios"]), max(rc["ratios"]), rc["ratio_step"]])
    ratios = np.unique(np.concatenate((dense, rc["ratios"])))
    problems = [s.problem(1.0).with_ratio(float(rho)) for rho in ratios]
    times = _ratio_times(problems, ratios, k, th, memory)
    df = _ratio_frame(s, problems, ratios, k, th, times)
    write_csv(blank_non_finite(df, "sweep_time_s", "covered"), s.out, "fig3_12_ratio_map")

    def draw_ratio_map():
        fig, ax = new_figure(width="one", aspect=1.15)
        plot_ratio_map(k, ratios, times, t_max_s=s.t_max, ax=ax,
                       title=f"Sweep time over k and U/T (Fig 3.12)\nθ = "
                             f"{math.degrees(th):g}°, ω = {s.omega:g} rad/s, paper's criterion")
        return fig

    draw_figure(s.out, "fig3_12", (k, ratios, times, th, s.omega, s.t_max), draw_ratio_map)
    lo, hi = rc["robust_k_range"]
    st = an.robust_k_study(times, k, ratios, rc["ratios"], k_range=(lo, hi), theta_rad=th)
    sel = np.asarray(rc["ratios"], dtype=float)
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

    draw_figure(s.out, "robust_k", (k, st, rc, th), draw_regret)
    k2 = axis("ratio.k", _halved(rc["k"]))
    times2 = _ratio_times(problems, ratios, k2, th, memory)
    write_csv(blank_non_finite(_ratio_frame(s, problems, ratios, k2, th, times2),
                               "sweep_time_s", "covered"), s.out, "fig3_12_ratio_map_finer")
    st2 = an.robust_k_study(times2, k2, ratios, rc["ratios"], k_range=(lo, hi), theta_rad=th)
    return st, st2


def _ratio_frame(s: Settings, problems, ratios, k, th, times) -> pd.DataFrame:
    return pd.concat([pd.DataFrame({"figure": "fig3_12", **s.columns(prob),
                                    "ratio_u_over_t": rho, "k": k,
                                    "theta_deg": math.degrees(th), "sweep_time_s": times[:, j]})
                      for j, (rho, prob) in enumerate(zip(ratios, problems, strict=True))],
                     ignore_index=True)


def _section_optuna(s: Settings, memory, seeds: dict[str, int], plan: OptunaPlan,
                    background: Background | None) -> pd.DataFrame:
    oc = s.cfg["optuna"]
    probs, names, kw = plan
    seeds["optuna"] = kw["seed"]
    k_range, th_range = kw["k_range"], kw["theta_range_rad"]
    kg = axis("optuna.grid_k", [k_range[0], k_range[1], oc["grid_k_step"]])
    thg = axis("optuna.grid_theta", [math.degrees(th_range[0]), math.degrees(th_range[1]),
                                     oc["grid_theta_step_deg"]])
    grids = [grid_sweep_times(prob, kg, np.radians(thg), n_jobs=s.n_jobs, memory=memory,
                              progress=s.progress, desc=f"grid ρ={rho:g}")
             for rho, prob in zip(oc["ratios"], probs, strict=True)]
    if background is not None:
        background.wait(progress=s.progress, desc="optuna (background)")
    # the studies are independent (own names, trial-seeded samplers): run what is left
    # side by side; each gives the same trials in a worker process as in this one
    opts = optimise_k_theta_many(probs, names, n_jobs=s.n_jobs, progress=s.progress, **kw)
    per_trial = 1 if kw["local_patch"] is None else kw["local_patch"][2] ** 2
    rows = [{**s.columns(prob), "ratio_u_over_t": rho, "study_name": name, "seed": kw["seed"],
             **an.optuna_vs_grid(opt, kg, thg, grid, trial_values(opt, kw["storage"], name)),
             "optuna_evaluations": opt.n_trials * per_trial}
            for rho, prob, grid, name, opt in zip(oc["ratios"], probs, grids, names, opts,
                                                  strict=True)]
    df = pd.DataFrame(rows)
    csv = blank_non_finite(df, "optuna_time_s", "optuna_covered")
    csv = blank_non_finite(csv, "grid_time_s", "grid_covered")
    csv["within_1pct"] = csv["trials_to_within_1pct"].notna()  # None = never
    csv["trials_to_within_1pct"] = csv["trials_to_within_1pct"].astype("Int64")
    write_csv(csv, s.out, "optuna")
    return df


def _section_paths(s: Settings) -> pd.DataFrame:
    pc = s.cfg["paths"]
    ks = list(pc["k"])
    prob = s.problem(pc["half_mm"])
    t_end = _v.positive("paths.t_end_s", pc["t_end_s"])
    ncols = 3
    nrows = int(math.ceil(len(ks) / ncols))
    rows = []
    for k in ks:
        r = paper_sweep_time(prob.path(float(k), 0.0), s.tol, t_max_s=s.t_max, reading=s.reading)
        rows.append({**s.columns(prob), "k": k, "theta_deg": 0.0,
                     "repeat_time_s": an.closure_time(float(k), s.omega),
                     "sweep_time_s": r.time_s, "covered": r.covered})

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
                     f"θ = 0°, U = ±{pc['half_mm']:g} mm, ω = {s.omega:g} rad/s")
        return fig

    draw_figure(s.out, "fig3_13_paths", (ks, prob, t_end, s.t_max), draw)
    df = pd.DataFrame(rows)
    csv = blank_non_finite(df, "repeat_time_s", "repeats")
    write_csv(blank_non_finite(csv, "sweep_time_s"), s.out, "fig3_13_paths")
    return df


def _section_engagement(s: Settings, maps: Mapping[str, KThetaMap]) -> pd.DataFrame:
    prob = s.problem(s.cfg["examples"]["example1_half_mm"])
    cases = [("k = 1.1, θ = 0° (the paper's choice)", 1.1, 0.0)]
    m = maps.get("fig3_10")
    best = None if m is None else an.best_point(m.k, m.theta_deg, m.times)
    ties = None if m is None else an.tie_set(m.k, m.theta_deg, m.times)
    if best is not None:
        cases.append((f"k = {best.k:.3f}, θ = {best.theta_deg:g}° (first of the "
                       f"{ties.count} tied best of Fig 3.10)", best.k, best.theta_deg))
    rows, curves = [], []
    for label, k, th_deg in cases:
        path = prob.path(float(k), math.radians(th_deg))
        f, _ = engagement_times(path, s.tol, prob.uncertainty, t_max_s=s.t_max,
                                resolution_m=s.res)  # the uniform field, for the CDF
        # the statistics with their brackets refined to the precision
        st = engagement_time_stats(path, s.tol, prob.uncertainty, t_max_s=s.t_max,
                                   resolution_m=s.res, rtol=s.rtol)
        curves.append((f, label))
        rows.append({**s.columns(prob), "case": label, "k": k, "theta_deg": th_deg,
                     "criterion": "first hit", "reading": "uniform offset over U",
                     "mean_s": st.mean_s, "mean_engaged_s": st.mean_engaged_s,
                     "median_s": st.median_s, "median_lower_s": st.median_lower_s,
                     "median_upper_s": st.median_upper_s, "p95_s": st.p95_s,
                     "p95_lower_s": st.p95_lower_s, "p95_upper_s": st.p95_upper_s,
                     "worst_lower_s": st.worst_lower_s, "worst_upper_s": st.worst_upper_s,
                     "worst_reason": st.worst_reason,
                     "fraction_engaged": st.fraction_engaged, "n_points": st.n_points,
                     "rtol": s.rtol, "precision_met": st.precision_met,
                     "stop_reason": st.stop_reason})

    def draw():
        fig, ax = new_figure(width="one", aspect=0.95)
        for f, label in curves:
            plot_engagement_cdf(f, ax=ax, label=label)
        legend_outside(ax, where="below", ncols=1)
        ax.set_title(f"Engagement time of a hole offset uniform over U\n(Example 1: U = "
                     f"±{s.cfg['examples']['example1_half_mm']:g} mm, ω = {s.omega:g} rad/s)")
        return fig

    draw_figure(s.out, "engagement_time_cdf", (cases, prob, s.res, s.t_max), draw)
    df = pd.DataFrame(rows)
    csv = df
    for q in ("mean", "mean_engaged", "median", "median_lower", "median_upper", "p95",
              "p95_lower", "p95_upper", "worst_lower", "worst_upper"):
        csv = blank_non_finite(csv, f"{q}_s", f"{q}_covered")
    write_csv(csv, s.out, "engagement_time")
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
    log.plan(["examples", "k-theta maps"] + ["ratio"] * s.cfg["ratio"]["enabled"]
             + ["paths"] * s.cfg["paths"]["enabled"] + ["engagement times"]
             + ["optuna"] * bool(plan) + ["reproduction"])
    try:
        examples = log.staged("examples", _section_examples, s)
        maps, finer = log.staged("k-theta maps", _section_maps,
                                 replace(s, n_jobs=s.n_jobs - 1) if background else s, memory)
        robust, robust_finer = (log.staged("ratio", _section_ratio, s, memory)
                                if s.cfg["ratio"]["enabled"] else (None, None))
        paths = log.staged("paths", _section_paths, s) if s.cfg["paths"]["enabled"] else None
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
