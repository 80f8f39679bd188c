"""A co-design on the chapter-4 bench (issue 23; ``workflows/_codesign_bench.py`` before
issue 18): the model's engagement time is a first hit of a tolerance box; the bench runs the force strategy of Fig 4.4 with the design's
chamfer and Lissajous path, sensor noise, the compliant mount and the stop delay.

:func:`bench_design` runs ``n_trials`` Monte Carlo trials (offsets uniform over U,
:func:`~pegvib_opt.engagement.experiments.monte_carlo`, chunks cached) with the bench's
defaults (:class:`~pegvib_opt.engagement.params.BenchParams`, its stop delay = the
problem's ``delay_s``) and the controller's defaults
(:class:`~pegvib_opt.engagement.strategy.StrategyParams`), and summarises success (Wilson
95 % interval), and the median and P95 of the search time (table time until the accepted
stop: the quantity the model's engagement time predicts) and of the engagement time (until
the peg is committed) over the successful trials.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..codesign.problem import CoDesignProblem
from ..engagement.experiments import monte_carlo, wilson_interval
from ..engagement.params import BenchParams
from ..engagement.strategy import StrategyParams
from ..paths.trajectories import LissajousPath
from ..search.vibration import amplitudes
from ..units import DEG, MM

__all__ = ["bench_design"]


def bench_design(problem: CoDesignProblem, row, *, n_trials: int, seed: int, batch: int = 25,
                 n_jobs: int = 1, cache_dir=None) -> dict:
    """Bench statistics of one design row (``alpha_deg``, ``chamfer_width_mm``,
    ``omega_rad_s``, ``k``, ``theta_deg``)."""
    ph = problem.peg_hole(float(row["alpha_deg"]) * DEG, float(row["chamfer_width_mm"]) * MM)
    amp = amplitudes(problem.uncertainty, ph.tolerance_box(), safety_factor=problem.safety_factor)
    path = LissajousPath(amp.a_m, amp.b_m, float(row["omega_rad_s"]), float(row["k"]),
                         float(row["theta_deg"]) * DEG)
    bp = replace(BenchParams(), peg_hole=ph, stop_delay_s=problem.delay_s)
    sp = replace(StrategyParams(), peg_radius_m=problem.peg_radius_m)
    x0, x1, y0, y1 = problem.uncertainty.bounds_m
    df = monte_carlo(bp, path, sp, half_x_m=(x1 - x0) / 2, half_y_m=(y1 - y0) / 2,
                     n_trials=n_trials, seed=seed, t_max_s=problem.t_max_s, batch=batch,
                     n_jobs=n_jobs, cache_dir=cache_dir)
    ok = df[df["success"]]
    lo, hi = wilson_interval(len(ok), len(df))
    out = {"bench_n_trials": len(df), "bench_success_rate": len(ok) / len(df),
           "bench_success_ci95_lo": lo, "bench_success_ci95_hi": hi}
    for col in ("search_time_s", "engagement_time_s"):
        v = ok[col].to_numpy(float)
        out[f"bench_{col[:-2]}_median_s"] = float(np.median(v)) if len(v) else math.nan
        out[f"bench_{col[:-2]}_p95_s"] = float(np.percentile(v, 95)) if len(v) else math.nan
    for o in ("false_insert", "shutdown", "timeout"):
        out[f"bench_{o}_rate"] = float((df["outcome"] == o).mean())
    return out
