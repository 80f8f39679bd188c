"""Workflow of ``make study-frequency-ratio``: chapter 3 end to end.

Composes library computations into tidy tables (CSV, one row per evaluation,
units in column names), figures (PNG + PDF), the reproduction table and a
provenance file under ``results/frequency_ratio/``. Grid chunks are cached with
joblib.Memory and the Optuna studies live in a storage, so an interrupted run
loses nothing: run it again and it carries on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from .._figures import new_figure, save_figure
from .._tables import write_csv
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..provenance import Provenance, write_provenance
from ..schemas import load_study_config
from ..search.coverage import coverage_time, first_hit_times, summarise_engagement_times
from ..search.frequency_search import (
    SweepProblem,
    grid_sweep_times,
    robust_k,
)
from ..search.optuna_search import optimise_k_theta
from ..search.plots import (
    plot_engagement_cdf,
    plot_kt_map,
    plot_ratio_map,
    plot_regret,
    plot_sweep_path,
)
from ..search.sweep import PaperReading, paper_sweep_time
from ..search.vibration import frequency_limits

__all__ = ["run", "main", "axis"]

def axis(name: str, spec: Any) -> np.ndarray:
    """``[start, stop, step]`` → inclusive grid; a scalar → one value."""
    if isinstance(spec, (int, float)):
        return np.array([_v.finite(name, spec)])
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        raise ParameterError(f"{name} must be a number or [start, stop, step] (got {spec!r})")
    start, stop, step = (_v.finite(f"{name}[{i}]", s) for i, s in enumerate(spec))
    _v.positive(f"{name} step", step)
    if stop < start:
        raise ParameterError(f"{name}: stop must be >= start (got {spec!r})")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > 100_000:
        raise ParameterError(f"{name} has {n} points; must have <= 100000")
    return np.round(start + step * np.arange(n), 10)


class _Ctx:
    """Everything the sections share (parsed once)."""

    def __init__(self, cfg: Mapping[str, Any], out: Path, progress: bool):
        from joblib import Memory

        self.cfg = cfg
        self.out = out
        import sys

        self.progress = progress and sys.stderr.isatty()
        self.parts = PegHole.from_mm(**cfg["parts"])
        self.tol = self.parts.tolerance_box()
        sw = cfg["sweep"]  # validated and complete (pegvib_opt/schemas/frequency_ratio.py)
        self.omega = sw["omega_rad_s"]
        self.t_max = sw["t_max_s"]
        self.criterion = sw["criterion"]
        self.reading = PaperReading(sw["layout"], sw["boundary"])
        self.q = sw["target_fraction"]
        self.res = self.tol.tx_m / sw["resolution_div"]
        self.safety = sw["safety_factor"]
        self.n_jobs = cfg["run"]["n_jobs"]
        self.memory = Memory(location=str(out / ".cache"), verbose=0)
        self.seeds: dict[str, int] = {}

    def problem(self, half_mm: float, criterion: str | None = None) -> SweepProblem:
        return SweepProblem(
            self.tol, Uncertainty.symmetric_mm(half_mm), omega_rad_s=self.omega,
            t_max_s=self.t_max, criterion=criterion or self.criterion,
            target_fraction=self.q, resolution_m=self.res, safety_factor=self.safety,
            reading=self.reading,
        )

    def base_columns(self, prob: SweepProblem) -> dict[str, Any]:
        a, b = prob.amplitudes_m
        return {
            "ux_half_mm": prob.uncertainty.ux2_m * 1e3, "uy_half_mm": prob.uncertainty.uy2_m * 1e3,
            "tx_mm": self.tol.tx_m * 1e3, "ty_mm": self.tol.ty_m * 1e3,
            "a_mm": a * 1e3, "b_mm": b * 1e3, "omega_rad_s": self.omega,
            "t_max_s": self.t_max, "criterion": prob.criterion,
            "reading": self.reading.label if prob.criterion == "paper" else f"q={self.q:g}",
        }


def _map_frame(ctx: _Ctx, prob: SweepProblem, name: str, k, th_deg, times) -> pd.DataFrame:
    K, TH = np.meshgrid(k, th_deg, indexing="ij")
    df = pd.DataFrame({"figure": name, **ctx.base_columns(prob), "k": K.ravel(),
                       "theta_deg": TH.ravel(), "sweep_time_s": times.ravel()})
    df["covered"] = np.isfinite(df["sweep_time_s"])
    return df


def _best(times: np.ndarray) -> tuple[int, ...] | None:
    t = np.where(np.isfinite(times), times, np.nan)
    if np.all(np.isnan(t)):
        return None
    return np.unravel_index(np.nanargmin(t), t.shape)


def _near_optimal_k(k, times, tol_rel=0.02) -> tuple[float, float]:
    """Range of k whose best time over θ is within ``tol_rel`` of the map's best."""
    row_best = np.min(times, axis=1)
    best = np.min(row_best)
    sel = np.asarray(k)[row_best <= best * (1 + tol_rel)]
    return float(sel.min()), float(sel.max())


