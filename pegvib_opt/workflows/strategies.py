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

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .. import _validate as _v
from .._figures import STYLE, legend_outside, new_figure, save_figure
from .._tables import write_csv
from ..claims import ClaimsTable
from ..config import check_keys
from ..errors import ParameterError
from ..geometry import PegHole
from ..paths import LissajousDesign, RobotLimits, Scene
from ..provenance import Provenance, write_provenance
from ..search.frequency_search import uncertainty_for_ratio
from ..search.strategies import (
    OBJECTIVES,
    OffsetModel,
    StrategyObjective,
    evaluate_path,
    optimise_strategy,
)
from ..search.strategy_plots import family_color
from ..search.vibration import frequency_limits
from ._strategies_figures import limits_caption, section_figures
from ._strategies_tables import csv_ready

__all__ = ["run", "main", "DEFAULTS"]

DEFAULTS: dict[str, dict[str, Any]] = {
    "parts": {"hole_radius_mm": 12.7, "peg_radius_mm": 12.65, "chamfer_width_mm": 2.2,
              "chamfer_height_mm": 2.2},
    "study": {"families": ["lissajous", "spiral", "raster", "waypoints"],
              "ratios": [2.5, 3.516, 5.0], "main_ratio": 3.516, "objective": "p95",
              "target_fraction": 0.999, "t_max_s": 30.0, "resolution_div": 40,
              "gaussian_sigma_mm": 2.0},
    "limits": {"paper_bench": {}},
    "optuna": {"n_trials": 25, "seed": 0, "storage": "", "multi_objective": "p95-peak_speed"},
    "waypoints": {"points_mm": [[0.0, 0.0], [1.5, 0.0], [1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5],
                                [4.0, -1.5], [4.0, 4.0], [-4.0, 4.0], [-4.0, -4.0], [4.0, -4.0],
                                [4.0, -1.5]],
                  "csv": "", "reference_ratio": 3.516, "scale_with_ratio": True},
    "paper": {"k": 1.1, "theta_deg": 0.0, "omega_rad_s": 4.0, "limits": "paper_bench"},
    "bench": {"enabled": True, "n_trials": 1000, "paper_n_trials": 1000, "seed": 0,
              "limits": ["paper_bench"], "t_max_s": 15.0, "n_jobs": 2},
    "run": {"n_jobs": 2},
}

_LIMIT_KEYS = {"max_speed_mm_s", "max_accel_mm_s2", "max_jerk_mm_s3", "stop_delay_s",
               "sensor_rate_hz", "insertion_speed_mm_s", "stop_rule"}


def _merge(cfg: Mapping[str, Any]) -> dict[str, Any]:
    check_keys("study-strategies", cfg, DEFAULTS)
    out = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in DEFAULTS.items()}
    for sec, table in cfg.items():
        if not isinstance(table, Mapping):
            raise ParameterError(f"[{sec}] must be a table")
        if sec == "limits":
            out["limits"] = {}
            for name, lim in table.items():
                if not isinstance(lim, Mapping):
                    raise ParameterError(f"[limits.{name}] must be a table")
                check_keys(f"limits.{name}", lim, _LIMIT_KEYS)
                out["limits"][name] = dict(lim)
        else:
            check_keys(sec, table, DEFAULTS[sec])
            out[sec].update(table)
    if not out["limits"]:
        raise ParameterError("[limits] must define at least one limit set")
    return out


