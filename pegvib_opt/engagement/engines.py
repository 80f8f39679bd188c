"""The bench's two engines side by side (issue 19.4): the quasi-static bench
(:class:`~.bench.SimulatedBench`, "ours") against the MuJoCo bench
(:class:`~.mujoco_engine.MujocoBench`) on the same scripted scenarios, same seeds.

:func:`engine_comparison` returns a tidy table (scenario, quantity, unit, ours,
mujoco, rel_diff) with rel_diff = (mujoco − ours) / |ours| (NaN where ours is 0 or a
value is missing); for the static scenarios the quasi-static bench's converged
contact model too (``ours_converged``: friction during vertical moves, which the
default sampled model leaves out). Scenarios: the press test (series stiffness), a slow approach onto
the chamfer at three offsets (f_z, f_x below first contact), the open-loop
contact-force sweep of Figs 4.13–4.18 (peak-to-valley f_z), the 8 start points and a
Monte Carlo with the given strategy (reading). The agreement rows ``same_outcome``
(points) and ``same_outcome_fraction`` (Monte Carlo) put the count (1.0) in ``ours``
and the trials that end the same way on both engines in ``mujoco``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..paths.trajectories import LissajousPath
from ..units import MM as _MM
from .bench import SimulatedBench
from .experiments import effective_compliance, eight_points, run_points, trial_rows
from .mujoco_scene import MujocoOptions
from .params import BenchParams
from .strategy import StrategyParams

__all__ = ["engine_comparison", "mujoco_chunk", "COLUMNS"]

COLUMNS = ("scenario", "quantity", "unit", "ours", "mujoco", "rel_diff", "ours_converged",
           "rel_diff_converged")


def _rel(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)) or a == 0.0:
        return math.nan
    return (b - a) / abs(a)


def mujoco_chunk(bench_params: BenchParams, options: MujocoOptions | None, path,
                 strategy: StrategyParams, half_x_m: float, half_y_m: float, seeds,
                 t_max_s: float) -> list[dict]:
    """:func:`~.experiments.run_chunk` on the MuJoCo bench (same offsets and noise
    from the same seed sequences)."""
    from .mujoco_engine import MujocoBench

    return trial_rows(MujocoBench(bench_params, options), path, strategy, half_x_m, half_y_m,
                      seeds, t_max_s)


def _monte_carlo(engine: str, bp, opts, path, strategy, *, n_trials, seed, half_x_m,
                 half_y_m, t_max_s, n_jobs) -> pd.DataFrame:
    from ..runs.parallel import run_chunks
    from .experiments import run_chunk

    seeds = np.random.SeedSequence(seed).spawn(n_trials)
    bsz = max(1, math.ceil(n_trials / (4 * n_jobs)))
    chunks = [seeds[i:i + bsz] for i in range(0, n_trials, bsz)]
    if engine == "ours":
        fn, args = run_chunk, [(bp, path, strategy, half_x_m, half_y_m, c, t_max_s)
                               for c in chunks]
    else:
        fn, args = mujoco_chunk, [(bp, opts, path, strategy, half_x_m, half_y_m, c, t_max_s)
                                  for c in chunks]
    parts = run_chunks(fn, args, n_jobs=n_jobs, progress=False, desc=f"engines {engine}")
    return pd.DataFrame([row for part in parts for row in part])


def engine_comparison(
    bench_params: BenchParams, path: LissajousPath, strategy: StrategyParams, *,
    uncertainty_half_m: tuple[float, float], seed: int, n_trials: int = 200,
    t_max_s: float = 60.0, approach_offsets_mm: Sequence[float] = (0.5, 1.0, 1.5),
    approach_depths_mm: Sequence[float] = (0.1, 0.2, 0.3),
    press_offset_m: tuple[float, float] = (-30e-3, 0.0),
    sweep_amplitudes_mm: Sequence[float] = (4.0, 8.0), sweep_omegas_rad_s: Sequence[float] = (4.0,),
    sweep_depth_mm: float = 0.2, sweep_duration_s: float = 10.0, n_points: int = 8,
    options: MujocoOptions | None = None, n_jobs: int = 1,
) -> pd.DataFrame:
    """Both engines on the scripted scenarios (see the module docstring); returns the
    tidy table of :data:`COLUMNS`. Noise-free quantities use the ground-truth wrench;
    the trials use each engine's sensed wrench with the same noise stream."""
    from .mujoco_engine import MujocoBench

    n_trials = _v.positive_int("n_trials", n_trials)
    ours, mj = SimulatedBench(bench_params), MujocoBench(bench_params, options)
    rows: list[tuple] = []

    def add(scenario, quantity, unit, a, b, c=math.nan):
        rows.append((scenario, quantity, unit, float(a), float(b), _rel(float(a), float(b)),
                     float(c), _rel(float(c), float(b))))

    # press test: series stiffness from a least-squares line (noise-free benches)
    quiet = bench_params.replace(force_noise_n=0.0, moment_noise_nm=0.0)
    q_ours, q_mj = SimulatedBench(quiet), MujocoBench(quiet, options)
    q_conv = SimulatedBench(quiet.replace(contact_model="converged"))
    depths = [0.05e-3, 0.1e-3, 0.15e-3, 0.2e-3, 0.25e-3]
    pe = [effective_compliance(b, offset_m=press_offset_m, depths_m=depths, seed=seed)
          for b in (q_ours, q_mj, q_conv)]
    add("press test", "stiffness_N_per_0p1mm", "N/(0.1 mm)",
        *(x["stiffness_n_m"] * 1e-4 for x in pe))
    add("press test", "contact_height_mm", "mm",
        *(b.contact_height(press_offset_m) / _MM for b in (q_ours, q_mj, q_conv)))
    # slow approach onto the chamfer (+x offsets: the rim meets the cone at +x)
    for off_mm in approach_offsets_mm:
        e = (float(off_mm) * _MM, 0.0)
        sc = f"approach e = {off_mm:g} mm"
        hs = [b.contact_height(e) for b in (q_ours, q_mj, q_conv)]
        add(sc, "contact_height_mm", "mm", *(h / _MM for h in hs))
        dd = np.asarray(approach_depths_mm, float) * _MM
        ex = np.tile(np.asarray(e), (len(dd), 1))
        w0 = q_ours.static_wrench(ex, hs[0] - dd)
        w1 = q_mj.static_wrench(ex, hs[1] - dd, speed_m_s=5e-3)
        w2 = q_conv.static_wrench(ex, hs[2] - dd)
        for j, dmm in enumerate(approach_depths_mm):
            add(sc, f"fz_at_{dmm:g}mm_n", "N", w0[j, 2], w1[j, 2], w2[j, 2])
            add(sc, f"fx_at_{dmm:g}mm_n", "N", w0[j, 0], w1[j, 0], w2[j, 0])
    # contact-force sweep (Figs 4.13-4.18)
    for a in sweep_amplitudes_mm:
        for w in sweep_omegas_rad_s:
            pth = LissajousPath(a * _MM, a * _MM, w, path.k, path.theta_rad)
            recs = [b.contact_force_sweep(pth, depth_m=sweep_depth_mm * _MM,
                                          duration_s=sweep_duration_s,
                                          rng=np.random.default_rng(seed))
                    for b in (q_ours, q_mj)]
            sc = f"contact-force sweep A = {a:g} mm, omega = {w:g} rad/s"
            add(sc, "ptv_fz_true_n", "N", recs[0].ptv_true_fz_n, recs[1].ptv_true_fz_n)
            add(sc, "mean_fz_n", "N", recs[0].true_fz_n.mean(), recs[1].true_fz_n.mean())
    # the start points (the full strategy, same noise seeds)
    pts = eight_points(path.a_m, path.b_m)[: max(1, min(8, int(n_points)))]
    dfs = [run_points(b, path, strategy, pts, seed=seed, t_max_s=t_max_s, predicted_s=math.nan,
                      label=nm)[0] for b, nm in ((ours, "ours"), (mj, "mujoco"))]
    sc = f"{len(pts)} start points"
    add(sc, "n_engaged", "1", dfs[0]["success"].sum(), dfs[1]["success"].sum())
    add(sc, "same_outcome", "1", len(pts), (dfs[0]["outcome"] == dfs[1]["outcome"]).sum())
    for col, unit in (("search_time_s", "s"), ("first_contact_fz_n", "N"),
                      ("peak_search_fz_n", "N")):
        add(sc, f"{col}_mean", unit, dfs[0][col].mean(), dfs[1][col].mean())
    # Monte Carlo (same offsets and noise seeds)
    hx, hy = uncertainty_half_m
    mcs = [_monte_carlo(eng, bench_params, options, path, strategy, n_trials=n_trials,
                        seed=seed + 19, half_x_m=hx, half_y_m=hy, t_max_s=t_max_s,
                        n_jobs=n_jobs) for eng in ("ours", "mujoco")]
    sc = f"monte carlo ({n_trials} trials, step9_return = {strategy.step9_return})"
    add(sc, "success_rate", "1", mcs[0]["success"].mean(), mcs[1]["success"].mean())
    add(sc, "same_outcome_fraction", "1", 1.0,
        (mcs[0]["outcome"] == mcs[1]["outcome"]).mean())
    for q in (50, 95):
        v = [m.loc[m["success"], "search_time_s"].to_numpy(float) for m in mcs]
        add(sc, f"search_time_p{q}_s", "s", *(np.percentile(x, q) if len(x) else math.nan
                                               for x in v))
    add(sc, "peak_search_fz_max_n", "N", mcs[0]["peak_search_fz_n"].max(),
        mcs[1]["peak_search_fz_n"].max())
    add(sc, "first_contact_fz_mean_n", "N", mcs[0]["first_contact_fz_n"].mean(),
        mcs[1]["first_contact_fz_n"].mean())
    return pd.DataFrame(rows, columns=list(COLUMNS))