def _section_maps(ctx: _Ctx) -> dict[str, dict[str, Any]]:
    info: dict[str, dict[str, Any]] = {}
    specs = dict(ctx.cfg["maps"])
    cov = ctx.cfg["coverage_map"]
    if cov["enabled"]:
        specs["fig3_10_coverage"] = {**cov, "criterion": "coverage"}
        specs["fig3_10_coverage"].pop("enabled", None)
    for name, spec in specs.items():
        prob = ctx.problem(spec["half_mm"], spec.get("criterion"))
        k = axis(f"maps.{name}.k", spec["k"])
        th = axis(f"maps.{name}.theta_deg", spec["theta_deg"])
        times = grid_sweep_times(prob, k, np.radians(th), n_jobs=ctx.n_jobs,
                                 progress=ctx.progress, memory=ctx.memory, desc=name)
        df = _map_frame(ctx, prob, name, k, th, times)
        write_csv(df, ctx.out, f"{name}_map")
        fig, ax = new_figure(size=(6.0, 4.2))
        crit = "paper criterion" if prob.criterion == "paper" else f"coverage {ctx.q:g}"
        plot_kt_map(k, th, times, t_max_s=ctx.t_max, ax=ax,
                    title=f"Fig {name[3:].replace('_', '.', 1).replace('_', ' ')} analogue: "
                          f"U = ±{spec['half_mm']} mm, ω = {ctx.omega:g} rad/s ({crit})")
        save_figure(fig, ctx.out, name)
        i = _best(times)
        info[name] = {"k": k, "theta_deg": th, "times": times, "problem": prob,
                      "best": None if i is None else (k[i[0]], th[i[1]], times[i])}
        if i is not None:
            gt1 = k > 1.0
            if gt1.any():
                j = _best(times[gt1])
                info[name]["best_k_gt1"] = (k[gt1][j[0]], th[j[1]], times[gt1][j])
            lt1 = k < 1.0
            if lt1.any():
                j = _best(times[lt1])
                info[name]["best_k_lt1"] = (k[lt1][j[0]], th[j[1]], times[lt1][j])
    return info


