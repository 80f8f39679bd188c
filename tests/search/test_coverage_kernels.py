"""The Lissajous first-hit kernel that finds the rows per event
(:func:`pegvib_opt.search._kernels.lissajous_first_hit_arcs`) gives the same field, bit
for bit, as the per-row scan over the event tables it replaced (kept as the oracle:
``coverage_field._lissajous_first_hit_scan``), on full grids and on scattered points."""

import math

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search import coverage_field as cf


def _cases(seed: int, n: int):
    rng = np.random.default_rng(seed)
    T = PegHole().tolerance_box()
    for _ in range(n):
        a = float(rng.choice([4e-3, 0.0, 2.5e-3, 6e-3]))  # 0: no x motion
        b = float(rng.choice([4e-3, 0.0, 3e-3]))  # 0: no y motion
        path = LissajousPath(a, b, 4.0, rng.uniform(0.3, 2.0), rng.uniform(-math.pi, math.pi),
                             x0_m=float(rng.choice([0.0, 3e-4])))
        grow = rng.choice([0.0, 1e-5, -1e-5, 2e-4], size=2)  # the bracket's grown boxes
        yield path, T.tx_m / 2 + grow[0], T.ty_m / 2 + grow[1], \
            4.0 * float(rng.choice([60.0, 7.0, 0.5]))


@pytest.mark.parametrize("half_mm", [5.59, 4.59, 1.2])
def test_rows_per_event_equal_the_row_scan_on_grids(half_mm):
    T = PegHole().tolerance_box()
    g = cf._grid(Uncertainty.symmetric_mm(half_mm), min(T.tx_m, T.ty_m) / 40)
    ncol, nrow = g.xs.size, g.ys.size
    ptr = np.arange(ncol + 1, dtype=np.int64) * nrow
    rows = np.tile(g.ys, ncol)
    hit = 0
    for path, hx, hy, tau in _cases(int(half_mm * 100), 60):
        new = cf._lissajous_first_hit(path, hx, hy, g.xs, ptr, rows, tau)
        old = cf._lissajous_first_hit_scan(path, hx, hy, g.xs, ptr, rows, tau)
        assert np.array_equal(new, old), (path, hx, hy, tau)
        hit += bool(np.isfinite(new).any())
    assert hit >= 20  # the comparison is not of all-inf fields


def test_rows_per_event_equal_the_row_scan_on_scattered_points():
    # columns with no, one or many points, rows ascending within a column, repeats
    rng = np.random.default_rng(7)
    for path, hx, hy, tau in _cases(11, 60):
        ncol = int(rng.integers(1, 40))
        cols = np.sort(rng.uniform(-6e-3, 6e-3, ncol))
        counts = rng.integers(0, 30, ncol)
        ptr = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
        rows = np.concatenate([np.sort(rng.choice(np.linspace(-6e-3, 6e-3, 50), c))
                               for c in counts]) if counts.sum() else np.zeros(0)
        new = cf._lissajous_first_hit(path, hx, hy, cols, ptr, rows, tau)
        old = cf._lissajous_first_hit_scan(path, hx, hy, cols, ptr, rows, tau)
        assert np.array_equal(new, old), (path, hx, hy, tau)


def test_weighted_quantile_sorts_less_and_equals_the_full_sort():
    from pegvib_opt.search._partition import SortedWeights, weighted_quantile

    rng = np.random.default_rng(3)
    for it in range(400):
        n = int(rng.integers(1, 20000))
        v = rng.uniform(0, 60, n) if it % 2 else np.round(rng.uniform(0, 60, n), 1)  # ties
        v[rng.random(n) < [0.0, 0.001, 0.3][it % 3]] = np.inf
        w = np.ldexp(1.0, -2 * rng.choice([0, 1, 2, 5], size=n, p=[0.7, 0.1, 0.1, 0.1]))
        total = float([w.sum(), float(n)][it % 2])
        q = float([0.5, 0.95, 0.999, 1.0, rng.uniform(0, 1)][it % 5])
        assert weighted_quantile(v, w, total, q) == SortedWeights(v, w, total).quantile(q)
