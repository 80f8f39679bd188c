"""The paper's sweep-time criterion (Section 3.5)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pegvib_opt import ParameterError
from pegvib_opt.geometry import PegHole, ToleranceBox
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search.sweep import (
    PaperReading,
    paper_lines,
    paper_sweep_time,
    paper_sweep_time_map,
    paper_sweep_time_stepping,
)

T = PegHole().tolerance_box()


@pytest.mark.parametrize("two_a_over_tx, expected_n", [(2.516, 4), (3.0, 4), (1.2, 3), (5.0, 6)])
def test_centered_line_count_matches_the_printed_rule(two_a_over_tx, expected_n):
    # paper: n = int[2A/Tx] + 2 if not an integer, int[2A/Tx] + 1 if it is; lines i = 0..n
    tx = 3e-3
    xs = paper_lines(two_a_over_tx * tx / 2, tx, "centered")
    assert len(xs) - 1 == expected_n
    a = two_a_over_tx * tx / 2
    assert xs[0] == pytest.approx(-a) and xs[-1] == pytest.approx(a)
    interior = np.diff(xs[1:-1])
    assert np.allclose(interior, tx)
    assert np.allclose(xs, -xs[::-1])  # centred
    widths = np.diff(xs)
    assert widths[0] == pytest.approx(widths[-1]) and widths[0] <= tx + 1e-15


def test_aligned_reading_lines():
    xs = paper_lines(4e-3, 3e-3, "aligned")
    assert np.allclose(xs, [-4e-3, -1e-3, 2e-3, 4e-3])


def test_straight_line_k1_theta0_is_never_covered_and_returns():
    r = paper_sweep_time(LissajousPath(4e-3, 4e-3, 4.0, 1.0, 0.0), T, t_max_s=60.0)
    assert not r.covered and math.isinf(r.time_s)


def test_tolerance_containing_uncertainty_gives_zero():
    r = paper_sweep_time(LissajousPath(0.0, 0.0, 4.0, 1.1, 0.0), T)
    assert r.covered and r.time_s == 0.0


def test_single_zero_amplitude_is_a_clear_error():
    with pytest.raises(ParameterError, match="coverage_time"):
        paper_sweep_time(LissajousPath(0.0, 4e-3, 4.0, 1.1), T)


@pytest.mark.parametrize("reading", [PaperReading(), PaperReading("aligned", "path"),
                                     PaperReading("centered", "uncertainty")])
@pytest.mark.parametrize("k, theta", [(1.1, 0.0), (1.19, 0.0), (0.81, 0.3), (1.7, 1.2),
                                      (0.72, 2.9)])
def test_analytic_crossings_agree_with_time_stepping(k, theta, reading):
    path = LissajousPath(4e-3, 4e-3, 4.0, k, theta)
    exact = paper_sweep_time(path, T, t_max_s=25.0, reading=reading)
    step = paper_sweep_time_stepping(path, T, t_max_s=25.0, dt_s=1e-3, reading=reading)
    assert exact.covered == step.covered
    if exact.covered:
        # stepping finds a crossing at the sample after it (a tangency at the nearest
        # turning sample): the same answer within one step
        assert abs(step.time_s - exact.time_s) <= 1e-3 + 1e-9


@given(
    k=st.floats(0.3, 3.0),
    theta=st.floats(0.0, math.pi),
    w1=st.floats(0.5, 20.0),
    w2=st.floats(0.5, 20.0),
)
def test_sweep_time_scales_exactly_as_one_over_omega(k, theta, w1, w2):
    p1 = LissajousPath(4e-3, 4e-3, w1, k, theta)
    p2 = p1.with_omega(w2)
    t1 = paper_sweep_time(p1, T, t_max_s=240.0 / w1).time_s
    t2 = paper_sweep_time(p2, T, t_max_s=240.0 / w2).time_s
    if math.isinf(t1):
        assert math.isinf(t2)
    else:
        assert t1 * w1 == pytest.approx(t2 * w2, rel=1e-12)


def test_map_matches_single_evaluations():
    ks = np.array([0.8, 1.1, 1.19, 1.5])
    th = np.array([0.0, 0.5, 1.0, 2.0])
    path = LissajousPath(4e-3, 4e-3, 4.0, 1.0)
    m = paper_sweep_time_map(path, T, ks, th)
    for i in range(4):
        single = paper_sweep_time(LissajousPath(4e-3, 4e-3, 4.0, ks[i], th[i]), T).time_s
        assert m[i] == single


def test_gap_criterion_holds_at_the_reported_time_and_not_just_before():
    # independent check of the definition: crossings up to t have gaps <= Ty, not before
    path = LissajousPath(4e-3, 4e-3, 4.0, 1.19, 0.0)
    r = paper_sweep_time(path, T)
    xs = paper_lines(path.a_m, T.tx_m)
    t = np.linspace(0, r.time_s + 0.5, 400_001)
    x, y = path.position(t)

    def gaps_ok(t_end):
        for i, xi in enumerate(xs):
            m = t <= t_end
            if i in (0, len(xs) - 1):  # tangency: local extrema of x
                xm = x[m]
                idx = np.nonzero(np.abs(xm - xi) < 1e-9)[0]
                ys = y[m][idx]
            else:
                s = np.sign(x[m] - xi)
                idx = np.nonzero(s[:-1] * s[1:] <= 0)[0]
                ys = y[m][idx]
            pts = np.sort(np.concatenate(([-path.b_m, path.b_m], ys)))
            if np.max(np.diff(pts)) > T.ty_m + 2e-5:
                return False
        return True

    assert gaps_ok(r.time_s + 1e-3)
    assert not gaps_ok(r.time_s - 0.05)


@pytest.mark.parametrize(
    "kwargs, name",
    [({"t_max_s": 0.0}, "t_max_s"), ({"t_max_s": -1.0}, "t_max_s"),
     ({"t_max_s": math.nan}, "t_max_s")],
)
def test_bad_t_max(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        paper_sweep_time(LissajousPath(4e-3, 4e-3, 4.0, 1.1), T, **kwargs)


@pytest.mark.parametrize(
    "field, value",
    [("omega_rad_s", 0.0), ("omega_rad_s", -4.0), ("omega_rad_s", math.nan), ("k", 0.0),
     ("k", -1.1), ("k", math.inf), ("a_m", -1e-3), ("theta_rad", math.nan)],
)
def test_path_rejects_bad_parameters(field, value):
    kw = dict(a_m=4e-3, b_m=4e-3, omega_rad_s=4.0, k=1.1, theta_rad=0.0)
    kw[field] = value
    with pytest.raises(ParameterError, match=field):
        LissajousPath(**kw)


def test_map_rejects_bad_k():
    with pytest.raises(ParameterError, match="k"):
        paper_sweep_time_map(LissajousPath(4e-3, 4e-3, 4.0, 1.1), T, np.array([1.1, 0.0]),
                             np.array([0.0, 0.0]))


def test_reading_validation():
    with pytest.raises(ParameterError, match="layout"):
        PaperReading("diagonal")
    with pytest.raises(ParameterError, match="tolerance"):
        paper_sweep_time(LissajousPath(4e-3, 4e-3, 4.0, 1.1), (3e-3, 3e-3))
    assert ToleranceBox(1e-3, 1e-3).tx_m == 1e-3


@pytest.mark.parametrize("layout", ["centered", "aligned"])
@pytest.mark.parametrize("b_over_ty", [0.2, 0.5])  # 2B <= Ty: the degenerate "path" reading
def test_degenerate_path_boundary_is_zero_in_both_implementations(layout, b_over_ty):
    reading = PaperReading(layout, "path")
    path = LissajousPath(4e-3, b_over_ty * T.ty_m, 4.0, 1.1, 0.3)
    exact = paper_sweep_time(path, T, t_max_s=10.0, reading=reading)
    step = paper_sweep_time_stepping(path, T, t_max_s=10.0, dt_s=1e-3, reading=reading)
    assert exact.time_s == step.time_s == 0.0 and exact.covered and step.covered
    # just past the degenerate range both give a positive time again, within Δt
    path = LissajousPath(4e-3, 0.51 * T.ty_m, 4.0, 1.1, 0.3)
    exact = paper_sweep_time(path, T, t_max_s=10.0, reading=reading)
    step = paper_sweep_time_stepping(path, T, t_max_s=10.0, dt_s=1e-3, reading=reading)
    assert exact.time_s > 0 and abs(step.time_s - exact.time_s) <= 1e-3 + 1e-9


@pytest.mark.parametrize("omega, t_max", [(4.0, 1e308), (1e308, 60.0), (4.0, 1e9)])
def test_requests_over_the_crossing_budget_are_refused_up_front(omega, t_max):
    from pegvib_opt.search.sweep import paper_sweep_time

    tol = PegHole().tolerance_box()
    path = LissajousPath(4e-3, 4e-3, omega, 1.1, 0.0)
    with pytest.raises(ParameterError, match="omega_rad_s \\* t_max_s must be at most"):
        paper_sweep_time(path, tol, t_max_s=t_max)


def test_stepping_reference_refuses_too_many_steps():
    from pegvib_opt.search.sweep import paper_sweep_time_stepping

    path = LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0)
    with pytest.raises(ParameterError, match="t_max_s / dt_s must be at most"):
        paper_sweep_time_stepping(path, PegHole().tolerance_box(), t_max_s=1e6, dt_s=1e-6)
