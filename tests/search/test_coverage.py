"""Exact coverage criterion and engagement-time distribution."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pegvib_opt import ParameterError
from pegvib_opt.geometry import PegHole, ToleranceBox, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath, SampledPath
from pegvib_opt.search.coverage import coverage_time, engagement_time_stats, first_hit_times

T = PegHole().tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
P = LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0)


def _brute_first_hit(path, tol, xs, ys, t_max, dt):
    """Brute force: sample the path every dt and test every raster point."""
    t = np.arange(0.0, t_max + dt, dt)
    cx, cy = path.position(t)
    out = np.full((xs.size, ys.size), np.inf)
    for i, px in enumerate(xs):
        inx = np.abs(cx - px) <= tol.tx_m / 2
        ti, yi = t[inx], cy[inx]
        hit = np.abs(yi[None, :] - ys[:, None]) <= tol.ty_m / 2
        first = np.where(hit.any(axis=1), np.argmax(hit, axis=1), -1)
        out[i] = np.where(first >= 0, ti[np.maximum(first, 0)], np.inf)
    return out


def test_first_hit_times_agree_with_brute_force_raster():
    xs, ys, f = first_hit_times(P, T, U, t_max_s=20.0, resolution_m=T.tx_m / 12)
    brute = _brute_first_hit(P, T, xs, ys, 20.0, 2e-4)
    both = np.isfinite(f) & np.isfinite(brute)
    assert np.array_equal(np.isfinite(f), np.isfinite(brute)) or both.mean() > 0.999
    # sampling can only find a hit at or after the exact instant, within one step
    d = brute[both] - f[both]
    assert d.min() >= -1e-9
    assert np.quantile(d, 0.999) <= 2e-4 + 1e-9


def test_bracket_contains_brute_force_coverage_and_shrinks_with_resolution():
    widths = []
    for res in (T.tx_m / 10, T.tx_m / 20, T.tx_m / 40):
        r = coverage_time(P, T, U, target_fraction=0.99, resolution_m=res, rtol=None)
        assert r.time_lower_s <= r.estimate_s <= r.time_s
        widths.append(r.accuracy_s)
    assert widths[0] > widths[1] > widths[2]
    # a fine brute-force raster (area fraction from 0.05 mm pixels, 1 ms steps)
    xs = np.linspace(-5.59e-3, 5.59e-3, 224)
    ys = np.linspace(-5.59e-3, 5.59e-3, 224)
    brute = np.sort(_brute_first_hit(P, T, xs, ys, 20.0, 1e-3).ravel())
    t99 = brute[math.ceil(0.99 * brute.size) - 1]
    fine = coverage_time(P, T, U, target_fraction=0.99, resolution_m=T.tx_m / 40, rtol=None)
    assert fine.time_lower_s - 2e-3 <= t99 <= fine.time_s + 2e-3


def test_straight_sweep_has_the_analytic_distribution():
    # box Tx x Ty moving along +x at speed v across a strip U of width W, height Ty
    tol = ToleranceBox(2e-3, 2e-3)
    w, v = 10e-3, 5e-3
    u = Uncertainty(w / 2, w / 2, 1e-3, 1e-3)
    a = tol.tx_m / 2
    path = SampledPath(np.array([0.0, 10.0]), np.array([-w / 2 + a, -w / 2 + a + v * 10.0]),
                       np.zeros(2))
    cover = (w - 2 * a) / v
    r = coverage_time(path, tol, u, t_max_s=5.0, resolution_m=w / 400)
    assert r.time_lower_s <= cover <= r.time_s
    assert r.time_s - r.time_lower_s < 0.02
    stats = engagement_time_stats(path, tol, u, t_max_s=5.0, resolution_m=w / 400)
    mean_exact = (1 - 2 * a / w) * (w - 2 * a) / (2 * v)
    assert stats.mean_s == pytest.approx(mean_exact, rel=5e-3)
    assert stats.worst_s == pytest.approx(cover, rel=5e-3)
    assert stats.fraction_engaged == 1.0


def test_tolerance_containing_uncertainty_gives_zero_time():
    r = coverage_time(LissajousPath(0.0, 0.0, 4.0, 1.1), T, Uncertainty.symmetric_mm(1.0))
    assert r.covered and r.time_s == 0.0 and r.time_lower_s == 0.0


def test_straight_line_k1_never_covers():
    r = coverage_time(LissajousPath(4e-3, 4e-3, 4.0, 1.0, 0.0), T, U, target_fraction=0.99)
    assert not r.covered and math.isinf(r.time_s)
    assert r.fraction_at_t_max < 0.99


def test_sampled_path_matches_analytic_lissajous():
    sp = SampledPath.from_function(P.position, 20.0, 2e-4)
    a = coverage_time(P, T, U, t_max_s=20.0, target_fraction=0.999, bracket=False)
    b = coverage_time(sp, T, U, t_max_s=20.0, target_fraction=0.999, bracket=False)
    assert a.estimate_s == pytest.approx(b.estimate_s, abs=2e-3)


@given(w1=st.floats(0.5, 20.0), w2=st.floats(0.5, 20.0), k=st.floats(0.5, 2.0))
def test_coverage_time_scales_as_one_over_omega(w1, w2, k):
    p1 = LissajousPath(4e-3, 4e-3, w1, k, 0.0)
    r1 = coverage_time(p1, T, U, t_max_s=240 / w1, target_fraction=0.99, bracket=False,
                       resolution_m=T.tx_m / 10)
    r2 = coverage_time(p1.with_omega(w2), T, U, t_max_s=240 / w2, target_fraction=0.99,
                       bracket=False, resolution_m=T.tx_m / 10)
    if math.isinf(r1.time_s):
        assert math.isinf(r2.time_s)
    else:
        assert r1.time_s * w1 == pytest.approx(r2.time_s * w2, rel=1e-9)


def test_engagement_stats_order_and_consistency():
    s = engagement_time_stats(P, T, U, resolution_m=T.tx_m / 20)
    r = coverage_time(P, T, U, resolution_m=T.tx_m / 20)
    # the worst case is bracketed: at least the exact q = 1 time of the cell centres,
    # at most the guaranteed q = 1 upper bound (the same shrunk-box field)
    assert 0.0 <= s.median_s <= s.p95_s <= r.estimate_s <= s.worst_lower_s
    assert s.worst_upper_s == r.time_s and s.worst_s == s.worst_upper_s


@pytest.mark.parametrize(
    "kwargs, name",
    [({"t_max_s": 0.0}, "t_max_s"), ({"t_max_s": math.inf}, "t_max_s"),
     ({"target_fraction": 0.0}, "target_fraction"), ({"target_fraction": 1.5}, "target_fraction"),
     ({"resolution_m": 0.0}, "resolution_m"), ({"resolution_m": 1.0}, "resolution_m"),
     ({"resolution_m": math.nan}, "resolution_m")],
)
def test_coverage_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        coverage_time(P, T, U, **kwargs)


def test_sampled_path_bad_input():
    with pytest.raises(ParameterError, match="strictly increasing"):
        SampledPath(np.array([0.0, 0.0]), np.zeros(2), np.zeros(2))
    with pytest.raises(ParameterError, match="x_m"):
        SampledPath(np.array([0.0, 1.0]), np.array([0.0, np.nan]), np.zeros(2))
    with pytest.raises(ParameterError, match="path"):
        coverage_time("lissajous", T, U)


def test_summarise_engagement_times_on_a_hand_made_field():
    from pegvib_opt.search.coverage import summarise_engagement_times

    s = summarise_engagement_times(np.array([[0.0, 1.0, 2.0], [3.0, np.inf, 1.0]]), t_max_s=10.0)
    assert s.fraction_engaged == pytest.approx(5 / 6)
    assert math.isinf(s.mean_s) and math.isinf(s.worst_lower_s) and math.isinf(s.worst_s)
    assert s.worst_reason.startswith("unbounded")
    s2 = summarise_engagement_times(np.array([[0.0, 1.0], [3.0, 2.0]]), t_max_s=10.0)
    assert s2.worst_lower_s == 3.0 and math.isinf(s2.worst_upper_s)  # no shrunk field given
    assert "not computed" in s2.worst_reason
    s2 = summarise_engagement_times(np.array([[0.0, 1.0], [3.0, 2.0]]), t_max_s=10.0,
                                    f_upper=np.array([[0.5, 1.5], [3.5, 2.0]]),
                                    f_corners=np.array([3.2, 0.0, 1.0, 2.0]))
    assert (s2.worst_lower_s, s2.worst_upper_s, s2.worst_reason) == (3.2, 3.5,
                                                                     "guaranteed bracket")
    assert s.mean_engaged_s == pytest.approx(7 / 5)
    assert s.median_s == 1.0  # the 3rd smallest of 6 (half the cells engaged by then)
    with pytest.raises(ParameterError, match="NaN"):
        summarise_engagement_times(np.array([np.nan]), t_max_s=1.0)
