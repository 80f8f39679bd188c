"""The Fig 4.4 controller: Eq 4.3, Fig 4.5, the step sequence on scripted samples,
and closed-loop behaviour on the bench (incl. the ablations)."""

import math

import numpy as np
import pytest

from pegvib_opt import ParameterError
from pegvib_opt.engagement.bench import Observation, SimulatedBench
from pegvib_opt.engagement.strategy import (
    ForceStrategy,
    StrategyParams,
    move_up_h1,
    verification_depth_h2,
)
from pegvib_opt.paths.trajectories import LissajousPath

A = 3.999e-3
PATH = LissajousPath(A, A, 3.984, 1.1, 0.0)
POINTS = [(-A, -A), (0, -A), (A, -A), (A, 0), (A, A), (0, A), (-A, A), (-A, 0)]


def obs(t, fz, z=0.0, z_done=True, moving=False):
    return Observation(t, np.array([0, 0, fz, 0, 0, 0], float), z, z_done, moving)


def test_eq_4_3_and_fig_4_5():
    # h1 = c33 [fz - (1 - s) Fzs]: 2e-6 * (115 - 0.8 * 42) = 0.1628 mm
    assert move_up_h1(115.0, 42.0, 0.2, 2e-6) == pytest.approx(2e-6 * (115 - 33.6))
    assert move_up_h1(10.0, 42.0, 0.2, 2e-6) == 0.0  # never a move down
    # h2 = 2 r sin(gamma): the height span of a tilted bottom face of diameter 2r
    assert verification_depth_h2(12.65e-3, math.radians(1.0)) == pytest.approx(
        25.3e-3 * math.sin(math.radians(1.0)))
    with pytest.raises(ParameterError, match="safety_factor"):
        move_up_h1(100.0, 42.0, 1.5, 2e-6)
    with pytest.raises(ParameterError, match="c33_m_per_n must be > 0"):
        move_up_h1(100.0, 42.0, 0.2, -2e-6)


@pytest.mark.parametrize("kw, match", [
    ({"h_t_m": 0.7e-3}, "h_t_m must be < 0.67 mm"),
    ({"h_t_m": -0.1e-3}, "h_t_m must be > 0"),
    ({"safety_factor": -0.1}, "safety_factor"),
    ({"f_zs_n": math.nan}, "f_zs_n must be a finite"),
    ({"move_up": "yes"}, "move_up must be true or false"),
])
def test_strategy_rejects_bad_parameters(kw, match):
    with pytest.raises(ParameterError, match=match):
        StrategyParams(**kw)


def test_step_sequence_on_scripted_samples():
    p = StrategyParams(h_t_m=0.3e-3, f_zs_n=42.0, safety_factor=0.2, c33_m_per_n=2e-6)
    c = ForceStrategy(p)
    cmd = c.on_sample(obs(0.00, 0.0, z=5e-4, z_done=True))
    assert cmd.z_target_m == pytest.approx(-0.3e-3)  # step 1
    assert c.on_sample(obs(0.04, 100.0, z=-0.3e-3)) is None  # move done, settle
    cmd = c.on_sample(obs(0.08, 100.0, z=-0.3e-3))  # steps 2-4
    assert cmd.z_target_m == pytest.approx(-0.3e-3 + 2e-6 * (100 - 33.6))
    assert cmd.table is None
    cmd = c.on_sample(obs(0.12, 35.0, z=cmd.z_target_m))  # lift done -> step 5
    assert cmd.table == "start"
    assert c.on_sample(obs(0.16, 30.0, moving=True)) is None  # step 6
    cmd = c.on_sample(obs(0.20, 1.0, moving=True))
    assert cmd.table == "stop"  # step 7
    assert c.on_sample(obs(0.24, 0.5, moving=True)) is None  # still coasting (t_d)
    cmd = c.on_sample(obs(0.40, 0.5, z=-1e-4, moving=False))
    assert cmd.z_target_m == pytest.approx(-1e-4 - p.h2_m)  # step 8
    c.on_sample(obs(0.44, 0.5, z=-1e-4 - p.h2_m))
    cmd = c.on_sample(obs(0.48, 150.0, z=-1e-4 - p.h2_m))  # step 9: force -> step 3/4
    assert cmd.z_target_m is not None and cmd.z_target_m > -1e-4 - p.h2_m
    assert "false detection" in cmd.note
    # ... and the same controller reaches step 10 on a true detection
    c.on_sample(obs(0.52, 30.0, z=cmd.z_target_m))
    c.on_sample(obs(0.56, 1.0, moving=True))
    c.on_sample(obs(0.80, 1.0, moving=False))
    c.on_sample(obs(0.84, 1.0))
    assert c.on_sample(obs(0.88, 1.0)).insert


def test_zero_force_at_step_2_inserts_at_once():
    res = SimulatedBench().run_trial(ForceStrategy(), PATH, (1e-3, 0.5e-3),
                                     rng=np.random.default_rng(0))
    assert res.outcome == "engaged" and res.n_search_movements == 0


def test_point_5_search_time_matches_geometric_entry_time():
    # analytic oracle: the first table time at which |p - c(t)| <= w + cR; the controller
    # sees it at the next 25 Hz sample (one period late at most, plus the lift period)
    t = np.linspace(0, 1, 100001)
    cx, cy = PATH.position(t)
    t_in = t[np.argmax(np.hypot(A - cx, A - cy) <= 2.25e-3)]
    res = SimulatedBench().run_trial(ForceStrategy(), PATH, (A, A),
                                     rng=np.random.default_rng(1))
    assert res.success and res.n_search_movements == 1
    # lateral friction deflection (<~0.5 mm) may shift the entry slightly
    assert t_in - 0.04 <= res.search_time_s <= t_in + 0.08 + 1e-9