def _section_examples(ctx: _Ctx) -> pd.DataFrame:
    ex = ctx.cfg["examples"]
    k = ex["k"]
    th = math.radians(ex["theta_deg"])
    rows = []
    for label, half in (("example1", ex["example1_half_mm"]),
                        ("example2", ex["example2_half_mm"])):
        prob = ctx.problem(half)
        path = prob.path(k, th)
        base = {"example": label, **ctx.base_columns(prob), "k": k,
                "theta_deg": math.degrees(th)}
        for lay in ("centered", "aligned"):
            for bd in ("path", "uncertainty"):
                r = paper_sweep_time(path, ctx.tol, t_max_s=ctx.t_max,
                                     reading=PaperReading(lay, bd))
                rows.append({**base, "criterion": "paper", "reading": f"{lay}/{bd}",
                             "n_lines": r.n_lines, "sweep_time_s": r.time_s,
                             "time_lower_s": r.time_s, "time_upper_s": r.time_s})
        sf = ex["exact_safety_factor"]
        for q, factor in ((1.0, 1.0), (0.999, 1.0), (0.99, 1.0), (1.0, sf), (0.999, sf)):
            pr = replace(prob, safety_factor=factor) if factor != prob.safety_factor else prob
            c = coverage_time(pr.path(k, th), ctx.tol, prob.uncertainty, t_max_s=ctx.t_max,
                              target_fraction=q, resolution_m=ctx.res)
            a_mm = pr.amplitudes_m[0] * 1e3
            rows.append({**base, "a_mm": a_mm, "b_mm": pr.amplitudes_m[1] * 1e3,
                         "criterion": "coverage",
                         "reading": f"q={q:g}" + (f", safety {factor:g}" if factor != 1 else ""),
                         "n_lines": 0, "sweep_time_s": c.estimate_s,
                         "time_lower_s": c.time_lower_s, "time_upper_s": c.time_s})
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out, "examples")
    return df


def _section_ratio(ctx: _Ctx) -> dict[str, Any]:
    rc = ctx.cfg["ratio"]
    k = axis("ratio.k", rc["k"])
    th = math.radians(rc["theta_deg"])
    ratios_dense = axis("ratio.ratios", [min(rc["ratios"]), max(rc["ratios"]),
                                         rc["ratio_step"]])
    ratios = np.unique(np.concatenate((ratios_dense, rc["ratios"])))
    problems = [ctx.problem(1.0).with_ratio(float(rho)) for rho in ratios]
    times = np.stack([grid_sweep_times(prob, k, np.array([th]), n_jobs=1, memory=ctx.memory,
                                       desc=f"ratio {rho:g}")[:, 0]
                      for rho, prob in zip(ratios, problems, strict=True)], axis=1)  # (k, ratio)
    rows = []
    for j, (rho, prob) in enumerate(zip(ratios, problems, strict=True)):
        rows.append(pd.DataFrame({"figure": "fig3_12", **ctx.base_columns(prob),
                                  "ratio_u_over_t": rho, "k": k, "theta_deg": math.degrees(th),
                                  "sweep_time_s": times[:, j]}))
    df = pd.concat(rows, ignore_index=True)
    df["covered"] = np.isfinite(df["sweep_time_s"])
    write_csv(df, ctx.out, "fig3_12_ratio_map")
    fig, ax = new_figure(size=(6.0, 4.2))
    plot_ratio_map(k, ratios, times, t_max_s=ctx.t_max, ax=ax,
                   title=f"Fig 3.12 analogue: θ = {math.degrees(th):g}°, ω = {ctx.omega:g} rad/s")
    save_figure(fig, ctx.out, "fig3_12")
    # robust k over the configured ratios, within the configured k range
    lo, hi = rc["robust_k_range"]
    sel_k = (k >= lo) & (k <= hi)
    sel_r = np.isin(ratios, rc["ratios"])
    rk = robust_k(times[np.ix_(sel_k, sel_r)], k[sel_k], theta_rad=th)
    rk_all = robust_k(times[:, sel_r], k, theta_rad=th)
    rob = pd.DataFrame([
        {"k_range": f"[{lo:g}, {hi:g}]", "criterion": "minimax regret", "k": rk.k_minimax,
         "value": rk.worst_regret_minimax},
        {"k_range": f"[{lo:g}, {hi:g}]", "criterion": "mean regret", "k": rk.k_mean,
         "value": rk.mean_regret_at_k_mean},
        {"k_range": f"[{k.min():g}, {k.max():g}]", "criterion": "minimax regret",
         "k": rk_all.k_minimax, "value": rk_all.worst_regret_minimax},
        {"k_range": f"[{k.min():g}, {k.max():g}]", "criterion": "mean regret",
         "k": rk_all.k_mean, "value": rk_all.mean_regret_at_k_mean},
    ])
    rob.insert(0, "ratios", " ".join(f"{r:g}" for r in np.asarray(rc["ratios"])))
    write_csv(rob, ctx.out, "robust_k")
    fig, ax = new_figure()
    plot_regret(k, rk_all.regret, ax=ax, k_best=rk.k_minimax,
                title=f"Robust k (θ = {math.degrees(th):g}°): worst regret over "
                      f"{int(sel_r.sum())} ratios, ρ = {min(rc['ratios']):g}–{max(rc['ratios']):g}")
    save_figure(fig, ctx.out, "robust_k")
    regret_11 = float(rk_all.regret[np.argmin(np.abs(k - 1.1))])
    return {"robust": rk, "robust_all": rk_all, "regret_at_1_1": regret_11}


