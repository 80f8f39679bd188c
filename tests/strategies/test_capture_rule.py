"""The one capture rule of the bench and the field (issue 22, point 4) against an
independent event-driven simulation of the bench's stop: a real-time clock in fine
steps, a sensor sampling every 1/f_s of real time, a stop command taking effect t_d
later, the table clock frozen while stopped and the search resumed at the next sample
after a failed stop. Random polylines and Lissajous paths, random offsets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pegvib_opt.paths.capture import CaptureRule, capture_times
from pegvib_opt.paths.trajectories import LissajousPath, SampledPath


def _simulate(path, p, rule: CaptureRule, t_max: float, n_fine: int):
    """(search time, overshoots) of one offset by stepping the bench's clocks: real time
    in steps of T_s / n_fine (t_d a whole number of them), the table clock τ advancing
    only while the table moves."""
    ts = rule.sample_period_s
    dt = ts / n_fine
    nd = round(rule.stop_delay_s / dt)
    assert abs(nd * dt - rule.stop_delay_s) < 1e-12
    r2 = rule.radius_m ** 2

    def inside(m):
        x, y = path.position(m * dt)
        return (float(x) - p[0]) ** 2 + (float(y) - p[1]) ** 2 <= r2

    if inside(0):
        return 0.0, 0
    m, step, moving, stop_in, over, cmd_m = 0, 0, True, -1, 0, 0
    while m * dt <= t_max + rule.stop_delay_s:
        step += 1  # one fine step of real time
        if moving:
            m += 1
            if stop_in > 0:
                stop_in -= 1
                if stop_in == 0:  # the stop takes effect
                    moving = False
                    if inside(m):
                        return cmd_m * dt, over
                    over += 1
                    resume_at = (step // n_fine + 1) * n_fine  # the next sample
        elif step == resume_at:
            moving = True
            continue  # the sample that restarts the table reads the stopped position
        if step % n_fine == 0 and moving and stop_in < 0 and m * dt <= t_max + 1e-12:
            if inside(m):  # a sample: detection → stop command
                cmd_m, stop_in = m, nd
        if stop_in == 0:
            stop_in = -1
    return math.inf, over


def _random_polyline(rng, n=40, speed=0.02):
    pts = rng.uniform(-5e-3, 5e-3, (n, 2))
    seg = np.hypot(*np.diff(pts, axis=0).T)
    t = np.concatenate(([0.0], np.cumsum(seg / speed)))
    return SampledPath(t, pts[:, 0], pts[:, 1])


@pytest.mark.parametrize("seed", range(4))
def test_capture_times_match_simulated_stops(seed):
    rng = np.random.default_rng(seed)
    rule = CaptureRule(radius_m=2.25e-3, stop_delay_s=0.19, sample_period_s=0.04)
    if seed % 2:
        lis = LissajousPath(4e-3, 4e-3, rng.uniform(2.0, 6.0), rng.uniform(0.5, 1.5),
                            rng.uniform(0, math.pi))
        path = SampledPath.from_function(lis.position, 12.0, 1e-3)  # one object for both
    else:
        path = _random_polyline(rng)
    t_max = min(10.0, path.duration_s - 1.0)
    offs = rng.uniform(-4e-3, 4e-3, (60, 2))
    ct = capture_times(path, offs, rule, t_max_s=t_max)
    n_over = 0
    for i, p in enumerate(offs):
        t_sim, over = _simulate(path, p, rule, t_max, n_fine=8)
        assert ct.search_time_s[i] == pytest.approx(t_sim, abs=1e-9), i
        if math.isfinite(t_sim):
            assert ct.n_overshoots[i] == over, i
            assert bool(ct.first_stop_inside[i]) == (over == 0)
        n_over += over
    # the cases that matter occur: hits that overshoot, and captures
    assert n_over > 0 and np.isfinite(ct.search_time_s).mean() > 0.5


def test_capture_rule_refuses_bad_input():
    from pegvib_opt.errors import ParameterError

    with pytest.raises(ParameterError, match="radius_m"):
        CaptureRule(radius_m=0.0, stop_delay_s=0.19, sample_period_s=0.04)
    with pytest.raises(ParameterError, match="sample_period_s"):
        CaptureRule(radius_m=1e-3, stop_delay_s=0.19, sample_period_s=-1.0)


def test_field_capture_figures_are_the_rule_on_the_cell_centres():
    """The field's capture_fraction is the rule's per-offset outcome on its cell centres
    (the same function the bench section uses on the bench's offsets)."""
    from pegvib_opt.geometry import PegHole, Uncertainty
    from pegvib_opt.paths import RobotLimits, Scene, SpiralDesign
    from pegvib_opt.strategies.evaluate import capture_figures, evaluate_path

    ph = PegHole()
    scene = Scene(Uncertainty.symmetric_mm(5.59), ph.tolerance_box(),
                  RobotLimits.from_peg_hole(ph), trial_s=20.0)
    path = SpiralDesign(3e-3).build(scene)
    fig = evaluate_path(path, scene, t_max_s=20.0, resolution_m=0.4e-3, keep_field=True)
    xs, ys, _ = fig.field
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    rule = CaptureRule.from_limits(scene.limits)
    sp = path.sampled(21.0, path.default_dt_s())
    pick = np.random.default_rng(0).choice(X.size, 40, replace=False)
    offs = np.column_stack((X.ravel()[pick], Y.ravel()[pick]))
    sim = [_simulate(sp, p, rule, 20.0, n_fine=8) for p in offs]
    ct = capture_times(sp, offs, rule, t_max_s=20.0)
    assert np.allclose(ct.search_time_s, [s[0] for s in sim], atol=1e-9)
    frac, captured, med, p95 = capture_figures(path, scene, xs, ys, t_max_s=20.0)
    assert frac == pytest.approx(fig.capture_fraction)
    assert 0.0 < frac <= 1.0 and captured == pytest.approx(fig.captured_fraction)
    assert med <= p95 == fig.capture_p95_s
