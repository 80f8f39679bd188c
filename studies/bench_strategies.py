"""Speed benchmark of the search-strategy objectives (``make bench``). Every figure is
measured in this run, on this machine; the issue's target is printed beside it.

For each family: one objective evaluation = the exact first-hit field at the default
resolution (cells min(T)/40) plus the engagement-time statistics, for the family's
default path sampled into 10,000 segments (Lissajous: its analytic field, and the same
path as a 10,000-segment polyline). Rates are wall-clock and per CPU second of this
process (the machine is shared, so both are shown); target >= 1,000/s (issue 25), and
the ratio to the old objective (the segment-by-segment field kernel ``_field`` and a
full sort for the quantiles, :func:`_old_objective`) measured in the same run on the same
path; the two fields are compared bit for bit.
"""

from __future__ import annotations

import os
import time

import numpy as np

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths import (
    LissajousDesign,
    RasterDesign,
    RobotLimits,
    Scene,
    SpiralDesign,
    WaypointDesign,
)
from pegvib_opt.paths.trajectories import SampledPath
from pegvib_opt.search.coverage import first_hit_times
from pegvib_opt.strategies.evaluate import StrategyObjective, evaluate_path, lower_bound
from pegvib_opt.strategies.field import polyline_first_hit

N_SEG = 10_000


def _old_objective(sp: SampledPath, scene, t_end: float) -> float:
    """The objective as it was before issue 25's speed-up, for the ratio: the reference
    field kernel, a full sort and a masked mean (returns the P95)."""
    from pegvib_opt.strategies.offsets import OffsetModel

    xs, ys, f = polyline_first_hit(sp, scene.tolerance, scene.uncertainty, t_max_s=t_end,
                                   engine="reference")
    w = OffsetModel().cell_weights(xs, ys, xs[1] - xs[0], ys[1] - ys[0]).ravel()
    fe = f.ravel()
    fs = np.sort(fe)
    pos = w > 0
    _ = float(np.sum(fe[pos] * w[pos])) if np.all(np.isfinite(fe[pos])) else np.inf
    n = fs.size
    return float(fs[min(max(0, int(np.ceil(0.95 * n - 1e-9)) - 1), n - 1)]), \
        float(fs[n // 2]), float(np.sum(w[np.isfinite(fe)]))


def _rate(fn, n):
    fn()  # warm (compile, caches)
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - w0), n / max(time.process_time() - c0, 1e-9)


class _Fixed:
    """A path given as its 10,000-segment polyline (so the objective sees exactly N_SEG)."""

    starts_from_rest = True

    def __init__(self, sp: SampledPath):
        self.sp = sp
        self.duration_s = float(sp.t_s[-1])

    def sampled(self, t_end_s=None, dt_s=None):
        return self.sp

    def default_dt_s(self):
        return self.duration_s / N_SEG

    def chord_error_m(self, dt_s):
        return 0.0


def main() -> None:
    ph = PegHole()
    tol = ph.tolerance_box()
    unc = Uncertainty.symmetric_mm(5.59)
    scene = Scene(unc, tol, RobotLimits.from_peg_hole(ph))
    sq = np.array([[4e-3, 4e-3], [-4e-3, 4e-3], [-4e-3, -4e-3], [4e-3, -4e-3], [4e-3, 0.0]])
    designs = {"lissajous": LissajousDesign(1.1, 0.0, 4.0), "spiral": SpiralDesign(3e-3),
               "raster": RasterDesign(3e-3), "waypoints": WaypointDesign(sq)}
    print(f"pegvib_opt search-strategy benchmark  (cores: {os.cpu_count()}, "
          f"load {os.getloadavg()[0]:.1f})")
    for fam, d in designs.items():
        _family(fam, d, scene, sq)


def _family(fam, d, scene, sq) -> None:
    """Rates of one family (every closure binds this call's locals)."""
    tol, unc = scene.tolerance, scene.uncertainty
    path = d.build(scene)
    t_end = path.duration_s if np.isfinite(path.duration_s) else 20.0
    t = np.linspace(0.0, t_end, N_SEG + 1)
    x, y = path.position(t)
    poly = _Fixed(SampledPath(t, np.asarray(x, float), np.asarray(y, float)))
    lb = lower_bound(scene)  # computed once per study, as StrategyObjective does
    w, c = _rate(lambda p=poly: evaluate_path(p, scene, t_max_s=t_end, bracket=False,
                                              bound=lb), 200)
    wo, co = _rate(lambda s=poly.sp: _old_objective(s, scene, t_end), 60)
    wb, cb = _rate(lambda p=poly: evaluate_path(p, scene, t_max_s=t_end, bound=lb,
                                                capture=False), 40)
    new = polyline_first_hit(poly.sp, tol, unc, t_max_s=t_end)[2]
    old = polyline_first_hit(poly.sp, tol, unc, t_max_s=t_end, engine="reference")[2]
    same = "bit-identical" if np.array_equal(new, old) else "FIELDS DIFFER"
    print(f"[{fam:9s}] {N_SEG}-segment path, objective (field + statistics): "
          f"{w:6.0f}/s wall, {c:6.0f}/s per CPU-s (target >= 1000/s); old objective "
          f"{co:5.0f}/s per CPU-s: {c / co:.2f}x, fields {same}; with bracket (3 fields) "
          f"{wb:5.0f}/s wall, {cb:5.0f}/s per CPU-s")
    wc, cc = _rate(lambda p=poly: evaluate_path(p, scene, t_max_s=t_end, bracket=False,
                                                bound=lb, capture=True), 20)
    print(f"            the bench's capture rule on the field's cells (capture figures) "
          f"added: {cc:5.0f}/s per CPU-s")
    if fam == "lissajous":
        wa, ca = _rate(lambda p=path: evaluate_path(p, scene, t_max_s=t_end, bracket=False,
                                                    bound=lb), 20)
        print(f"            analytic Lissajous field over {t_end:g} s: {wa:6.0f}/s wall, "
              f"{ca:6.0f}/s per CPU-s")
    if fam == "spiral":  # the engines side by side on the same polyline
        sp = poly.sp
        wf, cf = _rate(lambda: polyline_first_hit(sp, tol, unc, t_max_s=t_end), 40)
        wc, cc = _rate(lambda: first_hit_times(sp, tol, unc, t_max_s=t_end), 10)
        print(f"            field engines: strategy_field {wf:6.0f}/s wall ({cf:6.0f}/CPU-s) vs "
              f"coverage.first_hit_times {wc:5.0f}/s wall ({cc:5.0f}/CPU-s): "
              f"{cf / cc:.1f}x per CPU-s")
    obj = StrategyObjective(fam, scene, objective="p95", t_max_s=30.0,
                            fixed={"points_m": sq} if fam == "waypoints" else None)
    space = {s.name: (s.choices[0] if s.choices else 0.5 * (s.low + s.high))
             for s in obj.space}
    wt, ct = _rate(lambda o=obj, p=space: o.evaluate(p), 10)
    print(f"            one Optuna trial of the default design (build + limit check + "
          f"field): {wt:6.1f}/s wall, {ct:6.1f}/s per CPU-s")


if __name__ == "__main__":
    main()
