"""Property test of the robot limits (issue 22): random designs of every family, drawn
from ranges wider than the families allow, under random scenes and limit sets, are
either refused with a reason (a ParameterError naming what is wrong) or built and
within every limit over the whole trial — never an internal error.

"Within the limits" is re-measured independently of RobotLimits.report: the path's own
velocity, acceleration and jerk at 100,000 random times of the trial plus a uniform
grid ten times finer than the check's, and the stop window's travel by a cumulative
sum of the speed on that grid.
"""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.geometry import PegHole
from pegvib_opt.paths import (
    LissajousDesign,
    RasterDesign,
    RobotLimits,
    Scene,
    SpiralDesign,
    WaypointDesign,
)
from pegvib_opt.search.frequency_search import uncertainty_for_ratio

PH = PegHole()
T = PH.tolerance_box()
LIMIT_SETS = [
    RobotLimits.from_peg_hole(PH, name="paper"),
    RobotLimits.from_peg_hole(PH, stop_rule="capture", name="capture"),
    RobotLimits.from_peg_hole(PH, stop_delay_s=0.02, sensor_rate_hz=500.0, max_accel_m_s2=2.0,
                              max_jerk_m_s3=50.0, stop_rule="capture", name="fast cell"),
    RobotLimits.from_peg_hole(PH, max_accel_m_s2=0.05, max_jerk_m_s3=0.5, name="soft table"),
]
TRIAL_S = 12.0
FAMILIES = ("lissajous", "spiral", "raster", "waypoints")


def _draw(family: str, rng, scene: Scene):
    t = min(T.tx_m, T.ty_m)
    v = scene.limits.design_speed_m_s
    speed = None if rng.random() < 0.3 else float(rng.uniform(0.05, 1.3) * v)
    if family == "lissajous":
        return LissajousDesign(k=float(rng.uniform(0.2, 3.0)),
                               theta_rad=float(rng.uniform(-math.pi, 2 * math.pi)),
                               omega_rad_s=None if rng.random() < 0.5
                               else float(rng.uniform(0.3, 8.0)),
                               safety_factor=float(rng.uniform(0.9, 1.3)))
    if family == "spiral":
        return SpiralDesign(float(rng.uniform(0.05, 1.2) * t), speed_m_s=speed,
                            mode=str(rng.choice(["linear", "angular"])),
                            overshoot=float(rng.uniform(0.0, 2.0)),
                            start_angle_rad=float(rng.uniform(-math.pi, 3 * math.pi)))
    if family == "raster":
        return RasterDesign(float(rng.uniform(0.1, 1.6) * t),
                            float(rng.uniform(-math.pi, math.pi)), speed_m_s=speed,
                            extend_m=None if rng.random() < 0.3 else float(rng.uniform(0, t)),
                            margin_m=None if rng.random() < 0.5
                            else float(rng.uniform(0, t / 2)))
    x0, x1, y0, y1 = scene.uncertainty.bounds_m
    n = int(rng.integers(1, 12))
    pts = np.column_stack((rng.uniform(1.1 * x0, 1.1 * x1, n), rng.uniform(1.1 * y0, 1.1 * y1, n)))
    if rng.random() < 0.2 and n > 1:  # repeated and nearly repeated waypoints
        pts[1] = pts[0] + rng.normal(0, 1e-10, 2)
    return WaypointDesign(pts, speed_m_s=speed)


def _independent_peaks(path, lim: RobotLimits, t_end: float, rng):
    dt = min(1e-4, lim.stop_delay_s / 500.0)
    grid = np.linspace(0.0, t_end, int(math.ceil(t_end / dt)) + 1)
    tt = np.concatenate((grid, rng.uniform(0.0, t_end, 100_000)))
    speed = np.hypot(*path.velocity(tt))
    acc = np.hypot(*path.acceleration(tt))
    jerk = np.hypot(*path.jerk(tt))
    sg = np.hypot(*path.velocity(grid))
    s = np.concatenate(([0.0], np.cumsum(0.5 * (sg[1:] + sg[:-1]) * dt)))
    lag = int(round(lim.stop_window_s / dt))
    window = float(np.max(s[lag:] - s[:-lag])) if lag < s.size else float(s[-1])
    # the trapezoid over-estimates a window by at most max|c̈| dt²/12 per step
    window -= float(acc.max()) * dt * dt / 12.0 * lag
    return float(speed.max()), float(acc.max()), float(jerk.max()), window


def _one(family: str, rng) -> str:
    lim = LIMIT_SETS[int(rng.integers(len(LIMIT_SETS)))]
    scene = Scene(uncertainty_for_ratio(float(rng.uniform(0.8, 6.0)), T), T, lim,
                  trial_s=TRIAL_S)
    try:
        d = _draw(family, rng, scene)
        path = d.build(scene)
        lim.check(path, t_end_s=TRIAL_S)
    except ParameterError as exc:
        msg = str(exc)
        assert msg and "t_s must be" not in msg, msg  # a refusal names the design's fault
        return "refused"
    v, a, j, w = _independent_peaks(path, lim, TRIAL_S, rng)
    tol = 1.0 + 1e-6
    # the speed limits (the stop rule is a travel limit, checked as one below)
    v_max = min(lim.max_speed_m_s, lim.chamfer_speed_limit_m_s, lim.sensor_speed_limit_m_s)
    assert v <= v_max * tol, (d, v, v_max)
    assert a <= lim.max_accel_m_s2 * tol, (d, a)
    assert j <= lim.max_jerk_m_s3 * tol, (d, j)
    assert w <= lim.stop_travel_limit_m * tol, (d, w, lim.stop_travel_limit_m)
    return "built"


def _run(family: str, n: int, seed: int):
    rng = np.random.default_rng(seed)
    out = {"built": 0, "refused": 0}
    for _ in range(n):
        out[_one(family, rng)] += 1
    # the ranges are drawn wide on purpose, but most designs must be buildable
    assert out["built"] >= n // 5, out
    return out


@pytest.mark.parametrize("family", FAMILIES)
def test_random_designs_are_refused_with_a_reason_or_within_every_limit(family):
    _run(family, 40, seed=22)


@pytest.mark.slow
@pytest.mark.timeout(3600)  # 1-5 min per family on a free core
@pytest.mark.parametrize("family", FAMILIES)
def test_a_thousand_random_designs_per_family(family):
    _run(family, 1000, seed=2022)
