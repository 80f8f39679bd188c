"""The on-demand paper kernel against the full-matrix implementation it replaced.

The oracle below is the previous ``paper_sweep_time_map`` verbatim: every crossing up to
t_max, y for all of them in one (n_paths × n_crossings) matrix, then the union kernel
per line. The new kernel must give the same answers bit for bit.
"""

import math

import numpy as np
import pytest

from pegvib_opt.geometry import ToleranceBox
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search.sweep import (
    PaperReading,
    _boundaries,
    _crossings,
    paper_sweep_time_map,
)

from . import _reference_kernels as _ref


def _oracle(path, tolerance, k, theta, t_max, reading):
    tau, offsets, n_lines = _crossings(path, tolerance, reading, path.omega_rad_s * t_max)
    lo_b, hi_b = _boundaries(path, tolerance, reading)
    y = path.b_m * np.sin(np.outer(k, tau) + theta[:, None])
    phase = _ref.paper_batch(tau, np.ascontiguousarray(y), offsets, n_lines,
                                 tolerance.ty_m / 2.0, lo_b, hi_b)
    return phase / path.omega_rad_s


READINGS = [PaperReading(lay, bd) for lay in ("centered", "aligned")
            for bd in ("uncertainty", "path")]


@pytest.mark.parametrize("seed", range(4))
def test_bit_identical_to_the_full_matrix_oracle_on_random_cases(seed):
    rng = np.random.default_rng(seed)
    n_total = 0
    n_finite = 0
    for _ in range(10):  # 10 random geometries x 4 readings x 80 (k, θ) per seed
        tx, ty = rng.uniform(1e-3, 5e-3, 2)
        tol = ToleranceBox(tx, ty)
        a, b = rng.uniform(0.2, 4.0, 2) * np.array([tx, ty])
        w = rng.uniform(0.5, 20.0)
        t_max = rng.choice([5.0, 20.0, 60.0])
        path = LissajousPath(a, b, w, 1.0)
        k = rng.uniform(0.2, 3.0, 80)
        k[:5] = [1.0, 0.5, 2.0, 1.5, 1.2]  # rational ratios (repeating or never covering)
        th = rng.uniform(-math.pi, 2 * math.pi, 80)
        th[:3] = 0.0
        for reading in READINGS:
            got = paper_sweep_time_map(path, tol, k, th, t_max_s=t_max, reading=reading)
            want = _oracle(path, tol, k, th, t_max, reading)
            assert np.array_equal(got, want), (reading, np.nonzero(got != want))
            n_total += k.size
            n_finite += int(np.isfinite(got).sum())
    assert n_total >= 2500 and 0.2 * n_total < n_finite < n_total  # both outcomes exercised


def test_cost_stops_at_the_covering_crossing():
    # the answer at t_max = 960 s equals the one at 60 s whenever covered by 60 s
    tol = ToleranceBox(3.18e-3, 3.18e-3)
    path = LissajousPath(4e-3, 4e-3, 4.0, 1.0)
    rng = np.random.default_rng(7)
    k, th = rng.uniform(0.5, 1.5, 500), rng.uniform(0, math.pi, 500)
    t60 = paper_sweep_time_map(path, tol, k, th, t_max_s=60.0)
    t960 = paper_sweep_time_map(path, tol, k, th, t_max_s=960.0)
    fin = np.isfinite(t60)
    assert fin.mean() > 0.8
    assert np.array_equal(t60[fin], t960[fin])
    assert np.all(t960[~fin] > 60.0)


def test_fast_sincos_is_within_its_stated_bound_of_libm():
    # the rotation's seeds are checked against SINCOS_ERR; libm is the outside reference
    from numba import njit

    from pegvib_opt.search._kernels import SINCOS_ERR, _sincos

    @njit
    def worst(x):
        m = 0.0
        for v in x:
            s, c = _sincos(v)
            m = max(m, abs(s - np.sin(v)), abs(c - np.cos(v)))
        return m

    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-1e6, 1e6, 200_000), rng.uniform(-10, 10, 200_000),
                        np.arange(-400, 400) * (math.pi / 4),  # the reduction's edges
                        np.arange(-400, 400) * (math.pi / 4) + 1e-9])
    assert worst(x) <= SINCOS_ERR / 2


@pytest.mark.parametrize("seed", range(2))
def test_fallback_paths_give_the_same_bits(seed):
    # an error bound so large that every rotated line is unsure (rerun with sines), and
    # no rotation at all (families 0): both must still equal the full-matrix oracle; so
    # must seeds all from sines (no mirrors) and a mirror bound so large that all are unsure
    from pegvib_opt.search import _kernels
    from pegvib_opt.search.sweep import _families, _mirrors

    rng = np.random.default_rng(100 + seed)
    for _ in range(5):
        tx, ty = rng.uniform(1e-3, 5e-3, 2)
        tol = ToleranceBox(tx, ty)
        a, b = rng.uniform(0.2, 4.0, 2) * np.array([tx, ty])
        path = LissajousPath(a, b, rng.uniform(0.5, 20.0), 1.0)
        k, th = rng.uniform(0.2, 3.0, 60), rng.uniform(-math.pi, 2 * math.pi, 60)
        reading = PaperReading()
        tau, off, nl = _crossings(path, tol, reading, path.omega_rad_s * 20.0)
        lo_b, hi_b = _boundaries(path, tol, reading)
        fam, dev = _families(tau, off, nl)
        sf, st, ds = _mirrors(tau, off, nl, fam)
        want = _oracle(path, tol, k, th, 20.0, reading)
        for f, d, m, dm in ((fam, 1.0, sf, ds), (np.zeros_like(fam), dev, sf, ds),
                            (fam, dev, sf, ds), (fam, dev, np.full_like(sf, -1), ds),
                            (fam, dev, sf, 1.0)):
            got = _kernels.paper_on_demand(tau, off, nl, f, d, m, st, dm, k, th, b, ty / 2,
                                           lo_b, hi_b)
            assert np.array_equal(got / path.omega_rad_s, want)


