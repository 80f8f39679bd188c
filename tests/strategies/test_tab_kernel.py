"""The compiled evaluation of a TabulatedPath (paths/_tab_kernel.py) returns the NumPy
code's values bit for bit: forward, backward passes, nodes, reflections and beyond."""

from __future__ import annotations

import numpy as np
import pytest

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths import RasterDesign, RobotLimits, Scene, SpiralDesign, WaypointDesign
from pegvib_opt.paths import _tab_kernel as K


@pytest.mark.parametrize("design", [SpiralDesign(3e-3), RasterDesign(2.5e-3),
                                    WaypointDesign(np.array([[3e-3, 0.0], [0.0, 3e-3],
                                                             [-3e-3, -2e-3]]))])
def test_compiled_tabulated_evaluation_is_bit_identical(design):
    ph = PegHole()
    scene = Scene(Uncertainty.symmetric_mm(5.59), ph.tolerance_box(),
                  RobotLimits.from_peg_hole(ph), trial_s=30.0)
    p = design.build(scene)
    T = p.duration_s
    rng = np.random.default_rng(1)
    tq = np.concatenate((np.linspace(0, 30, 3001), rng.uniform(-1, 40, 2000), p._t,
                         p._t + T, 2 * T - p._t, [T, 2 * T, 3 * T, 0.0, -0.5]))
    # the NumPy path (the reference): element by element below the compiled threshold
    ref_v = p._lin(p._vx, p._vy, tq.reshape(-1, 1), True)
    ref_p = p.position(tq.reshape(-1, 1))
    got_v = K.lin_eval(p._t, p._vx, p._vy, T, tq, True)
    got_p = K.hermite_eval(p._t, p._x, p._y, p._vx, p._vy, T, tq)
    for r, g in zip((*ref_v, *ref_p), (*got_v, *got_p), strict=True):
        assert np.array_equal(np.ravel(r), g)
    assert np.array_equal(np.hypot(*got_v), K.lin_norm(p._t, p._vx, p._vy, T, tq))
