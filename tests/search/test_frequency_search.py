"""Grids, Optuna search (seeded, resumable) and the robust-k criterion."""

import math

import numpy as np
import optuna
import pytest
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState

from pegvib_opt import ParameterError
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.search.frequency_search import (
    SweepProblem,
    grid_sweep_times,
    robust_k,
    uncertainty_for_ratio,
)
from pegvib_opt.search.optuna_search import optimise_k_theta

T = PegHole().tolerance_box()
PROB = SweepProblem(T, Uncertainty.symmetric_mm(5.59))


def test_grid_matches_pointwise_and_parallel_matches_serial(tmp_path):
    from pegvib_opt.runs.parallel import DataCache

    ks = np.linspace(0.8, 1.3, 11)
    th = np.radians([0.0, 30.0, 90.0])
    g1 = grid_sweep_times(PROB, ks, th, n_jobs=1, chunk_rows=3)
    g2 = grid_sweep_times(PROB, ks, th, n_jobs=2, chunk_rows=3, memory=DataCache(tmp_path))
    assert np.array_equal(g1, g2)
    assert g1[4, 1] == PROB.sweep_time(ks[4], th[1])
    # cached second run returns the same
    g3 = grid_sweep_times(PROB, ks, th, n_jobs=1, chunk_rows=3, memory=DataCache(tmp_path))
    assert np.array_equal(g1, g3)


def test_coverage_criterion_problem():
    p = SweepProblem(T, Uncertainty.symmetric_mm(5.59), criterion="coverage",
                     target_fraction=0.99, resolution_m=T.tx_m / 10)
    t = p.sweep_time(1.1, 0.0)
    assert 0 < t < 60


def test_optuna_is_seeded_and_reaches_the_grid_best():
    a = optimise_k_theta(PROB, n_trials=40, seed=3)
    b = optimise_k_theta(PROB, n_trials=40, seed=3)
    assert (a.k, a.theta_rad, a.time_s) == (b.k, b.theta_rad, b.time_s)
    grid = grid_sweep_times(PROB, np.linspace(0.5, 1.5, 51), np.radians(np.arange(0, 181, 10)))
    # the best found is a real evaluation of the problem
    assert PROB.sweep_time(a.k, a.theta_rad) == a.time_s
    assert a.time_s < np.median(grid[np.isfinite(grid)])


def test_local_patch_trials_score_a_real_point_inside_their_patch():
    patch = (0.03, math.radians(6.0), 5)
    res = optimise_k_theta(PROB, n_trials=12, seed=5, n_startup_trials=4, local_patch=patch)
    assert res.n_trials == 12
    for _, k, th, value, state in res.trials:
        assert state == "COMPLETE"
        assert 0.5 <= k <= 1.5 and 0.0 <= th <= math.pi
        t = PROB.sweep_time(k, th)  # the value is the sweep time at the reported point
        assert value == (t if math.isfinite(t) else PROB.t_max_s)
    assert res.time_s == PROB.sweep_time(res.k, res.theta_rad)
    assert res.time_s == min(v for *_, v, _ in res.trials)
    # a patch is part of the study's identity (another patch: another study)
    plain = optimise_k_theta(PROB, n_trials=12, seed=5, n_startup_trials=4)
    assert plain.study_name != res.study_name


def test_local_patch_scores_the_best_of_its_points():
    from pegvib_opt.search.optuna_search import SweepTimeObjective

    obj = SweepTimeObjective(PROB, local_patch=(0.05, 0.2, 7))
    study = optuna.create_study()
    study.enqueue_trial({"k": 1.1, "theta_deg": math.degrees(0.3)})  # θ in degrees at the edge
    study.optimize(obj, n_trials=1)
    t = study.trials[0]
    th0 = math.radians(t.params["theta_deg"])
    assert th0 == pytest.approx(0.3, rel=1e-15)
    u = np.linspace(-1, 1, 7)
    K, TH = np.meshgrid(1.1 + 0.05 * u, np.clip(th0 + 0.2 * u, 0, math.pi), indexing="ij")
    brute = PROB.sweep_times(K, TH)
    assert t.value == brute.min()
    assert PROB.sweep_time(t.user_attrs["k"], t.user_attrs["theta_rad"]) == t.value
    for bad in ((0.05, 0.2), (-0.1, 0.2, 5), (0.1, 0.2, 0)):
        with pytest.raises(ParameterError):
            SweepTimeObjective(PROB, local_patch=bad)