class _Ctx:
    def __init__(self, cfg: dict[str, Any], out: Path):
        self.cfg = cfg
        self.out = out
        self.parts = PegHole.from_mm(**cfg["parts"])
        self.tol = self.parts.tolerance_box()
        st = cfg["study"]
        self.families = list(st["families"])
        for fam in self.families:
            if fam not in ("lissajous", "spiral", "raster", "waypoints"):
                raise ParameterError(f"study.families: unknown family {fam!r}")
        self.ratios = [float(_v.positive("study.ratios", r)) for r in st["ratios"]]
        self.main_ratio = _v.positive("study.main_ratio", st["main_ratio"])
        if self.main_ratio not in self.ratios:
            self.ratios.append(self.main_ratio)
        self.objective = st["objective"]
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"study.objective must be one of {OBJECTIVES} "
                                 f"(got {self.objective!r})")
        self.q = _v.in_range("study.target_fraction", st["target_fraction"], 0.0, 1.0,
                             lo_open=True)
        self.t_max = _v.positive("study.t_max_s", st["t_max_s"])
        self.res = self.tol.tx_m / _v.positive("study.resolution_div", st["resolution_div"])
        sig = _v.nonnegative("study.gaussian_sigma_mm", st["gaussian_sigma_mm"])
        self.gauss = OffsetModel.gaussian_mm(sig) if sig > 0 else None
        self.limits = {name: RobotLimits.from_peg_hole(self.parts, name=name,
                                                       **_limit_si(name, kw))
                       for name, kw in cfg["limits"].items()}
        self.n_jobs = int(cfg["run"]["n_jobs"])
        oc = cfg["optuna"]
        self.storage = oc["storage"] or f"sqlite:///{(out / 'optuna.db').resolve()}"
        self.seed = int(oc["seed"])

    def scene(self, ratio: float, limits: str) -> Scene:
        return Scene(uncertainty_for_ratio(ratio, self.tol), self.tol, self.limits[limits])

    def waypoints(self, ratio: float) -> np.ndarray:
        wc = self.cfg["waypoints"]
        if wc["csv"]:
            from ..paths import read_waypoints_csv

            pts = read_waypoints_csv(wc["csv"])
        else:
            pts = _v.finite_array("waypoints.points_mm", wc["points_mm"]) * 1e-3
        if wc["scale_with_ratio"]:
            pts = pts * ratio / _v.positive("waypoints.reference_ratio", wc["reference_ratio"])
        return pts


def _limit_si(name: str, kw: Mapping[str, Any]) -> dict[str, Any]:
    conv = {"max_speed_mm_s": "max_speed_m_s", "max_accel_mm_s2": "max_accel_m_s2",
            "max_jerk_mm_s3": "max_jerk_m_s3", "insertion_speed_mm_s": "insertion_speed_m_s"}
    out = {}
    for k, v in kw.items():
        if v is None:  # unset in the schema: the RobotLimits default
            continue
        if k in conv:
            out[conv[k]] = _v.finite(f"limits.{name}.{k}", v) * 1e-3
        else:
            out[k] = v
    return out


# ------------------------------------------------------------------------------ cells
def _cell(cfg: dict[str, Any], out: str, limits: str, ratio: float, family: str) -> dict:
    """One (limit set, ratio, family): tune, then the best path's bracketed figures.
    A pure function of its arguments (run in a joblib worker)."""
    ctx = _Ctx(cfg, Path(out))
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
            "params": _params_text(opt.params), "note": ""}
    if opt.figures is None:
        row["note"] = "no trial met the limits"
        return {"row": row, "path": None}
    row |= _figure_columns(ctx, opt.path, scene, opt.figures)
    return {"row": row, "path": opt.path, "params": opt.params}


def _base(ctx, limits, ratio, family, case) -> dict[str, Any]:
    u = uncertainty_for_ratio(ratio, ctx.tol)
    lim = ctx.limits[limits]
    return {"limits": limits, "ratio_u_over_t": ratio, "family": family, "case": case,
            "objective": ctx.objective, "ux_half_mm": u.ux2_m * 1e3, "tx_mm": ctx.tol.tx_m * 1e3,
            "design_speed_mm_s": lim.design_speed_m_s * 1e3,
            "binding_speed_limit": lim.binding_speed_limit, "t_max_s": ctx.t_max}


def _params_text(params: Mapping[str, Any]) -> str:
    def conv(k, v):
        if k == "points_m":
            return len(v)
        if isinstance(v, float):
            return round(v * 1e3, 4) if k.endswith("_m") or k.endswith("_m_s") else round(v, 5)
        return v

    ren = {k: ("n_waypoints" if k == "points_m" else k[:-2] + "_mm" if k.endswith("_m") else k[:-4] + "_mm_s" if k.endswith("_m_s")
               else k) for k in params}
    return json.dumps({ren[k]: conv(k, v) for k, v in params.items()}, allow_nan=False)


def _figure_columns(ctx, path, scene, fig) -> dict[str, Any]:
    rep = scene.limits.report(path)
    cols = {**fig.to_dict(), **rep.to_dict(),
            "duration_s": getattr(path, "duration_s", math.inf),
            "starts_from_rest": bool(getattr(path, "starts_from_rest", True)),
            "chord_error_um": fig.chord_error_m * 1e6}
    if ctx.gauss is not None:
        g = evaluate_path(path, scene, offsets=ctx.gauss, t_max_s=ctx.t_max,
                          target_fraction=ctx.q, resolution_m=ctx.res,
                          bound=None)
        for name in ("mean", "median", "p95"):
            b = g.get(name)
            cols[f"gauss_{name}_s"] = b.estimate
            cols[f"gauss_{name}_lower_s"] = b.lower
            cols[f"gauss_{name}_upper_s"] = b.upper
            cols[f"gauss_{name}_over_bound"] = g.ratio(name)
        cols["gauss_offsets"] = g.offsets
    return cols


