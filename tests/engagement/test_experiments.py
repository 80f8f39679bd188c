"""The chapter-4 experiments as library functions: closed forms, an outside
library (scipy) for the Wilson interval, purity and seeding of the Monte Carlo chunks."""

import math

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.engagement import experiments as ex
from pegvib_opt.engagement.params import BenchParams
from pegvib_opt.engagement.strategy import StrategyParams
from pegvib_opt.paths.trajectories import LissajousPath

A = 3.999e-3
PATH = LissajousPath(A, A, 3.984, 1.1, 0.0)


def test_wilson_interval_closed_forms():
    from scipy.stats import norm

    z = norm.ppf(0.975)
    lo, hi = ex.wilson_interval(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(z * z / (10 + z * z))
    lo, hi = ex.wilson_interval(5, 10)
    assert lo + hi == pytest.approx(1.0)
    for k, n in ((959, 1000), (250, 300), (3, 8)):
        p = k / n
        c = (p + z * z / (2 * n)) / (1 + z * z / n)
        h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        assert ex.wilson_interval(k, n) == pytest.approx((c - h, c + h), rel=1e-9)
    assert all(math.isnan(x) for x in ex.wilson_interval(0, 0))


def test_press_test_identifies_the_series_compliance():
    from pegvib_opt.engagement.bench import SimulatedBench

    b = SimulatedBench(BenchParams(surface=BenchParams().surface.with_slope(0.0, 0.02),
                                   friction_coefficient=0.0))
    far = (-30e-3, 0.0)
    out = ex.effective_compliance(b, offset_m=far, depths_m=np.linspace(0.05e-3, 0.25e-3, 9),
                                  seed=1)
    # a single uphill rim contact: 1/k_c + c33 + r^2 c44 (+ the tiny local compliance)
    expected = 1.0 / b.p.rim_stiffness_n_m + b.p.local_compliance_m_per_n
    assert out["compliance_m_per_n"] == pytest.approx(expected, rel=0.02)


def test_eight_points_numbering():
    p = ex.eight_points(4e-3, 4e-3)
    assert p.shape == (8, 2)
    assert tuple(p[4]) == (4e-3, 4e-3)  # point 5: where the table first heads (+x, +y)
    assert tuple(p[0]) == (-4e-3, -4e-3)
    assert len({tuple(x) for x in p}) == 8


def test_chunk_is_pure_and_monte_carlo_does_not_depend_on_batch_or_jobs():
    bp, sp = BenchParams(), StrategyParams()
    seeds = np.random.SeedSequence(7).spawn(3)
    a = ex.run_chunk(bp, PATH, sp, 5.59e-3, 5.59e-3, seeds, 10.0)
    b = ex.run_chunk(bp, PATH, sp, 5.59e-3, 5.59e-3, seeds, 10.0)
    assert pd.DataFrame(a).equals(pd.DataFrame(b))
    kw = dict(half_x_m=5.59e-3, half_y_m=5.59e-3, n_trials=4, seed=7, t_max_s=10.0)
    m1 = ex.monte_carlo(bp, PATH, sp, batch=3, n_jobs=1, **kw)
    m2 = ex.monte_carlo(bp, PATH, sp, batch=2, n_jobs=2, **kw)
    pd.testing.assert_frame_equal(m1, m2)
    assert pd.DataFrame(a).equals(m1.drop(columns="trial").iloc[:3])
    assert (np.abs(m1[["offset_x_mm", "offset_y_mm"]]) <= 5.59).all().all()


def test_summarise_counts_and_interval():
    df = pd.DataFrame({
        "outcome": ["engaged"] * 3 + ["timeout"], "success": [True] * 3 + [False],
        "search_time_s": [1.0, 2.0, 3.0, 60.0], "engagement_time_s": [2.0, 3.0, 4.0, np.nan],
        "n_search_movements": [1, 2, 3, 4], "n_lost_contact_outside": [0, 1, 0, 3],
        "n_overshoots": [0, 0, 1, 2], "peak_force_n": [100.0, 120.0, 90.0, 130.0],
        "max_lateral_deflection_mm": [0.1, 0.2, 0.1, 0.3], "max_tilt_deg": [0.1] * 4})
    s = ex.summarise(df, "x")
    assert s["success_rate"] == 0.75 and s["timeout"] == 0.25
    assert (s["success_ci95_lo"], s["success_ci95_hi"]) == ex.wilson_interval(3, 4)
    assert "circle_rule_agreement" not in s  # only with the bench's columns
    assert s["search_time_s_mean"] == 2.0  # over successes only
    assert s["peak_force_n_max"] == 130.0


def test_measured_f_zs_picks_the_study_amplitude():
    cf = pd.DataFrame({"amplitude_mm": [4.0, 4.0, 8.0], "ptv_fz_n": [40.0, 44.0, 70.0]})
    assert ex.measured_f_zs(cf, 3.999) == 44.0
    assert math.isnan(ex.measured_f_zs(cf, 6.0))


def test_ablation_variants():
    v = ex.ablation_variants(StrategyParams())
    assert list(v) == ["full", "no_move_up", "no_h2_check", "neither"]
    assert not v["neither"].move_up and not v["neither"].verify_h2
    assert v["no_move_up"].verify_h2 and v["no_h2_check"].move_up
