"""The chapter-3 study's tables (:mod:`pegvib_opt.workflows.frequency_ratio`): the maps'
finer grids, the k-θ and ratio map frames, the worked examples, the Fig 3.13 paths, the
engagement-time statistics and the Optuna-versus-grid rows, each from explicit
arguments (no configuration, no file). ``columns(prob)`` gives the input columns every
row repeats (units in the names); the ``*_csv`` functions blank what is not finite, as
the CSV files show it."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .._tables import blank_non_finite
from . import analysis as an
from .coverage import engagement_time_stats, engagement_times
from .frequency_search import grid_sweep_times
from .optuna_search import trial_values
from .reproduction import KThetaMap
from .sweep import paper_sweep_time

__all__ = ["halved", "finer_times", "kt_map_frame", "ratio_times", "ratio_frame",
           "example_table", "examples_csv", "path_rows", "engagement_cases",
           "engagement_rows", "engagement_csv", "optuna_rows", "optuna_csv"]

Columns = Callable[[Any], dict[str, Any]]


def halved(spec):
    """An axis [start, stop, step] at half the step (the next finer grid); a single value
    stays as it is."""
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        return spec
    lo, hi, step = spec
    return [lo, hi, step / 2.0]


def finer_times(prob, coarse, k2, th2, *, n_jobs: int, progress: bool, memory,
                desc: str) -> np.ndarray:
    """The map on the finer grid k2 × th2 (θ in degrees); when θ is unchanged (the
    coverage map) the ``coarse`` map's (k, θ, times) columns are reused (same k, same θ,
    same numbers) and only the new k are computed."""
    k, th, times = coarse
    shared = np.isin(k2, k)
    if not (np.array_equal(th2, th) and shared.any()):
        return grid_sweep_times(prob, k2, np.radians(th2), n_jobs=n_jobs,
                                progress=progress, memory=memory, desc=desc)
    t2 = np.empty((k2.size, th2.size))
    t2[shared] = times[np.searchsorted(k, k2[shared])]
    if (~shared).any():
        t2[~shared] = grid_sweep_times(prob, k2[~shared], np.radians(th2), n_jobs=n_jobs,
                                       progress=progress, memory=memory, desc=desc)
    return t2


def kt_map_frame(name: str, cols: Mapping[str, Any], k, th, times) -> pd.DataFrame:
    """One row per (k, θ) cell of a map (θ in degrees), non-finite times blanked."""
    K, TH = np.meshgrid(k, th, indexing="ij")
    df = pd.DataFrame({"figure": name, **cols, "k": K.ravel(),
                       "theta_deg": TH.ravel(), "sweep_time_s": times.ravel()})
    return blank_non_finite(df, "sweep_time_s", "covered")


def ratio_times(problems, ratios, k, th, memory) -> np.ndarray:
    """Sweep times (k, ratio) at θ = ``th`` (rad)."""
    return np.stack([grid_sweep_times(prob, k, np.array([th]), n_jobs=1, memory=memory,
                                      desc=f"ratio {rho:g}")[:, 0]
                     for rho, prob in zip(ratios, problems, strict=True)], axis=1)


def ratio_frame(columns: Columns, problems, ratios, k, th, times) -> pd.DataFrame:
    """The Fig 3.12 map's rows, one per (ratio, k), θ = ``th`` (rad)."""
    return pd.concat([pd.DataFrame({"figure": "fig3_12", **columns(prob),
                                    "ratio_u_over_t": rho, "k": k,
                                    "theta_deg": math.degrees(th), "sweep_time_s": times[:, j]})
                      for j, (rho, prob) in enumerate(zip(ratios, problems, strict=True))],
                     ignore_index=True)


def example_table(cases: Sequence[tuple[str, Any]], columns: Columns, tol, k: float,
                  th: float, *, t_max_s: float, resolution_m: float,
                  exact_safety_factor: float, rtol: float) -> pd.DataFrame:
    """The worked examples' readings at (k, θ = ``th`` rad), ``cases`` as (label,
    problem)."""
    rows = []
    for label, prob in cases:
        base = {"example": label, **columns(prob), "k": k, "theta_deg": math.degrees(th)}
        rows += [{**base, **r} for r in an.example_readings(
            prob, tol, k, th, t_max_s=t_max_s, resolution_m=resolution_m,
            exact_safety_factor=exact_safety_factor, rtol=rtol)]
    return pd.DataFrame(rows)


def examples_csv(df: pd.DataFrame) -> pd.DataFrame:
    csv = blank_non_finite(df, "sweep_time_s", "covered")
    csv = blank_non_finite(csv, "time_lower_s", "time_lower_covered")
    return blank_non_finite(csv, "time_upper_s", "time_upper_covered")