def _paper_case(ctx: _Ctx) -> dict:
    pc = ctx.cfg["paper"]
    limits = pc["limits"] if pc["limits"] in ctx.limits else next(iter(ctx.limits))
    scene = ctx.scene(ctx.main_ratio, limits)
    d = LissajousDesign(k=pc["k"], theta_rad=math.radians(pc["theta_deg"]),
                        omega_rad_s=pc["omega_rad_s"])
    path = d.build(scene)
    rep = scene.limits.report(path)
    row = _base(ctx, limits, ctx.main_ratio, "lissajous", "paper choice")
    row |= {"params": json.dumps({"k": pc["k"], "theta_deg": pc["theta_deg"],
                                  "omega_rad_s": pc["omega_rad_s"]}),
            "note": "; ".join(rep.violations()) or "", "n_trials": 0, "study_name": ""}
    fig = evaluate_path(path, scene, t_max_s=ctx.t_max, target_fraction=ctx.q,
                        resolution_m=ctx.res)
    row |= _figure_columns(ctx, path, scene, fig)
    return {"row": row, "path": path, "scene": scene, "figures": fig, "report": rep}


# --------------------------------------------------------------------------- sections
def _storage(url: str):
    """An Optuna storage for ``url``; SQLite with a long lock timeout, since two workers
    write their own studies into the same file."""
    import optuna

    if url.startswith("sqlite:"):
        return optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 120}})
    return url


def _section_compare(ctx: _Ctx) -> tuple[pd.DataFrame, dict]:
    from joblib import Parallel, delayed

    _storage(ctx.storage)  # create the schema once, before the workers race to do it

    cells = [(lim, r, fam) for lim in ctx.limits for r in ctx.ratios for fam in ctx.families]
    res = Parallel(n_jobs=ctx.n_jobs, backend="loky")(
        delayed(_cell)(ctx.cfg, str(ctx.out), lim, r, fam) for lim, r, fam in cells)
    rows = [r["row"] for r in res]
    bests = {cell: r for cell, r in zip(cells, res, strict=True)}
    return pd.DataFrame(rows), bests


def _section_multi(ctx: _Ctx) -> pd.DataFrame | None:
    spec = ctx.cfg["optuna"]["multi_objective"]
    if not spec:
        return None
    if spec not in ("p95-mean", "p95-peak_speed"):
        raise ParameterError(f"optuna.multi_objective must be '', 'p95-mean' or "
                             f"'p95-peak_speed' (got {spec!r})")
    second = spec.split("-", 1)[1]
    limits = next(iter(ctx.limits))
    scene = ctx.scene(ctx.main_ratio, limits)
    rows = []
    for fam in [f for f in ctx.families if f in ("spiral", "raster")]:
        obj = StrategyObjective(fam, scene, objective="p95", second=second, t_max_s=ctx.t_max,
                                target_fraction=ctx.q, resolution_m=ctx.res)
        name = f"{fam}-{limits}-ratio{ctx.main_ratio:g}-{spec}-seed{ctx.seed}"
        opt = optimise_strategy(obj, n_trials=int(ctx.cfg["optuna"]["n_trials"]),
                                seed=ctx.seed, storage=_storage(ctx.storage), study_name=name)
        for params, vals in opt.pareto:
            rows.append({"family": fam, "limits": limits, "ratio_u_over_t": ctx.main_ratio,
                         "study_name": name, "params": _params_text(params),
                         "p95_s": vals[0],
                         ("mean_s" if second == "mean" else "peak_speed_mm_s"):
                             vals[1] if second == "mean" else vals[1] * 1e3})
    df = pd.DataFrame(rows)
    write_csv(csv_ready(df), ctx.out, "pareto")
    if len(df):
        fig, ax = new_figure(width="two", aspect=0.4)
        col = "mean_s" if second == "mean" else "peak_speed_mm_s"
        for fam, g in df.groupby("family"):
            g = g.sort_values("p95_s")
            ax.plot(g["p95_s"], g[col], "o-", ms=3, label=fam, color=family_color(fam))
        ax.set_xlabel("P95 engagement time (s)")
        ax.set_ylabel("mean engagement time (s)" if second == "mean"
                      else "peak lateral speed (mm/s)")
        fig.suptitle(f"Pareto front of P95 against "
                     f"{'mean time' if second == 'mean' else 'peak lateral speed'}, U/T = "
                     f"{ctx.main_ratio:g}, offsets uniform over U;\n"
                     f"{limits_caption(ctx, limits)}")
        legend_outside(ax)
        save_figure(fig, ctx.out, "pareto")
    return df


