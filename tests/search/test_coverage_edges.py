"""Edge cells of U (symmetric rounding), the worst-case bracket, and the streamed
polyline kernel against the padded-event kernel it replaced."""

import math

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath, SampledPath
from pegvib_opt.search import _kernels
from pegvib_opt.search.coverage import (
    coverage_time,
    engagement_time_stats,
    engagement_times,
    first_hit_times,
)
from pegvib_opt.search.vibration import amplitudes

from . import _reference_kernels as _ref

T = PegHole().tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
AMP = amplitudes(U, T)  # Eq 3.3 with the equal sign: the box just reaches the edges of U
EX1 = LissajousPath(AMP.a_m, AMP.b_m, 4.0, 1.1, 0.0)


def _edges(f):
    return {"-x": f[0, :], "+x": f[-1, :], "-y": f[:, 0], "+y": f[:, -1]}


def test_grid_is_mirror_symmetric_bit_for_bit():
    xs, ys, _ = first_hit_times(EX1, T, U, t_max_s=1.0)
    assert np.array_equal(xs, -xs[::-1]) and np.array_equal(ys, -ys[::-1])


@pytest.mark.parametrize("shape", ["ellipse", "raster"])
def test_all_four_edges_are_hit_alike_by_a_mirror_symmetric_path(shape):
    """A path symmetric under x → −x and y → −y must hit the same cells on opposite edges
    (with the box shrunk by half a cell, as for the guaranteed upper bound)."""
    a, b = AMP.a_m, AMP.b_m
    if shape == "ellipse":  # one full turn x = A sin, y = B cos
        path, t_max = LissajousPath(a, b, 4.0, 1.0, math.pi / 2), 2 * math.pi / 4.0 + 1e-9
    else:  # a tight raster over the 2A x 2B rectangle, rows Ty/4 apart, 1e5 samples
        rows = np.linspace(-b, b, int(np.ceil(2 * b / (T.ty_m / 4))) + 1)
        xs = np.concatenate([np.linspace(-a, a, 1000)[:: (1 if i % 2 == 0 else -1)]
                             for i in range(rows.size)])
        ys = np.repeat(rows, 1000)
        t = np.arange(xs.size) * 1e-3
        path, t_max = SampledPath(t, xs, ys), float(t[-1])
    xs, ys, _ = first_hit_times(path, T, U, t_max_s=1e-3)
    h = (xs[-1] - xs[0]) / (xs.size - 1)  # the cell side (U is square here)
    _, _, f = first_hit_times(path, T, U, t_max_s=t_max, grow_m=(-h / 2, -h / 2))
    e = {k: np.isfinite(v) for k, v in _edges(f).items()}
    assert np.array_equal(e["-x"], e["+x"][::-1] if shape == "ellipse" else e["+x"])
    assert np.array_equal(e["-y"], e["+y"][::-1] if shape == "ellipse" else e["+y"])
    for name, hit in e.items():
        assert hit.mean() > (0.02 if shape == "ellipse" else 0.999), name
    if shape == "raster":
        assert np.isfinite(f).all()


def test_example_1_upper_bounds_are_finite_at_99_and_99_9_percent():
    for q in (0.99, 0.999):
        r = coverage_time(EX1, T, U, target_fraction=q)
        assert r.covered and math.isfinite(r.time_s), q
        assert r.time_lower_s <= r.estimate_s <= r.time_s < 60.0


def test_worst_case_of_example_1_is_unbounded_with_the_reason():
    s = engagement_time_stats(EX1, T, U)
    assert math.isinf(s.worst_lower_s) and math.isinf(s.worst_upper_s)
    assert s.worst_reason.startswith("unbounded") and "corner" in s.worst_reason
    # the exact criterion (q = 1) agrees: provably not reached, not "15.32 s"
    r = coverage_time(EX1, T, U, target_fraction=1.0)
    assert math.isinf(r.time_lower_s) and math.isinf(r.time_s) and not r.covered
    assert math.isinf(r.estimate_s)  # the estimate stays inside the bracket
    # the old "worst" (the largest time over the cell centres) is finite: it is not a bound
    _, _, f = first_hit_times(EX1, T, U)
    assert np.isfinite(f).all()


def _brute_sup(path, t_max, dt, n):
    """Largest first-hit time over an n x n raster of U including its edges (sampled)."""
    t = np.arange(0.0, t_max + dt, dt)
    cx, cy = path.position(t)
    worst = 0.0
    for px in np.linspace(-5.59e-3, 5.59e-3, n):
        inx = np.abs(cx - px) <= T.tx_m / 2
        ti, yi = t[inx], cy[inx]
        hit = np.abs(yi[None, :] - np.linspace(-5.59e-3, 5.59e-3, n)[:, None]) <= T.ty_m / 2
        if not hit.any(axis=1).all():
            return math.inf
        worst = max(worst, float(ti[np.argmax(hit, axis=1)].max()))
    return worst


def test_worst_case_bracket_contains_the_brute_force_worst():
    path = LissajousPath(AMP.a_m * 1.05, AMP.b_m * 1.05, 4.0, 1.1, 0.0)
    brute = _brute_sup(path, 20.0, 1e-3, 161)
    for div in (20, 40):
        f, s = engagement_times(path, T, U, t_max_s=20.0, resolution_m=T.tx_m / div)
        assert s.worst_reason == "guaranteed bracket"
        assert s.worst_lower_s >= f.max()
        assert s.worst_lower_s - 1e-9 <= brute <= s.worst_upper_s + 1e-3
        assert s.worst_lower_s <= s.worst_upper_s


def _random_polylines(rng):
    for _ in range(6):
        n = int(rng.integers(50, 400))
        t = np.cumsum(rng.uniform(1e-3, 2e-2, n))
        x = np.cumsum(rng.normal(0, 4e-4, n))
        y = np.cumsum(rng.normal(0, 4e-4, n))
        x[rng.integers(0, n, n // 10)] = x[0]  # some vertical and repeated pieces
        yield t, x, y


def test_streamed_polyline_kernel_is_bit_identical_to_the_padded_events():
    rng = np.random.default_rng(3)
    for t, x, y in _random_polylines(rng):
        cols = np.linspace(x.min() - 2e-3, x.max() + 2e-3, 37)
        rows = np.linspace(y.min() - 2e-3, y.max() + 2e-3, 29)
        for hx, hy in ((1.5e-3, 1.5e-3), (4e-4, 2e-3)):
            got = _kernels.polyline_first_hit(t, x, y, cols, rows, hx, hy, 0.0, 0.0)
            want = _ref.sampled_first_hit(t, x, y, cols, rows, hx, hy)
            assert np.array_equal(got, want)
            assert 0.05 < np.isfinite(got).mean() < 1.0 or np.isfinite(got).all()