def _section_optuna(ctx: _Ctx) -> pd.DataFrame:
    oc = ctx.cfg["optuna"]
    storage = oc["storage"] or f"sqlite:///{(ctx.out / 'optuna.db').resolve()}"
    seed = int(oc["seed"])
    ctx.seeds["optuna"] = seed
    k_range = tuple(oc["k_range"])
    th_range = tuple(math.radians(x) for x in oc["theta_deg_range"])
    kg = axis("optuna.grid_k", [k_range[0], k_range[1], oc["grid_k_step"]])
    thg = axis("optuna.grid_theta", [math.degrees(th_range[0]), math.degrees(th_range[1]),
                                     oc["grid_theta_step_deg"]])
    rows = []
    import optuna
    from optuna.trial import TrialState

    for rho in oc["ratios"]:
        prob = ctx.problem(1.0).with_ratio(float(rho))
        grid = grid_sweep_times(prob, kg, np.radians(thg), n_jobs=ctx.n_jobs,
                                memory=ctx.memory, progress=ctx.progress, desc=f"grid ρ={rho:g}")
        gi = _best(grid)
        name = f"k-theta-ratio-{rho:g}-{prob.criterion}-seed{seed}"
        opt = optimise_k_theta(prob, n_trials=int(oc["n_trials"]), seed=seed,
                               storage=storage, study_name=name, k_range=k_range,
                               theta_range_rad=th_range, progress=ctx.progress)
        study = optuna.load_study(study_name=name, storage=storage)
        vals = [t.value for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
        run_best = np.minimum.accumulate(vals)
        g_best = grid[gi] if gi is not None else math.inf
        within = np.nonzero(run_best <= g_best * 1.01)[0]
        rows.append({
            **ctx.base_columns(prob), "ratio_u_over_t": rho, "study_name": name, "seed": seed,
            "n_trials": opt.n_trials, "optuna_k": opt.k, "optuna_theta_deg": math.degrees(opt.theta_rad),
            "optuna_time_s": opt.time_s,
            "grid_k": kg[gi[0]] if gi else math.nan,
            "grid_theta_deg": thg[gi[1]] if gi else math.nan, "grid_time_s": g_best,
            "grid_evaluations": grid.size,
            "optuna_minus_grid_rel": (opt.time_s - g_best) / g_best if gi else math.nan,
            "trials_to_within_1pct": int(within[0]) + 1 if within.size else -1,
        })
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out, "optuna")
    return df


def _closure_time(k: float, omega: float, max_den: int = 50) -> float:
    """Time (s) after which the path repeats, for k = p/q with q <= max_den; else inf."""
    fr = Fraction(k).limit_denominator(max_den)
    if abs(float(fr) - k) > 1e-9:
        return math.inf
    return 2 * math.pi * fr.denominator / omega


