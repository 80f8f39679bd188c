"""The chunked polyline kernel (strategies/field.py, issue 25) gives the reference
segment-by-segment kernel's field bit for bit: random walks, zig-zags over the same
ground, repeated points, vertical and horizontal segments, segments longer than U, grown
and shrunk boxes, and any chunk size."""

from __future__ import annotations

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths.trajectories import SampledPath
from pegvib_opt.strategies import field as F

PH = PegHole()
T = PH.tolerance_box()


def _paths(rng):
    n = 3000
    walk = np.cumsum(rng.normal(0, 1e-4, (n, 2)), axis=0)
    zig = np.column_stack((np.tile([-4e-3, 4e-3], n // 2), np.linspace(-3e-3, 3e-3, n)))
    grid = np.round(rng.uniform(-6e-3, 6e-3, (400, 2)) / 1e-3) * 1e-3  # axis steps, repeats
    grid = np.repeat(grid, 2, axis=0)
    grid[1::2, 0] = grid[::2, 0] + rng.choice([-1, 0, 1], 400) * 2e-3
    long = rng.uniform(-2e-2, 2e-2, (30, 2))
    for pts in (walk, zig, grid, long):
        t = np.cumsum(rng.uniform(1e-4, 1e-2, len(pts)))
        t -= t[0]
        yield SampledPath(t, pts[:, 0], pts[:, 1])


@pytest.mark.parametrize("seed", range(3))
def test_chunked_kernel_is_bit_identical(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    unc = Uncertainty.symmetric_mm(float(rng.uniform(2.0, 8.0)))
    for sp in _paths(rng):
        for grow in (0.0, 6e-5, -6e-5):
            ref = F.polyline_first_hit(sp, T, unc, t_max_s=sp.duration_s,
                                       resolution_m=T.tx_m / 25, grow_m=(grow, grow),
                                       engine="reference")[2]
            for chunk in (1, 7, 16, 100):
                monkeypatch.setattr(F, "_CHUNK", chunk)
                got = F.polyline_first_hit(sp, T, unc, t_max_s=sp.duration_s,
                                           resolution_m=T.tx_m / 25, grow_m=(grow, grow))[2]
                assert np.array_equal(ref, got), (chunk, grow)
        assert np.isfinite(ref).any()
