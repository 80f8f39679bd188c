"""The tightened lower bound (issue 22, point 3: the start-up inside the stop windows and
the corners of U that a high quantile must reach) is still a lower bound: random legal
designs of every family (the property test's generator) and hand-made paths — a diagonal
raster at the widest spacing, paths that run straight to the corners — never beat it:
the guaranteed upper end of each figure's bracket is never below the bound. And it is tighter than the area bound alone
where the derivation says it must be."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.paths import RasterDesign, RobotLimits, Scene, WaypointDesign
from pegvib_opt.search.frequency_search import uncertainty_for_ratio
from pegvib_opt.strategies.bound import lower_bound
from pegvib_opt.strategies.evaluate import bound_key, evaluate_path

from .test_limits_property import FAMILIES, PH, T, _draw

LIMITS = [RobotLimits.from_peg_hole(PH, name="paper"),
          RobotLimits.from_peg_hole(PH, stop_rule="capture", name="capture"),
          RobotLimits.from_peg_hole(PH, stop_delay_s=0.02, sensor_rate_hz=500.0,
                                    max_accel_m_s2=2.0, max_jerk_m_s3=50.0,
                                    stop_rule="capture", name="fast cell")]
TRIAL = 12.0


def _check_not_beaten(path, scene) -> int:
    fig = evaluate_path(path, scene, t_max_s=TRIAL, resolution_m=min(T.tx_m, T.ty_m) / 20,
                        capture=False)
    rest, start = bound_key(path)
    lb = lower_bound(scene, target_fraction=fig.target_fraction, from_rest=rest,
                     start_m=start)
    assert fig.bound == lb
    for name in ("mean", "median", "p95", "coverage"):
        # the figure of the field as it is (unsearched offsets never engaged: a true
        # statistic of F, so it is bound too). The truth lies in [lower, upper]: the path
        # beats the bound only if even the upper end is below it
        b = getattr(fig, name)
        assert b.upper >= getattr(lb, f"{name}_s") * (1 - 1e-9), (name, b, lb)
    return 1


def _random(n: int, seed: int) -> int:
    rng = np.random.default_rng(seed)
    checked = 0
    for i in range(n):
        fam = FAMILIES[i % len(FAMILIES)]
        lim = LIMITS[int(rng.integers(len(LIMITS)))]
        scene = Scene(uncertainty_for_ratio(float(rng.uniform(1.5, 5.0)), T), T, lim,
                      trial_s=TRIAL)
        try:
            path = _draw(fam, rng, scene).build(scene)
            lim.check(path, t_end_s=TRIAL)
        except ParameterError:
            continue
        checked += _check_not_beaten(path, scene)
    return checked


def test_random_legal_designs_never_beat_the_tightened_bound():
    assert _random(12, seed=5) >= 4


@pytest.mark.slow
def test_many_random_legal_designs_never_beat_the_tightened_bound():
    assert _random(400, seed=6) >= 150


@pytest.mark.parametrize("lim", LIMITS, ids=lambda lim: lim.name)
def test_hand_made_paths_never_beat_the_tightened_bound(lim):
    scene = Scene(uncertainty_for_ratio(3.516, T), T, lim, trial_s=TRIAL)
    x0, x1, y0, y1 = scene.uncertainty.bounds_m
    h = T.tx_m / 2
    corners = np.array([[x1 - h, y1 - h], [x0 + h, y1 - h], [x0 + h, y0 + h],
                        [x1 - h, y0 + h], [x1 - h, y1 - h]])
    paths = [RasterDesign(math.sqrt(2) * T.tx_m * 0.999, math.pi / 4).build(scene),
             RasterDesign(T.tx_m, 0.0).build(scene),
             WaypointDesign(corners).build(scene),
             WaypointDesign(np.array([[0.0, 1.5e-3], [3e-3, 1.5e-3], [3e-3, -3e-3],
                                      [-4e-3, -3e-3], [-4e-3, 4e-3], [4e-3, 4e-3]])
                            ).build(scene)]
    for p in paths:
        lim.check(p, t_end_s=TRIAL)
        _check_not_beaten(p, scene)


def test_the_tightened_bound_is_tighter_where_derived():
    lim = RobotLimits.from_peg_hole(PH, stop_rule="capture")
    scene = Scene(uncertainty_for_ratio(3.516, T), T, lim)
    moving = lower_bound(scene, from_rest=False)  # no start-up, unknown start
    rest = lower_bound(scene, from_rest=True, start_m=(0.0, 0.0))
    area_only = (0.95 * scene.uncertainty.width_m * scene.uncertainty.height_m
                 - T.tx_m * T.ty_m) / math.hypot(T.tx_m, T.ty_m)
    # the start-up in the windows lengthens every quantile of a path from rest
    assert rest.p95_s > moving.p95_s and rest.median_s > moving.median_s
    # and the corners (reached from the centre) lengthen the 99.9 % coverage
    free = lower_bound(scene, from_rest=True, start_m=None)
    assert rest.coverage_s > free.coverage_s
    # the P95 is still the swept-area bound's: at least the arc length the area needs
    assert moving.p95_s * rest.speed_bound_m_s >= area_only * (1 - 1e-6)