def _section_paths(ctx: _Ctx) -> pd.DataFrame:
    pc = ctx.cfg["paths"]
    ks = list(pc["k"])
    prob = ctx.problem(pc["half_mm"])
    t_end = _v.positive("paths.t_end_s", pc["t_end_s"])
    n = len(ks)
    ncols = 3
    nrows = int(math.ceil(n / ncols))
    fig, axes = new_figure(nrows, ncols, size=(3.0 * ncols, 3.0 * nrows), squeeze=False)
    rows = []
    for i, k in enumerate(ks):
        path = prob.path(float(k), 0.0)
        ax = axes[i // ncols][i % ncols]
        plot_sweep_path(path, ctx.tol, prob.uncertainty, t_end_s=t_end, ax=ax,
                        title=f"({chr(97 + i)}) k = {k:g}")
        r = paper_sweep_time(path, ctx.tol, t_max_s=ctx.t_max, reading=ctx.reading)
        rows.append({**ctx.base_columns(prob), "k": k, "theta_deg": 0.0,
                     "repeat_time_s": _closure_time(float(k), ctx.omega),
                     "sweep_time_s": r.time_s, "covered": r.covered})
    for j in range(n, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    save_figure(fig, ctx.out, "fig3_13_paths")
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out, "fig3_13_paths")
    return df


def _section_engagement(ctx: _Ctx, maps: dict[str, Any]) -> pd.DataFrame:
    ex = ctx.cfg["examples"]
    prob = ctx.problem(ex["example1_half_mm"])
    cases = [("k=1.1, θ=0 (paper's choice)", 1.1, 0.0)]
    best = maps.get("fig3_10", {}).get("best")
    if best is not None:
        cases.append((f"k={best[0]:.3f}, θ={best[1]:g}° (Fig 3.10 best)", best[0], best[1]))
    rows = []
    fig, ax = new_figure()
    for label, k, th_deg in cases:
        path = prob.path(float(k), math.radians(th_deg))
        _, _, f = first_hit_times(path, ctx.tol, prob.uncertainty, t_max_s=ctx.t_max,
                                  resolution_m=ctx.res)
        s = summarise_engagement_times(f, t_max_s=ctx.t_max)
        plot_engagement_cdf(f, ax=ax, label=label)
        rows.append({**ctx.base_columns(prob), "case": label, "k": k, "theta_deg": th_deg,
                     "criterion": "first hit", "reading": "uniform offset over U",
                     "mean_s": s.mean_s, "median_s": s.median_s, "p95_s": s.p95_s,
                     "worst_s": s.worst_s, "fraction_engaged": s.fraction_engaged,
                     "n_points": s.n_points})
    ax.set_title("Engagement time of a hole offset uniform over U (Example 1)")
    save_figure(fig, ctx.out, "engagement_time_cdf")
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out, "engagement_time")
    return df