def test_interrupted_study_resumes_without_losing_or_repeating_trials(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    name = "resume-test"

    def stop_after_4(study, trial):
        if len([t for t in study.trials if t.state == TrialState.COMPLETE]) >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        optimise_k_theta(PROB, n_trials=10, seed=1, storage=storage, study_name=name,
                         callbacks=[stop_after_4])
    full = optuna.get_all_study_names(storage)[0]  # "<name>-<definition hash>"
    study = optuna.load_study(study_name=full, storage=storage)
    first = [(t.number, t.params, t.value) for t in study.trials if t.state == TrialState.COMPLETE]
    assert len(first) == 4
    # a process killed mid-evaluation leaves a RUNNING trial behind
    stale = study.ask({"k": FloatDistribution(0.5, 1.5), "theta_deg": FloatDistribution(0, 180)})
    stale_params = dict(stale.params)
    res = optimise_k_theta(PROB, n_trials=10, seed=1, storage=storage, study_name=name)
    assert res.n_trials == 10 and res.study_name == full
    study = optuna.load_study(study_name=full, storage=storage)
    complete = [t for t in study.trials if t.state == TrialState.COMPLETE]
    assert len(complete) == 10  # none repeated beyond the target, none lost
    assert [(t.number, t.params, t.value) for t in complete[:4]] == first
    states = {t.number: t.state for t in study.trials}
    assert states[stale.number] == TrialState.FAIL
    assert any(t.params == stale_params for t in complete)  # re-evaluated once
    assert not any(t.state == TrialState.RUNNING for t in study.trials)
    # rerunning a finished study adds nothing
    again = optimise_k_theta(PROB, n_trials=10, seed=1, storage=storage, study_name=name)
    assert again.n_trials == 10
    assert len(optuna.load_study(study_name=full, storage=storage).trials) == len(study.trials)


def test_robust_k_criterion_on_a_constructed_table():
    ks = np.array([1.0, 1.1, 1.2])
    times = np.array([[np.inf, 10.0], [5.0, 12.0], [4.0, 30.0]])
    r = robust_k(times, ks)
    # regrets: k=1.0 -> inf; 1.1 -> max(5/4, 12/10)=1.25; 1.2 -> max(1, 3)=3
    assert r.k_minimax == 1.1 and r.worst_regret_minimax == pytest.approx(1.25)
    assert r.k_mean == 1.1


def test_robust_k_needs_every_ratio_covered():
    with pytest.raises(ParameterError, match="not covered"):
        robust_k(np.array([[np.inf], [np.inf]]), np.array([1.0, 1.1]))


def test_ratio_uncertainty_shape():
    u = uncertainty_for_ratio(3.0, T)
    assert u.width_m == pytest.approx(3 * T.tx_m)


@pytest.mark.parametrize(
    "kwargs, name",
    [({"omega_rad_s": 0.0}, "omega_rad_s"), ({"t_max_s": -1.0}, "t_max_s"),
     ({"criterion": "fast"}, "criterion"), ({"target_fraction": 2.0}, "target_fraction")],
)
def test_problem_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        SweepProblem(T, Uncertainty.symmetric_mm(5.59), **kwargs)


def test_optimise_bad_input():
    with pytest.raises(ParameterError, match="n_trials"):
        optimise_k_theta(PROB, n_trials=0)
    with pytest.raises(ParameterError, match="k_range"):
        optimise_k_theta(PROB, n_trials=2, k_range=(1.5, 0.5))
    with pytest.raises(ParameterError, match="k_values"):
        grid_sweep_times(PROB, [0.0, 1.0], [0.0])
