"""The bench's stop rule on the field's grid (issue 22, point 4): the capture figures
every bracketed strategy evaluation carries, from
:func:`~pegvib_opt.paths.capture.capture_times` on the cell centres."""

from __future__ import annotations

import math

import numpy as np

from ..paths.base import Scene
from ..paths.capture import CaptureRule, capture_times
from ..paths.lissajous import LissajousTrajectory
from ..paths.trajectories import SampledPath

__all__ = ["capture_figures", "capture_fraction"]


def _quantile(f: np.ndarray, w: np.ndarray, q: float) -> float:
    """Smallest t with weight(F <= t) >= q (the figures' own rule)."""
    order = np.argsort(f, kind="stable")
    i = int(np.searchsorted(np.cumsum(w[order]), q - 1e-12, side="left"))
    return float(f[order][min(i, f.size - 1)])


def capture_figures(path, scene: Scene, xs, ys, w=None, *, t_max_s: float
                    ) -> tuple[float, float, float, float]:
    """The bench's stop rule on the field's cell centres (xs × ys, weights ``w``,
    default uniform): :func:`~pegvib_opt.paths.capture.capture_times` under the
    limits' :class:`~pegvib_opt.paths.capture.CaptureRule` (detection on T1 at the
    sensor samples, stop t_d later, captured iff the stop is in T1, search resumed after
    a failed stop). Returns (``capture_fraction``: share of the detected offsets whose
    first stop lands in T1, ``nan`` if none is detected; ``captured_fraction``: share
    captured by ``t_max_s``; the median and P95 of the capture search time, ``inf`` where
    not reached). Estimates on the centres, no bracket: the capture time is not monotone
    in the offset."""
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    ww = np.full(X.size, 1.0 / X.size) if w is None else np.asarray(w, float).ravel()
    src = path.path if isinstance(path, LissajousTrajectory) else path
    if not isinstance(src, SampledPath) and not isinstance(path, LissajousTrajectory):
        horizon = t_max_s + scene.limits.stop_delay_s + 1.0 / scene.limits.sensor_rate_hz
        src = path.sampled(horizon, path.default_dt_s())
    ct = capture_times(src, np.column_stack((X.ravel(), Y.ravel())),
                       CaptureRule.from_limits(scene.limits), t_max_s=t_max_s)
    det = np.isfinite(ct.first_detection_s) & (ww > 0)
    frac = float(np.sum(ww[det & ct.first_stop_inside]) / np.sum(ww[det])) if det.any() \
        else math.nan
    total = float(np.sum(ww))
    captured = float(np.sum(ww[np.isfinite(ct.search_time_s)]) / total)
    return frac, captured, _quantile(ct.search_time_s, ww / total, 0.5), \
        _quantile(ct.search_time_s, ww / total, 0.95)


def capture_fraction(path, scene: Scene, xs, ys, f=None, w=None, *, t_max_s: float = 60.0
                     ) -> float:
    """Share (by weight ``w``) of the detected offsets (cell centres xs × ys) whose first
    stop lands inside T1 under the bench's stop rule (:func:`capture_figures`; ``f`` is
    accepted for the old signature and ignored: the rule has its own hit set, T1)."""
    return capture_figures(path, scene, xs, ys, w, t_max_s=t_max_s)[0]