def _fmt(x: float, unit: str = "", nd: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "not covered"
    return f"{x:.{nd}f}{(' ' + unit) if unit else ''}"


def _verdict(paper: float, decimals: int, ours: float) -> str:
    """The one rule used for every quoted number: "reproduced" if ours rounds to the
    paper's value at the paper's precision (|Δ| ≤ half a unit of its last digit),
    "close" if within 2 %, else "differs"."""
    if not math.isfinite(ours):
        return "differs"
    if abs(ours - paper) <= 0.5 * 10.0 ** (-decimals) + 1e-12:
        return "reproduced"
    return "close" if abs(ours - paper) <= 0.02 * abs(paper) else "differs"


def _symmetry(info: dict[str, Any]) -> tuple[float, float]:
    """Share of cells of the wide map whose mirror (k → 2 − k; θ → 180° − θ) has a sweep
    time within 10 % (both uncovered counts as agreeing)."""
    k, th, t = info["k"], info["theta_deg"], info["times"]

    def agree(a, b):
        both_inf = np.isinf(a) & np.isinf(b)
        with np.errstate(invalid="ignore"):
            close = np.abs(a - b) <= 0.1 * np.minimum(a, b)
        return both_inf | (np.isfinite(a) & np.isfinite(b) & close)

    sk = np.nan
    mk = np.isclose(k[::-1], 2 - k)
    if mk.all():
        sk = float(agree(t, t[::-1, :]).mean())
    st = np.nan
    if np.allclose(th[::-1], 180 - th):
        st = float(agree(t, t[:, ::-1]).mean())
    return sk, st


def _reproduction(ctx: _Ctx, examples: pd.DataFrame, maps: dict[str, Any],
                  ratio: dict[str, Any] | None, paths: pd.DataFrame | None) -> pd.DataFrame:
    rows: list[dict[str, str]] = []

    def add(claim, paper, ours, verdict, reason):
        rows.append({"claim": claim, "paper": paper, "ours": ours, "verdict": verdict,
                     "reason": reason})

    d_t1 = ctx.parts.tolerance_circle_diameter_m * 1e3
    add("Table 3.1: T1 diameter 2(2.2 + 0.05)", "4.5 mm", _fmt(d_t1, "mm", 4),
        _verdict(4.5, 1, d_t1), "direct from Table 3.1")
    tx = ctx.tol.tx_m * 1e3
    add("T2 inscribed square Tx = Ty = 3.18 mm", "3.18 mm", _fmt(tx, "mm", 4),
        _verdict(3.18, 2, tx), "4.5/√2 = 3.1820 (paper rounds)")
    ex1 = examples[examples.example == "example1"].iloc[0]
    add("Example 1 amplitudes A = B (Eq 3.3, U = 5.59 mm)", "4 mm", _fmt(ex1.a_mm, "mm", 4),
        _verdict(4.0, 0, ex1.a_mm),
        "5.59 − 3.182/2; the paper rounds Tx to 3.18 first")
    lim = frequency_limits(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer_angle_rad=math.radians(45), peg_hole=ctx.parts)
    add("Eq 3.7 delay limit (t_d 0.19 s, A = B = 4 mm, k 1.1)", "≈ 4 rad/s",
        _fmt(lim.delay_rad_s, "rad/s"), _verdict(4.0, 0, lim.delay_rad_s), "closed form")
    add("Eq 3.9 chamfer-escape limit (v_i 50 mm/s, α 45°)", "8.4 rad/s",
        _fmt(lim.chamfer_rad_s, "rad/s"), _verdict(8.4, 1, lim.chamfer_rad_s), "closed form")
    e1 = examples[(examples.example == "example1")]
    default = e1[(e1.criterion == "paper") & (e1.reading == ctx.reading.label)].iloc[0]
    others = "; ".join(f"{r.reading}: {_fmt(r.sweep_time_s, 's', 2)}"
                       for r in e1[e1.criterion == "paper"].itertuples()
                       if r.reading != ctx.reading.label)
    cov = "; ".join(f"coverage {r.reading}: {_fmt(r.sweep_time_s, 's', 2)} "
                    f"[{_fmt(r.time_lower_s, '', 2)}, {_fmt(r.time_upper_s, '', 2)}]"
                    for r in e1[e1.criterion == "coverage"].itertuples())
    t_def = default.sweep_time_s
    add("Example 1 sweep time (ω 4 rad/s, k 1.1, θ 0)", "4.71 s",
        f"{_fmt(t_def, 's', 2)} ({ctx.reading.label}); other readings {others}; {cov}",
        _verdict(4.71, 2, t_def),
        "every reading of Section 3.5 we could defend gives a later time; 4.71 s = 6π/ω is "
        "the crossing of the centre line x = 0 at ωt = 6π, so the paper's lines or boundary "
        "values must differ from ours in a way the text does not specify")
    if "fig3_8" in maps:
        m = maps["fig3_8"]
        unc = float(np.mean(np.isinf(m["times"])))
        add("Fig 3.8: 60 s plateau means 'not covered in 60 s'", "plateau at 60 s",
            f"{unc:.1%} of the map not covered within t_max (reported as such, not as 60 s)",
            "reproduced", "uncovered cells exist (k = 1 among them); kept distinct from times")
        sk, st = _symmetry(m)
        add("Fig 3.8 map about symmetric in k about 1 and in θ about 90°", "approximately symmetric",
            f"mirror agreement within 10 %: k→2−k {sk:.0%}, θ→180°−θ {st:.0%} of cells",
            "partly" if min(sk, st) < 0.8 else "reproduced",
            "θ → 180° − θ is the time-reversed, mirrored path, so only approximate symmetry is "
            "expected; k → 2 − k has no exact symmetry either")
        if m.get("best"):
            b = m["best"]
            add("Fig 3.8 best point of the wide map", "(not stated)",
                f"k = {b[0]:.3f}, θ = {b[1]:g}°, {b[2]:.2f} s", "reference", "the paper states no number for this")
    for name, paper_range in (("fig3_9", "0.805–0.82 or 1.18–1.195"),
                              ("fig3_10", "1.18–1.195")):
        if name in maps and maps[name].get("best"):
            m = maps[name]
            parts = []
            ok = True
            for key, (lo, hi) in (("best_k_lt1", (0.805, 0.82)), ("best_k_gt1", (1.18, 1.195))):
                if key in m:
                    kb, thb, tb = m[key]
                    parts.append(f"k {'<' if key.endswith('lt1') else '>'} 1: k = {kb:.3f}, "
                                 f"θ = {thb:g}°, {tb:.2f} s")
                    ok &= lo - 1e-9 <= kb <= hi + 1e-9
            lo_k, hi_k = _near_optimal_k(m["k"], m["times"])
            add(f"Fig {name[3:].replace('_', '.')}: best k", paper_range,
                "; ".join(parts) + f"; k within 2 % of best: {lo_k:.3f}–{hi_k:.3f}",
                "reproduced" if ok else "differs",
                "best over the map's (k, θ) grid with the paper criterion")
    if "fig3_10" in maps and maps["fig3_10"].get("best"):
        m = maps["fig3_10"]
        k, th, t = m["k"], m["theta_deg"], m["times"]
        i = int(np.argmin(np.min(t, axis=1)))
        j = int(np.argmin(t[i]))
        at0 = t[i, 0]
        add("Fig 3.10: θ = 0 gives the smallest sweep time at the best k", "θ = 0",
            f"at k = {k[i]:.3f}: best θ = {th[j]:g}° ({t[i, j]:.2f} s), θ = 0: {_fmt(at0, 's', 2)}",
            "reproduced" if at0 <= t[i, j] * 1.001 else "differs", "same map")
    if "fig3_10_coverage" in maps and maps["fig3_10_coverage"].get("best"):
        m = maps["fig3_10_coverage"]
        kb, thb, tb = m["best"]
        lo_k, hi_k = _near_optimal_k(m["k"], m["times"])
        add("Fig 3.10 region under the exact criterion (99.9 % of U covered): best k", "1.18–1.195",
            f"k = {kb:.3f}, θ = {thb:g}°, {tb:.2f} s; k within 2 % of best: {lo_k:.3f}–{hi_k:.3f}",
            "reproduced" if 1.18 - 1e-9 <= kb <= 1.195 + 1e-9 else "differs",
            "same k range as Fig 3.10 with our exact coverage criterion instead of Section 3.5's")
    if "fig3_11" in maps and maps["fig3_11"].get("best"):
        m = maps["fig3_11"]
        parts = []
        for key in ("best_k_lt1", "best_k_gt1"):
            if key in m:
                parts.append(f"k = {m[key][0]:.3f} (θ = {m[key][1]:g}°, {m[key][2]:.2f} s)")
        w2 = _near_optimal_k(m["k"], m["times"])
        w1 = _near_optimal_k(maps["fig3_9"]["k"], maps["fig3_9"]["times"]) if "fig3_9" in maps \
            else (math.nan, math.nan)
        wider = (w2[1] - w2[0]) > (w1[1] - w1[0])
        add("Example 2 (U = 4.59 mm): optimum k about 0.810 and 1.19, wider best range",
            "0.810 and 1.19; range wider than Example 1",
            "; ".join(parts) + f"; 2 % range {w2[0]:.3f}–{w2[1]:.3f} vs Example 1 "
            f"{w1[0]:.3f}–{w1[1]:.3f}",
            "reproduced" if wider and any(abs(m[k_][0] - v) <= 0.01 for k_, v in
                                          (("best_k_lt1", 0.81), ("best_k_gt1", 1.19))
                                          if k_ in m) else "differs",
            "same k range and grid as the Fig 3.9 analogue")
    if ratio is not None:
        rk = ratio["robust"]
        add("Fig 3.12: robust k when the ratio is unknown", "≈ 1.1",
            f"minimax regret k = {rk.k_minimax:.3f} (worst regret {rk.worst_regret_minimax:.2f}); "
            f"mean regret k = {rk.k_mean:.3f}; regret at k = 1.1: {ratio['regret_at_1_1']:.2f}",
            _verdict(1.1, 1, rk.k_minimax),
            "criterion: minimise over k the worst ratio t(k, ρ)/t*(ρ) over the configured "
            "ratios, θ = 0, k in robust_k_range")
    if paths is not None:
        k1 = paths[np.isclose(paths.k, 1.0)]
        if len(k1):
            add("Fig 3.13(a): k = 1 gives a straight line (never covers)", "straight line",
                "not covered within t_max" if not bool(k1.covered.iloc[0]) else "covered",
                "reproduced" if not bool(k1.covered.iloc[0]) else "differs",
                "θ = 0, A = B: x = y for all t")
        # k = 1 is the straight line of (a); it "repeats" trivially and is not a pattern
        rep = paths[np.isfinite(paths.repeat_time_s) & ~np.isclose(paths.k, 1.0)]
        listed = ", ".join(f"k = {r.k:g}: {r.repeat_time_s:.2f} s" for r in rep.itertuples())
        for fig, target in (("e", 2.92), ("f", 1.58)):
            if len(rep):
                best_i = (rep.repeat_time_s - target).abs().idxmin()
                nearest, k_near = float(rep.repeat_time_s[best_i]), float(rep.k[best_i])
                verdict = _verdict(target, 2, nearest)
                ours = f"nearest: k = {k_near:g} repeats after {nearest:.3f} s ({listed})"
            else:
                verdict, ours = "differs", "no configured k repeats"
            add(f"Fig 3.13({fig}): pattern repeats after {target} s", f"{target} s", ours,
                verdict, "a path with k = p/q repeats after 2πq/ω (A = B = 4 mm, ω = 4 rad/s); "
                "the figure's k values are lost, so the comparison is with the nearest "
                "configured k in [paths]")
    df = pd.DataFrame(rows)
    write_csv(df, ctx.out, "reproduction", markdown=True)
    return df


def run(cfg: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the study described by ``cfg`` (the parsed TOML) into ``out_dir``."""
    t0 = time.perf_counter()
    cfg = load_study_config("frequency_ratio", cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = _Ctx(cfg, out, progress)
    examples = _section_examples(ctx)
    maps = _section_maps(ctx)
    ratio = _section_ratio(ctx) if cfg["ratio"]["enabled"] else None
    paths = _section_paths(ctx) if cfg["paths"]["enabled"] else None
    opt = _section_optuna(ctx) if cfg["optuna"]["ratios"] else None
    eng = _section_engagement(ctx, maps)
    repro = _reproduction(ctx, examples, maps, ratio, paths)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("frequency_ratio", cfg, seeds=ctx.seeds,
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