def _claims(ctx: _Ctx, df: pd.DataFrame, paper: dict) -> pd.DataFrame:
    ct = ClaimsTable()
    lim = paper["scene"].limits
    norm = math.hypot(4e-3, 1.1 * 4e-3)
    ref = frequency_limits(a_m=4e-3, b_m=4e-3, k=1.1, delay_s=lim.stop_delay_s,
                           insertion_speed_m_s=lim.insertion_speed_m_s,
                           chamfer_angle_rad=lim.chamfer_angle_rad, peg_hole=ctx.parts)
    ct.number("Eq 3.7 delay limit from the generalised D/t_d (A = B = 4 mm, k 1.1)",
              paper_value=4.0, our_value=lim.delay_speed_limit_m_s / norm, unit="rad/s",
              decimals=0, reason=f"D/t_d = {lim.delay_speed_limit_m_s * 1e3:.2f} mm/s over "
              f"√(A²+(kB)²); Eq 3.7 itself gives {ref.delay_rad_s:.4f} rad/s")
    ct.number("Eq 3.9 chamfer-escape limit from v_i tan α (v_i 50 mm/s, α 45°)",
              paper_value=8.4, our_value=lim.chamfer_speed_limit_m_s / norm, unit="rad/s",
              decimals=1, reason=f"Eq 3.9 itself gives {ref.chamfer_rad_s:.4f} rad/s")
    rep = paper["report"]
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
    pr = paper["row"]
    ct.number("Example 1 sweep time (ω 4, k 1.1, θ 0) vs exact time to cover "
              f"{ctx.q:g} of U", paper_value=4.71, our_value=pr["coverage_s"], unit="s",
              decimals=2, our_decimals=2,
              reason=f"bracket [{pr['coverage_lower_s']:.2f}, {pr['coverage_upper_s']:.2f}] s; "
              f"P95 engagement {pr['p95_s']:.2f} s; the paper's 4.71 s is Section 3.5's "
              "line-crossing proxy, not coverage")
    for limits in ctx.limits:
        _claim_best(ct, ctx, df, pr, limits)
    out = ct.frame()
    write_csv(out, ctx.out, "reproduction", markdown=True)
    return out


def _claim_best(ct: ClaimsTable, ctx: _Ctx, df: pd.DataFrame, pr: Mapping[str, Any],
                limits: str) -> None:
    """Is the paper's k = 1.1 sweep an efficient pattern next to the best of each family
    under ``limits``? Judged on P95 of the first-hit field and, where the bench ran, on
    bench success too."""
    main = df[(df.case == "optimised") & (df.ratio_u_over_t == ctx.main_ratio)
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


def run(cfg: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the study described by ``cfg`` (the parsed TOML) into ``out_dir``."""
    t0 = time.perf_counter()
    merged = _merge(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = _Ctx(merged, out)
    df, bests = _section_compare(ctx)
    paper = _paper_case(ctx)
    df = pd.concat([df, pd.DataFrame([paper["row"]])], ignore_index=True)
    bench = None
    with plt.style.context(STYLE):  # every artist in the house style, not only the axes
        if merged["bench"]["enabled"]:
            from ._strategies_bench import section_bench

            df, bench = section_bench(ctx, df, bests, paper)
        write_csv(csv_ready(df), out, "comparison", markdown=False)
        pareto = _section_multi(ctx)
        section_figures(ctx, df, bests, paper)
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
                        "coverage_s", "bench_success", "bench_p95_s") if c in df]
    return df[cols].to_string(index=False, float_format=lambda x: f"{x:.3g}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/strategies.py`` and ``pegvib-opt study-strategies``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-strategies",
        description="Search strategies under robot limits: families x ratios x limit sets, "
        "Optuna, lower bound, bench Monte Carlo, reproduction of the paper's choice.",
        default_config="studies/strategies.toml", default_out="results/strategies", run=run,
        summary=_summary)
