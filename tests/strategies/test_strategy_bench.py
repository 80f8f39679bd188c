"""Bench Monte Carlo helpers: predictions agree with the exact field, intervals are the
textbook ones, and a path of every family runs on the chapter-4 bench."""

import math

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths import RasterDesign, RobotLimits, Scene, SpiralDesign
from pegvib_opt.strategies.bench import bench_trials, predicted_times, summarise_bench
from pegvib_opt.strategies.evaluate import first_hit_field

PH = PegHole()
T = PH.tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
SC = Scene(U, T, RobotLimits.from_peg_hole(PH, stop_rule="capture"))


def test_box_prediction_is_the_exact_field_at_cell_centres():
    path = SpiralDesign(3e-3).build(SC)
    xs, ys, f, _ = first_hit_field(path, SC, t_max_s=path.duration_s)
    rng = np.random.default_rng(0)
    i = rng.integers(0, xs.size, 150)
    j = rng.integers(0, ys.size, 150)
    pts = np.column_stack([xs[i], ys[j]])
    tb, tc = predicted_times(path, pts, half_box_m=(T.tx_m / 2, T.ty_m / 2),
                             capture_radius_m=PH.tolerance_circle_diameter_m / 2,
                             t_max_s=path.duration_s, dt_s=1e-3)
    assert np.allclose(tb, f[i, j], atol=2e-3)  # the field is the polyline's, dt 2 ms apart
    assert np.all(tc <= tb + 1e-9)  # T2 is inscribed in T1


def test_wilson_and_bootstrap():
    ok = np.array([True] * 90 + [False] * 10)
    times = np.linspace(1.0, 2.0, 100)
    s = summarise_bench(ok, times, seed=1)
    z = 1.959963984540054
    p, n = 0.9, 100
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert (s.success_lo, s.success_hi) == pytest.approx((centre - half, centre + half), rel=1e-9)
    assert s.median_lo_s <= s.median_s <= s.median_hi_s
    assert s.p95_lo_s <= s.p95_s <= s.p95_hi_s
    assert s.mean_s == pytest.approx(np.mean(times[:90]))


@pytest.mark.parametrize("design", [SpiralDesign(3e-3), RasterDesign(3e-3)])
def test_any_family_runs_on_the_bench(design):
    path = design.build(SC)
    offs = np.array([[0.5e-3, -0.3e-3], [3.0e-3, 2.0e-3]])
    recs = bench_trials(path, offs, np.array([1, 2]),
                        bench_kw={"stop_delay_s": 0.19, "sample_rate_hz": 25.0}, t_max_s=8.0)
    assert [r["outcome"] for r in recs] == ["engaged", "engaged"]
    tb, _ = predicted_times(path, offs, half_box_m=(T.tx_m / 2, T.ty_m / 2),
                            capture_radius_m=2.25e-3, t_max_s=8.0)
    # the search stops no earlier than the capture circle allows and within a few stops
    assert recs[1]["search_time_s"] == pytest.approx(tb[1], abs=0.6)
