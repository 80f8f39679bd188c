"""Brackets to a stated precision (issue 21): random paths against a Monte Carlo truth.

The truth is brute force without any bound or refinement logic: the exact first-hit time
F at 10⁶ random offsets of U (stratified: 4000 uniform random columns x, 250 uniform
random y each; F at a point is checked against a time-sampled brute force in
test_coverage.py). Its covered fraction C_mc(t) is an unbiased estimate of the true C(t);
its standard error comes from the spread of the 4000 column means (independent), and a
bracket [lo, hi] of t_q = inf{t : C(t) ≥ q} is judged in fraction space, where the error
is known: C_mc just below lo must not exceed q by more than 5 standard errors, and
C_mc(hi) must not fall short of q by more than that.
"""

import math

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, ToleranceBox, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath, SampledPath
from pegvib_opt.search.coverage import _first_hit_points, coverage_time
from pegvib_opt.search.vibration import amplitudes

T = PegHole().tolerance_box()
N_COL, N_ROW = 4000, 250


def _mc_field(path, tol, unc, t_max, rng):
    x0, x1, y0, y1 = unc.bounds_m
    cols = np.sort(rng.uniform(x0, x1, N_COL))
    rows = np.sort(rng.uniform(y0, y1, (N_COL, N_ROW)), axis=1).ravel()
    ptr = np.arange(N_COL + 1, dtype=np.int64) * N_ROW
    return _first_hit_points(path, tol, cols, ptr, rows, t_max).reshape(N_COL, N_ROW)


def _frac(f, t):
    """(C_mc(t), its standard error) from the column means."""
    m = (f <= t).mean(axis=1)
    return float(m.mean()), float(m.std(ddof=1) / math.sqrt(m.size))


def _check(path, tol, unc, t_max, q, rng, rtol=0.01):
    r = coverage_time(path, tol, unc, t_max_s=t_max, target_fraction=q, rtol=rtol)
    f = _mc_field(path, tol, unc, t_max, rng)
    lo, hi = r.time_lower_s, r.time_s
    assert lo <= r.estimate_s <= hi or (math.isinf(lo) and math.isinf(r.estimate_s))
    if math.isfinite(lo):
        c, se = _frac(f, lo * (1 - 1e-9) - 1e-12)
        assert c <= q + 5 * se + 1e-6, (r, c, se)
    if math.isfinite(hi):
        c, se = _frac(f, hi)
        assert c >= q - 5 * se - 1e-6, (r, c, se)
    c_max, se_max = _frac(f, t_max)
    # never "not covered" when brute force covers q of U within t_max
    if c_max > q + 5 * se_max + 1e-6:
        assert r.covered is not False, (r, c_max)
    if r.covered is False:
        assert math.isinf(lo), r  # not covered: no finite time at all
        # q < 1: the covered fraction at t_max is certainly below q; q = 1: some point of
        # U is never reached, which the fraction (a measure) cannot show
        assert r.fraction_at_t_max_upper < q or q == 1.0, r
    # the precision is met, or the result says why not
    if r.precision_met:
        assert lo == hi or hi - lo <= rtol * 0.5 * (lo + hi) + 1e-12
    else:
        assert r.stop_reason.startswith("precision not met")
    return r


def _random_lissajous(rng):
    half = rng.uniform(3.0, 7.0)
    unc = Uncertainty.symmetric_mm(half, rng.uniform(0.7, 1.3) * half)
    amp = amplitudes(unc, T)
    # a third of the cases slightly short of U's edges (0.1-0.5 %), the rest at or beyond
    f = rng.uniform(0.995, 0.999) if rng.random() < 0.35 else rng.uniform(1.0, 1.06)
    path = LissajousPath(amp.a_m * f, amp.b_m * f, 4.0, rng.uniform(0.6, 1.6),
                         rng.uniform(0, math.pi))
    return path, T, unc, float(rng.uniform(20.0, 60.0))


def _random_polyline(rng):
    """A random raster-like wander over U: rows of random height with jittered turns."""
    unc = Uncertainty.symmetric_mm(rng.uniform(2.5, 4.0))
    tol = ToleranceBox(*(rng.uniform(1.5e-3, 3.2e-3, 2)))
    x0, x1, y0, y1 = unc.bounds_m
    n_rows = int(rng.integers(3, 9))
    ys = np.sort(rng.uniform(y0, y1, n_rows))
    pts = []
    for i, yy in enumerate(ys):
        xa, xb = (x0 + rng.uniform(0, 1e-3), x1 - rng.uniform(0, 1e-3))
        pts += [(xa, yy), (xb, yy)] if i % 2 == 0 else [(xb, yy), (xa, yy)]
    xy = np.array(pts)
    t = np.concatenate(([0.0], np.cumsum(rng.uniform(0.2, 1.0, xy.shape[0] - 1))))
    return SampledPath(t, xy[:, 0], xy[:, 1]), tol, unc, float(t[-1])