def path_rows(prob, ks, columns: Columns, tol, *, t_max_s: float, reading,
              omega: float) -> list[dict[str, Any]]:
    """Fig 3.13's rows: each k at θ = 0, its repeat time and sweep time."""
    rows = []
    for k in ks:
        r = paper_sweep_time(prob.path(float(k), 0.0), tol, t_max_s=t_max_s, reading=reading)
        rows.append({**columns(prob), "k": k, "theta_deg": 0.0,
                     "repeat_time_s": an.closure_time(float(k), omega),
                     "sweep_time_s": r.time_s, "covered": r.covered})
    return rows


def engagement_cases(m: KThetaMap | None) -> list[tuple[str, float, float]]:
    """The paper's choice (k = 1.1, θ = 0°) and, given the Fig 3.10 map ``m``, its first
    tied best point: (label, k, θ in degrees)."""
    cases = [("k = 1.1, θ = 0° (the paper's choice)", 1.1, 0.0)]
    best = None if m is None else an.best_point(m.k, m.theta_deg, m.times)
    ties = None if m is None else an.tie_set(m.k, m.theta_deg, m.times)
    if best is not None:
        cases.append((f"k = {best.k:.3f}, θ = {best.theta_deg:g}° (first of the "
                       f"{ties.count} tied best of Fig 3.10)", best.k, best.theta_deg))
    return cases


def engagement_rows(prob, cases, columns: Columns, tol, *, t_max_s: float,
                    resolution_m: float, rtol: float) -> tuple[list[dict], list[tuple]]:
    """Each case's engagement-time statistics (rows) and its uniform field for the CDF
    (curves, as (field, label))."""
    rows, curves = [], []
    for label, k, th_deg in cases:
        path = prob.path(float(k), math.radians(th_deg))
        f, _ = engagement_times(path, tol, prob.uncertainty, t_max_s=t_max_s,
                                resolution_m=resolution_m)  # the uniform field, for the CDF
        # the statistics with their brackets refined to the precision
        st = engagement_time_stats(path, tol, prob.uncertainty, t_max_s=t_max_s,
                                   resolution_m=resolution_m, rtol=rtol)
        curves.append((f, label))
        rows.append({**columns(prob), "case": label, "k": k, "theta_deg": th_deg,
                     "criterion": "first hit", "reading": "uniform offset over U",
                     "mean_s": st.mean_s, "mean_engaged_s": st.mean_engaged_s,
                     "median_s": st.median_s, "median_lower_s": st.median_lower_s,
                     "median_upper_s": st.median_upper_s, "p95_s": st.p95_s,
                     "p95_lower_s": st.p95_lower_s, "p95_upper_s": st.p95_upper_s,
                     "worst_lower_s": st.worst_lower_s, "worst_upper_s": st.worst_upper_s,
                     "worst_reason": st.worst_reason,
                     "fraction_engaged": st.fraction_engaged, "n_points": st.n_points,
                     "rtol": rtol, "precision_met": st.precision_met,
                     "stop_reason": st.stop_reason})
    return rows, curves


def engagement_csv(df: pd.DataFrame) -> pd.DataFrame:
    csv = df
    for q in ("mean", "mean_engaged", "median", "median_lower", "median_upper", "p95",
              "p95_lower", "p95_upper", "worst_lower", "worst_upper"):
        csv = blank_non_finite(csv, f"{q}_s", f"{q}_covered")
    return csv


def optuna_rows(columns: Columns, ratios, probs, grids, names, opts, kg, thg, *, seed: int,
                storage, local_patch) -> list[dict[str, Any]]:
    """One row per Optuna study: its best against the grid's (``kg`` × ``thg``, θ in
    degrees) and the evaluations it took."""
    per_trial = 1 if local_patch is None else local_patch[2] ** 2
    return [{**columns(prob), "ratio_u_over_t": rho, "study_name": name, "seed": seed,
             **an.optuna_vs_grid(opt, kg, thg, grid, trial_values(opt, storage, name)),
             "optuna_evaluations": opt.n_trials * per_trial}
            for rho, prob, grid, name, opt in zip(ratios, probs, grids, names, opts,
                                                  strict=True)]


def optuna_csv(df: pd.DataFrame) -> pd.DataFrame:
    csv = blank_non_finite(df, "optuna_time_s", "optuna_covered")
    csv = blank_non_finite(csv, "grid_time_s", "grid_covered")
    csv["within_1pct"] = csv["trials_to_within_1pct"].notna()  # None = never
    csv["trials_to_within_1pct"] = csv["trials_to_within_1pct"].astype("Int64")
    return csv