def test_full_strategy_engages_most_points_and_ablation_shows_problem_1():
    bench = SimulatedBench()
    full = [bench.run_trial(ForceStrategy(), PATH, p, rng=np.random.default_rng(i))
            for i, p in enumerate(POINTS)]
    noh2 = [bench.run_trial(ForceStrategy(StrategyParams(verify_h2=False)), PATH, p,
                            rng=np.random.default_rng(i)) for i, p in enumerate(POINTS)]
    # with the chamfer's reaction, a Step-9 check near the mouth's edge can read force
    # (a false rejection) and cost a further search; most points still engage
    assert sum(r.success for r in full) >= 6
    assert not any(r.outcome == "false_insert" for r in full)
    assert sum(r.outcome == "false_insert" for r in noh2) >= 3
    # every false insertion began as a zero-force stop the bench diagnoses as wrong
    for r in noh2:
        if r.outcome == "false_insert":
            assert r.n_lost_contact_outside + r.n_overshoots >= 1
    # the full strategy needed repeated search movements where a detection was false
    assert any(r.n_search_movements > 1 for r in full)
    for r in full:
        if r.success:
            assert r.n_search_movements == r.n_false_detections + 1


@pytest.mark.parametrize("reading", ["literal", "stop_height"])
def test_no_move_up_keeps_the_force_high_problem_2(reading):
    bench = SimulatedBench()
    p = POINTS[2]
    sp = StrategyParams(step9_return=reading)
    full = bench.run_trial(ForceStrategy(sp), PATH, p, rng=np.random.default_rng(3))
    nomu = bench.run_trial(ForceStrategy(sp.replace(move_up=False)), PATH, p,
                           rng=np.random.default_rng(3))
    # search-phase vertical force: without Step 4 the peg keeps the Step-1 force
    # (~140 N) instead of ~(1-s)Fzs
    assert nomu.peak_search_fz_n > 1.5 * full.peak_search_fz_n
    if reading == "literal":
        # ... so friction deflects the tip more (under "stop_height" the trial's largest
        # deflection is the Step-10 insertion on the chamfer, not the search)
        assert nomu.max_lateral_deflection_m > 1.5 * full.max_lateral_deflection_m


def test_strategy_imports_only_the_protocol():
    import ast
    import inspect

    import pegvib_opt.engagement.strategy as st

    mods = {n.module for n in ast.walk(ast.parse(inspect.getsource(st)))
            if isinstance(n, ast.ImportFrom)}
    assert "protocol" in mods
    assert not mods & {"bench", "params", "contact", "surface", "mount"}


def test_bench_counts_events_not_notes():
    from pegvib_opt.engagement.protocol import Command, Event

    class Ctl:
        def __init__(self):
            self.n = 0

        def on_sample(self, obs):
            self.n += 1
            if self.n == 1:  # a reworded note: the event still counts
                return Command(note="rejected (reworded)", events=(Event.FALSE_DETECTION,))
            if self.n == 2:  # a note that mentions it but carries no event: not counted
                return Command(note="false detection", events=())
            return Command(insert=True, events=(Event.INSERT,))

    res = SimulatedBench().run_trial(Ctl(), PATH, (1e-3, 0.0))
    assert res.n_false_detections == 1
    assert res.event_log[0].events == (Event.FALSE_DETECTION,)


@pytest.mark.parametrize("reading", ["literal", "stop_height"])
def test_step9_readings_resume_from_their_heights(reading):
    """Step 9's "going back to Step 3" (paper 4.4): "literal" resumes from the height
    after the h2 move-down, "stop_height" first moves back up h2 to the stop height."""
    p = StrategyParams(h_t_m=0.3e-3, f_zs_n=42.0, safety_factor=0.2, c33_m_per_n=2e-6,
                       step9_return=reading)
    c = ForceStrategy(p)
    c.on_sample(obs(0.00, 0.0, z=5e-4))
    c.on_sample(obs(0.04, 30.0, z=-0.3e-3))
    assert c.on_sample(obs(0.08, 30.0, z=-0.3e-3)).table == "start"
    assert c.on_sample(obs(0.12, 1.0, moving=True)).table == "stop"
    z_stop = -0.3e-3
    cmd = c.on_sample(obs(0.40, 0.5, z=z_stop, moving=False))
    assert cmd.z_target_m == pytest.approx(z_stop - p.h2_m)
    c.on_sample(obs(0.44, 80.0, z=z_stop - p.h2_m))
    cmd = c.on_sample(obs(0.48, 80.0, z=z_stop - p.h2_m))  # force: false detection
    assert "false detection" in cmd.note
    if reading == "stop_height":
        assert cmd.z_target_m == pytest.approx(z_stop) and cmd.table is None
        cmd = c.on_sample(obs(0.52, 30.0, z=z_stop))  # back at the stop height: Step 3
        assert cmd.table == "start"
    else:  # Step 3 at once, from the lower height: Step 4 lifts by h1 only
        h1 = 2e-6 * (80.0 - 0.8 * 42.0)
        assert cmd.z_target_m == pytest.approx(z_stop - p.h2_m + h1)
    with pytest.raises(ParameterError, match="step9_return must be one of"):
        StrategyParams(step9_return="back")