@pytest.mark.parametrize("seed", range(4))
def test_random_lissajous_brackets_contain_the_monte_carlo_truth(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(6):
        path, tol, unc, t_max = _random_lissajous(rng)
        q = float(rng.choice([0.9, 0.99, 0.995, 0.999]))
        _check(path, tol, unc, t_max, q, rng)


@pytest.mark.parametrize("seed", range(2))
def test_random_polyline_brackets_contain_the_monte_carlo_truth(seed):
    rng = np.random.default_rng(200 + seed)
    for _ in range(6):
        path, tol, unc, t_max = _random_polyline(rng)
        q = float(rng.choice([0.5, 0.9, 0.99]))
        _check(path, tol, unc, t_max, q, rng)


def test_paths_slightly_short_of_the_edges_are_not_reported_uncovered():
    """A path 0.1-0.5 % short of U's edges leaves a thin strip (≈ 0.1-0.4 % of U)
    uncovered: q = 0.99 is covered, and must be reported so (the uniform grid at the
    default resolution said covered=False: the whole outer row of cells is lost by the
    half-cell-shrunk box)."""
    unc = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(unc, T)
    rng = np.random.default_rng(7)
    undecided_before = 0
    for f in (0.995, 0.997, 0.999):
        path = LissajousPath(amp.a_m * f, amp.b_m * f, 4.0, 1.1, 0.0)
        old = coverage_time(path, T, unc, target_fraction=0.99, rtol=None)
        undecided_before += old.covered is not True
        r = _check(path, T, unc, 60.0, 0.99, rng)
        assert r.covered is True and r.precision_met
    assert undecided_before >= 1  # the defect this guards against was real


def test_example_1_brackets_are_within_one_percent_at_the_defaults():
    unc = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(unc, T)
    path = LissajousPath(amp.a_m, amp.b_m, 4.0, 1.1, 0.0)
    for q in (0.999, 0.99):
        r = coverage_time(path, T, unc, target_fraction=q)
        mid = 0.5 * (r.time_s + r.time_lower_s)
        assert r.precision_met and r.covered is True, r
        assert r.time_s - r.time_lower_s <= 0.01 * mid  # every value within 1 % of t_q
        assert r.work_cells > 0 and r.finest_resolution_m < r.resolution_m


def test_budget_stop_is_reported_and_the_bracket_still_holds():
    unc = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(unc, T)
    path = LissajousPath(amp.a_m, amp.b_m, 4.0, 1.1, 0.0)
    r = coverage_time(path, T, unc, target_fraction=0.999, rtol=1e-5, max_work=30_000)
    assert not r.precision_met and "work budget" in r.stop_reason
    full = coverage_time(path, T, unc, target_fraction=0.999, rtol=1e-3)
    assert r.time_lower_s <= full.time_s and full.time_lower_s <= r.time_s
    assert r.work_cells <= 30_000


def test_refinement_is_adaptive_not_uniform():
    """To reach the precision the refined cells are a small share of what a uniform grid
    of the finest side would need."""
    unc = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(unc, T)
    path = LissajousPath(amp.a_m, amp.b_m, 4.0, 1.1, 0.0)
    r = coverage_time(path, T, unc, target_fraction=0.99, rtol=2e-3)
    uniform = (unc.width_m / r.finest_resolution_m) * (unc.height_m / r.finest_resolution_m)
    assert r.precision_met and r.work_cells < 0.2 * uniform


@pytest.mark.parametrize("kw", [{"rtol": -0.1}, {"atol_s": -1.0}, {"max_work": 0},
                                {"rtol": 0.0, "atol_s": 0.0}])
def test_precision_bad_input(kw):
    from pegvib_opt import ParameterError

    with pytest.raises(ParameterError):
        coverage_time(LissajousPath(4e-3, 4e-3, 4.0, 1.1), T, Uncertainty.symmetric_mm(5.59),
                      target_fraction=0.99, **kw)


@pytest.mark.parametrize("seed", range(2))
def test_engagement_stats_brackets_contain_the_monte_carlo_truth(seed):
    from pegvib_opt.search.coverage import engagement_time_stats

    rng = np.random.default_rng(300 + seed)
    for _ in range(4):
        path, tol, unc, t_max = _random_lissajous(rng)
        s = engagement_time_stats(path, tol, unc, t_max_s=t_max, rtol=0.01)
        f = _mc_field(path, tol, unc, t_max, rng)
        for q, lo, hi in ((0.5, s.median_lower_s, s.median_upper_s),
                          (0.95, s.p95_lower_s, s.p95_upper_s)):
            assert lo <= hi
            if math.isfinite(lo):
                c, se = _frac(f, lo * (1 - 1e-9) - 1e-12)
                assert c <= q + 5 * se + 1e-6
            if math.isfinite(hi):
                c, se = _frac(f, hi)
                assert c >= q - 5 * se - 1e-6
            if s.precision_met:
                assert lo == hi or hi - lo <= 0.01 * 0.5 * (lo + hi) + 1e-12
        assert s.precision_met or s.stop_reason.startswith("precision not met")
        # the worst case: a bracket of sup F over U (every MC offset is engaged by then)
        if math.isfinite(s.worst_upper_s):
            assert _frac(f, s.worst_upper_s)[0] == 1.0
        assert s.worst_lower_s <= s.worst_upper_s