def test_crossing_families_are_found_and_irregular_lines_refused():
    from pegvib_opt.search.sweep import _families

    tol = ToleranceBox(3.18e-3, 3.18e-3)
    path = LissajousPath(4e-3, 4e-3, 4.0, 1.0)
    tau, off, nl = _crossings(path, tol, PaperReading(), 4.0 * 60.0)
    fam, dev = _families(tau, off, nl)
    assert fam.tolist() == [1, 2, 2, 2, 1]  # x = ±A touch once per period, inner lines twice
    assert 0.0 < dev < 1e-11
    bent = tau.copy()
    bent[off[2] + 5] += 1e-6  # no longer an exact progression: that line gets sines
    assert _families(bent, off, nl)[0].tolist() == [1, 2, 0, 2, 1]


def test_mirror_lines_seeds_are_found_within_their_bound():
    from pegvib_opt.search.sweep import _families, _mirrors

    tol = ToleranceBox(3.18e-3, 3.18e-3)
    path = LissajousPath(4e-3, 4e-3, 4.0, 1.0)
    tau, off, nl = _crossings(path, tol, PaperReading(), 4.0 * 60.0)
    fam, _ = _families(tau, off, nl)
    sf, st, ds = _mirrors(tau, off, nl, fam)
    # x = +A from -A, the inner lines from their mirrors, x = 0's second family from its first
    assert sf.tolist() == [-1, -1, -1, -1, -1, 4, 2, 3, 0, -1]
    assert 0.0 < ds < 1e-11
    for j in np.nonzero(sf >= 0)[0]:
        m = sf[j]
        assert sf[m] < 0 and m < j and abs(st[j]) == 1.0
        tj, tm = tau[off[j // 2] + j % 2], tau[off[m // 2] + m % 2]
        assert abs(tj - (tm + st[j] * math.pi)) <= ds
    # aligned lines are not symmetric: fewer mirrors, never a wrong one
    tau, off, nl = _crossings(path, tol, PaperReading("aligned"), 4.0 * 60.0)
    fam, _ = _families(tau, off, nl)
    sf, st, ds = _mirrors(tau, off, nl, fam)
    for j in np.nonzero(sf >= 0)[0]:
        m = sf[j]
        tj, tm = tau[off[j // 2] + j % 2], tau[off[m // 2] + m % 2]
        assert abs(tj - (tm + st[j] * math.pi)) <= ds


@pytest.mark.parametrize("ratio", [0.6, 1.0, 1.2, 1.6, 2.0, 3.0, 2.0 + 1e-12, 3.0 - 1e-12, 2.5])
def test_bit_identical_near_the_kernels_lower_bound(ratio):
    # th - tl = ratio x 2h: the kernel's lower bound on the answer (no line covers before
    # its m-th crossing, m = ceil(ratio)) is reached (ratio 0.6, 1.2: some answers equal
    # it) or is at its edge (whole ratios, both sides of one)
    rng = np.random.default_rng(int(ratio * 1000))
    tx = ty = 3e-3
    tol = ToleranceBox(tx, ty)
    k = rng.uniform(0.2, 3.0, 200)
    k[:4] = [1.0, 0.5, 2.0, 1.5]
    th = rng.uniform(-math.pi, 2 * math.pi, 200)
    for reading in READINGS:
        # uncertainty reading: th - tl = 2B; path reading: th - tl = 2B - ty
        b = ratio * ty / 2 if reading.boundary == "uncertainty" else (ratio + 1) * ty / 2
        path = LissajousPath(2.5 * tx, b, 4.0, 1.0)
        got = paper_sweep_time_map(path, tol, k, th, t_max_s=20.0, reading=reading)
        want = _oracle(path, tol, k, th, 20.0, reading)
        assert np.array_equal(got, want), (reading, np.nonzero(got != want))


@pytest.mark.parametrize("ratio", [10.0, 25.0, 60.0])
def test_bit_identical_with_many_buckets(ratio):
    # B / h up to 60: tens of y buckets per line, phase-1 chunks of 2 x buckets crossings
    rng = np.random.default_rng(int(ratio))
    tol = ToleranceBox(2e-3, 2e-3)
    path = LissajousPath(3e-3, ratio * 1e-3, 20.0, 1.0)
    k, th = rng.uniform(0.2, 3.0, 100), rng.uniform(-math.pi, 2 * math.pi, 100)
    for reading in READINGS:
        got = paper_sweep_time_map(path, tol, k, th, t_max_s=60.0, reading=reading)
        want = _oracle(path, tol, k, th, 60.0, reading)
        assert np.array_equal(got, want), (reading, np.nonzero(got != want))
        assert 0.0 < np.isfinite(got).mean()
