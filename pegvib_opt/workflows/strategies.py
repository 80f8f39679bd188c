"""Workflow of ``make study-strategies``: which search pattern, with which parameters,
gives the shortest engagement time for a given uncertainty/tolerance ratio and robot?

For every limit set × ratio U/T × family (Lissajous, spiral, raster, a user's
waypoints) Optuna tunes the family's parameters for the chosen figure of the exact
first-hit field (seeded, resumable on an SQLite storage in the output folder); the
best path's mean / median / P95 / coverage times with their brackets, their ratios
to the physical lower bound, and (for the bench cells) the chapter-4 bench's
success rate and times go into ``comparison.csv``. Figures: engagement-time CDFs
per family, each best path over U and T, P95 against the ratio. The paper's own
choice (Lissajous, k = 1.1, θ = 0, ω = 4 rad/s) is evaluated on the same footing
and judged in ``reproduction.csv`` (:mod:`pegvib_opt.claims`).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._figures import house_style
from .._tables import write_csv
from ..errors import ParameterError
from ..paths import LissajousDesign, Scene
from ..runs.optuna_storage import shared_storage as _storage
from ..runs.provenance import Provenance, write_provenance
from ..schemas import load_study_config, study_defaults
from ..schemas.strategies import Ctx
from ..search.frequency_search import uncertainty_for_ratio
from ..strategies.claims import strategy_claims
from ..strategies.evaluate import (
    StrategyObjective,
    evaluate_path,
    optimise_strategy,
    verify_optimum,
)
from ..strategies.figure_section import section_figures
from ..strategies.pareto_section import section_multi
from ..strategies.rows import figure_columns, params_text
from ..strategies.tables import csv_ready

__all__ = ["run", "main", "DEFAULTS"]

#: the defaults of the study file: its schema's (the one source)
DEFAULTS: dict[str, Any] = study_defaults("strategies")

# ------------------------------------------------------------------------------ cells
def _cell(cfg: dict[str, Any], out: str, limits: str, ratio: float, family: str) -> dict:
    """One (limit set, ratio, family): tune, then the best path's bracketed figures.
    A pure function of its arguments (run in a joblib worker)."""
    ctx = Ctx(cfg, Path(out))
    scene = ctx.scene(ratio, limits)
    fixed: dict[str, Any] = {}
    enqueue: list[dict[str, Any]] = []
    t_min = min(ctx.tol.tx_m, ctx.tol.ty_m)
    if family == "waypoints":
        fixed["points_m"] = ctx.waypoints(ratio)
    elif family == "spiral":  # the practitioners' default: pitch = tolerance, full speed
        enqueue.append({"pitch_m": t_min, "speed_m_s": scene.limits.design_speed_m_s,
                        "mode": "linear", "overshoot": 1.0, "start_angle_rad": 0.0})
    elif family == "raster":
        enqueue.append({"spacing_m": t_min, "orientation_rad": 0.0,
                        "speed_m_s": scene.limits.design_speed_m_s, "extend_m": 0.0})
    elif family == "lissajous":
        enqueue.append({"k": 1.1, "theta_rad": 0.0, "safety_factor": 1.0})
    obj = StrategyObjective(family, scene, objective=ctx.objective, t_max_s=ctx.t_max,
                            target_fraction=ctx.q, resolution_m=ctx.res, fixed=fixed)
    name = f"{family}-{limits}-ratio{ratio:g}-{ctx.objective}-seed{ctx.seed}"
    try:
        opt = optimise_strategy(obj, n_trials=int(cfg["optuna"]["n_trials"]), seed=ctx.seed,
                                storage=_storage(ctx.storage), study_name=name,
                                enqueue=enqueue)
    except ParameterError as exc:  # e.g. the user's waypoints leave U at this ratio
        return {"row": _base(ctx, limits, ratio, family, "optimised") | {"note": str(exc)},
                "path": None}
    row = _base(ctx, limits, ratio, family, "optimised")
    row |= {"study_name": name, "n_trials": opt.n_trials,
            "params": params_text(opt.params), "note": ""}
    if opt.figures is None:
        row["note"] = "no trial met the limits"
        return {"row": row, "path": None}
    params, path, figs = opt.params, opt.path, opt.figures
    oc = cfg["optuna"]
    if int(oc["verify_starts"]) + int(oc["verify_local"]) > 0:
        ver = verify_optimum(obj, opt.params, opt.value, n_starts=int(oc["verify_starts"]),
                             n_local=int(oc["verify_local"]), seed=ctx.seed)
        if ver.params != opt.params:
            params = ver.params
            path, figs = obj.evaluate(params, bracket=True)
        row |= {"params": params_text(params), "tuner_objective_s": _inf_none(opt.value, ctx),
                "verified_objective_s": _inf_none(ver.value, ctx),
                "gap_pct": ver.gap * 100.0, "residual_gap_pct": ver.residual_gap * 100.0,
                "best_found_by": ver.found_by,
                "verify_evaluations": ver.n_evaluations}
    row |= _figure_columns(ctx, path, scene, figs)
    row |= _export_recheck(path, scene, ctx)
    if not figs.complete:
        row["note"] = (f"no design searched all of U within t_max (the best searches "
                       f"{figs.fraction_searched:.1%}): no complete-coverage figure")
    return {"row": row, "path": path, "params": params}


def _export_recheck(path, scene: Scene, ctx: Ctx) -> dict[str, Any]:
    """The design as ``export-path`` writes it (500 Hz samples over one pass, or over the
    trial for a periodic path) re-checked against every limit on those samples."""
    from ..paths.export import check_samples, sample_path

    periodic = not math.isfinite(getattr(path, "duration_s", math.inf))
    rep = check_samples(sample_path(path, rate_hz=500.0,
                                    t_end_s=ctx.t_max if periodic else None), scene.limits)
    return {"export_limits_ok": rep.ok,
            "export_violations": "; ".join(rep.violations())}


def _inf_none(v: float, ctx: Ctx) -> float:
    """An objective value as a time: a penalty score (>= t_max) is 'not reached' (inf)."""
    return float(v) if v < ctx.t_max else math.inf


def _base(ctx, limits, ratio, family, case) -> dict[str, Any]:
    u = uncertainty_for_ratio(ratio, ctx.tol)
    lim = ctx.limits[limits]
    return {"limits": limits, "ratio_u_over_t": ratio, "family": family, "case": case,
            "objective": ctx.objective, "ux_half_mm": u.ux2_m * 1e3, "tx_mm": ctx.tol.tx_m * 1e3,
            "design_speed_mm_s": lim.design_speed_m_s * 1e3,
            "binding_speed_limit": lim.binding_speed_limit, "t_max_s": ctx.t_max}


def _paper_case(ctx: Ctx) -> dict:
    pc = ctx.cfg["paper"]
    limits = pc["limits"] if pc["limits"] in ctx.limits else next(iter(ctx.limits))
    scene = ctx.scene(ctx.main_ratio, limits)
    d = LissajousDesign(k=pc["k"], theta_rad=math.radians(pc["theta_deg"]),
                        omega_rad_s=pc["omega_rad_s"])
    path = d.build(scene)
    rep = scene.limits.report(path, t_end_s=ctx.t_max)
    row = _base(ctx, limits, ctx.main_ratio, "lissajous", "paper choice")
    row |= {"params": json.dumps({"k": pc["k"], "theta_deg": pc["theta_deg"],
                                  "omega_rad_s": pc["omega_rad_s"]}),
            "note": "; ".join(rep.violations()) or "", "n_trials": 0, "study_name": ""}
    fig = evaluate_path(path, scene, t_max_s=ctx.t_max, target_fraction=ctx.q,
                        resolution_m=ctx.res)
    row |= _figure_columns(ctx, path, scene, fig)
    return {"row": row, "path": path, "scene": scene, "figures": fig, "report": rep}


def _figure_columns(ctx: Ctx, path, scene: Scene, fig) -> dict[str, Any]:
    return figure_columns(path, scene, fig, gauss=ctx.gauss, t_max_s=ctx.t_max,
                          target_fraction=ctx.q, resolution_m=ctx.res)


# --------------------------------------------------------------------------- sections
def _section_compare(ctx: Ctx) -> tuple[pd.DataFrame, dict]:
    from joblib import Parallel, delayed

    _storage(ctx.storage)  # create the schema once, before the workers race to do it

    cells = [(lim, r, fam) for lim in ctx.limits for r in ctx.ratios for fam in ctx.families]
    res = Parallel(n_jobs=ctx.n_jobs, backend="loky")(
        delayed(_cell)(ctx.cfg, str(ctx.out), lim, r, fam) for lim, r, fam in cells)
    rows = [r["row"] for r in res]
    bests = {cell: r for cell, r in zip(cells, res, strict=True)}
    return pd.DataFrame(rows), bests


def _write_best_designs(ctx: Ctx, df: pd.DataFrame, bests: dict) -> None:
    """``best_designs.json``: each cell's best design in SI (what ``pegvib-opt export-path
    --from-study`` reads), with its scene and limits."""
    from ..paths.export import _limits_si

    out = []
    for (limits, ratio, fam), r in bests.items():
        if r.get("path") is None:
            continue
        scene = ctx.scene(ratio, limits)
        u, t = scene.uncertainty, scene.tolerance
        params = {k: (np.asarray(v).tolist() if k == "points_m" else v)
                  for k, v in r["params"].items()}
        row = r["row"]
        out.append({"family": fam, "limits": limits, "ratio_u_over_t": ratio,
                    "main_ratio": ratio == ctx.main_ratio, "params": params,
                    "p95_s": _finite_or_none(row.get("p95_s")), "limits_si": _limits_si(scene.limits),
                    "scene": {"ux1_m": u.ux1_m, "ux2_m": u.ux2_m, "uy1_m": u.uy1_m,
                              "uy2_m": u.uy2_m, "tx_m": t.tx_m, "ty_m": t.ty_m,
                              "trial_s": scene.trial_s}})
    (ctx.out / "best_designs.json").write_text(
        json.dumps(out, indent=1, allow_nan=False, default=float) + "\n")


def _finite_or_none(v):
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def _claims(ctx: Ctx, df: pd.DataFrame, paper: dict) -> pd.DataFrame:
    out = strategy_claims(ctx.parts, list(ctx.limits), df, paper["row"],
                          paper["scene"].limits, paper["report"], main_ratio=ctx.main_ratio,
                          target_fraction=ctx.q)
    write_csv(out, ctx.out, "reproduction", markdown=True)
    return out


def run(cfg: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the study described by ``cfg`` (the parsed TOML) into ``out_dir``."""
    t0 = time.perf_counter()
    merged = load_study_config("strategies", cfg)  # validated, every default filled
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Ctx(merged, out)
    from ..runs import log

    log.plan(["families"] + ["bench"] * merged["bench"]["enabled"] + ["figures", "claims"])
    log.stage("families")
    df, bests = _section_compare(ctx)
    _write_best_designs(ctx, df, bests)
    paper = _paper_case(ctx)
    df = pd.concat([df, pd.DataFrame([paper["row"]])], ignore_index=True)
    bench = None
    with house_style():  # every artist in the house style, not only the axes
        if merged["bench"]["enabled"]:
            from ..strategies.bench_section import section_bench

            log.stage("bench")
            df, bench = section_bench(ctx, df, bests, paper)
        log.stage("figures")
        write_csv(csv_ready(df), out, "comparison", markdown=False)
        pareto = section_multi(ctx)
        section_figures(ctx, df, bests, paper)
    log.stage("claims")
    repro = _claims(ctx, df, paper)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("strategies", merged,
                                           seeds={"optuna": ctx.seed,
                                                  "bench": int(merged["bench"]["seed"])},
                                           wall_time_s=wall))
    return {"comparison": df, "pareto": pareto, "reproduction": repro, "bench": bench,
            "wall_time_s": wall}


def _summary(res: Mapping[str, Any]) -> str:
    df = res["comparison"]
    cols = [c for c in ("limits", "ratio_u_over_t", "family", "case", "p95_s", "p95_over_bound",
                        "gap_pct", "fraction_searched", "capture_fraction", "p95_partial_s",
                        "bench_success", "bench_p95_s") if c in df]
    out = df[cols].sort_values(["limits", "ratio_u_over_t", "p95_s", "family"])
    return ("families ranked by P95 given complete coverage (inf: part of U never searched)\n"
            + out.to_string(index=False, float_format=lambda x: f"{x:.4g}"))


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/strategies.py`` and ``pegvib-opt study-strategies``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-strategies",
        description="Search strategies under robot limits: families x ratios x limit sets, "
        "Optuna, lower bound, bench Monte Carlo, reproduction of the paper's choice.",
        default_config="studies/strategies.toml", default_out="results/strategies", run=run,
        summary=_summary)
