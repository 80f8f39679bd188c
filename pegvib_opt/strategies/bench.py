"""Any search path on the chapter-4 bench: seeded Monte Carlo trials of the force-based
strategy (unchanged) running the path, and the chapter-3 prediction for the same
offsets, side by side.

The bench (:class:`pegvib_opt.engagement.bench.SimulatedBench`) runs any object with
``position(t)`` and ``velocity(t)``; the table's clock τ advances only while it
moves, so the bench's ``search_time_s`` (τ at the stop command that ended the search)
is on the same clock as the path's first-hit time F(p).

Predictions per offset p (exact for the sampled path, dt ≤ 1 ms):

* ``t_box_s``: the chapter-3 criterion, first t with |c(t) − p|∞ ≤ T/2 (the T2
  square of the first-hit field);
* ``t_circle_s``: first t with |c(t) − p| ≤ w + cR, the capture circle T1 — the
  bench's zero-force condition (the peg's bottom face entirely over the chamfer
  mouth), which T2 is inscribed in, so t_circle ≤ t_box.

The bench adds what chapter 3 leaves out: the first sample after entry (1/f_s), the
stop delay t_d during which the table keeps moving (an exit from T1 in that time is
an overshoot and the search resumes), the mount's deflection under friction, and
sensor noise. Intervals: Wilson for the success rate
(``scipy.stats.binomtest(...).proportion_ci``), percentile bootstrap
(``scipy.stats.bootstrap``, seeded) for mean and P95.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate as _v

__all__ = ["bench_trials", "predicted_times", "summarise_bench", "BenchSummary"]


def bench_trials(path, offsets_m: np.ndarray, seeds: np.ndarray, *,
                 bench_kw: Mapping[str, Any], t_max_s: float) -> list[dict]:
    """Run one chunk of trials (a pure function of its arguments, for joblib): trial i
    uses offset ``offsets_m[i]`` and ``np.random.default_rng(seeds[i])``."""
    from ..engagement.bench import BenchParams, SimulatedBench
    from ..engagement.strategy import ForceStrategy

    bench = SimulatedBench(BenchParams(**dict(bench_kw)))
    out = []
    for (px, py), s in zip(np.asarray(offsets_m, float), np.asarray(seeds), strict=True):
        r = bench.run_trial(ForceStrategy(), path, (float(px), float(py)),
                            rng=np.random.default_rng(int(s)), t_max_s=t_max_s,
                            keep_trace=False)
        out.append({"offset_x_mm": px * 1e3, "offset_y_mm": py * 1e3, "seed": int(s),
                    "outcome": r.outcome, "success": r.success,
                    "search_time_s": r.search_time_s if r.success else math.inf,
                    "engagement_time_s": r.engagement_time_s if r.success else math.inf,
                    "n_search_movements": r.n_search_movements,
                    "n_overshoots": r.n_overshoots,
                    "n_false_detections": r.n_false_detections})
    return out


def predicted_times(path, offsets_m: np.ndarray, *, half_box_m: tuple[float, float],
                    capture_radius_m: float, t_max_s: float, dt_s: float = 1e-3,
                    chunk: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(t_box_s, t_circle_s) per offset: the first sample time (on a grid of ``dt_s``,
    refined linearly inside the crossing step) at which the path enters the box / the
    circle around the offset; ``inf`` if not by ``t_max_s``."""
    dt = _v.positive("dt_s", dt_s)
    n = int(math.ceil(t_max_s / dt)) + 1
    t = np.linspace(0.0, t_max_s, n)
    x, y = (np.asarray(a, float) for a in path.position(t))
    off = np.asarray(offsets_m, float)
    tb = np.full(len(off), np.inf)
    tc = np.full(len(off), np.inf)
    hx, hy = half_box_m
    r2 = capture_radius_m ** 2
    for s in range(0, len(off), chunk):
        p = off[s:s + chunk]
        ex = x[None, :] - p[:, 0:1]
        ey = y[None, :] - p[:, 1:2]
        gbox = np.maximum(np.abs(ex) / hx, np.abs(ey) / hy) - 1.0  # <= 0 inside
        gcir = (ex * ex + ey * ey) / r2 - 1.0
        tb[s:s + chunk] = _first_entry(t, gbox)
        tc[s:s + chunk] = _first_entry(t, gcir)
    return tb, tc


def _first_entry(t: np.ndarray, g: np.ndarray) -> np.ndarray:
    inside = g <= 0.0
    any_in = inside.any(axis=1)
    i = np.argmax(inside, axis=1)
    out = np.full(g.shape[0], np.inf)
    rows = np.nonzero(any_in)[0]
    for r in rows:
        k = i[r]
        if k == 0:
            out[r] = 0.0
            continue
        g0, g1 = g[r, k - 1], g[r, k]
        frac = g0 / (g0 - g1) if g0 != g1 else 1.0
        out[r] = t[k - 1] + frac * (t[k] - t[k - 1])
    return out


@dataclass(frozen=True)
class BenchSummary:
    """Bench Monte Carlo of one path: success rate with its Wilson interval; median,
    mean and P95 of the search time over the successful trials with percentile
    bootstrap intervals (s)."""

    n_trials: int
    n_success: int
    success: float
    success_lo: float
    success_hi: float
    median_s: float
    median_lo_s: float
    median_hi_s: float
    mean_s: float
    mean_lo_s: float
    mean_hi_s: float
    p95_s: float
    p95_lo_s: float
    p95_hi_s: float

    def to_dict(self, prefix: str = "bench_") -> dict[str, float]:
        return {f"{prefix}{k}": v for k, v in self.__dict__.items()}


def _boot(x: np.ndarray, stat, seed: int) -> tuple[float, float, float]:
    from scipy.stats import bootstrap

    if x.size < 2:
        v = float(stat(x)) if x.size else math.nan
        return v, math.nan, math.nan
    res = bootstrap((x,), stat, n_resamples=2000, method="percentile", vectorized=True,
                    axis=-1, random_state=np.random.default_rng(seed))
    ci = res.confidence_interval
    return float(stat(x)), float(ci.low), float(ci.high)


def summarise_bench(success: np.ndarray, times_s: np.ndarray, *, seed: int = 0) -> BenchSummary:
    """Wilson interval for the success rate, bootstrap intervals (95 %) for the median,
    mean and P95 of ``times_s`` over the successful trials."""
    from scipy.stats import binomtest

    ok = np.asarray(success, bool)
    n, k = int(ok.size), int(ok.sum())
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    x = np.asarray(times_s, float)[ok]
    x = x[np.isfinite(x)]
    med = _boot(x, lambda a, axis=-1: np.median(a, axis=axis), seed)
    mean = _boot(x, lambda a, axis=-1: np.mean(a, axis=axis), seed + 1)
    p95 = _boot(x, lambda a, axis=-1: np.percentile(a, 95, axis=axis), seed + 2)
    return BenchSummary(n, k, k / n if n else math.nan, float(ci.low), float(ci.high),
                        *med, *mean, *p95)
