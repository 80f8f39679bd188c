"""Optuna search of the frequency ratio k and phase θ (paper 3.6): the objective as a
callable class, seeded samplers and resumable studies on any storage.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .frequency_search import SweepProblem

__all__ = ["SweepTimeObjective", "KThetaOptimum", "optimise_k_theta"]


@dataclass(frozen=True)
class KThetaOptimum:
    """Best (k, θ) found: ``time_s`` (s), ``n_trials`` completed trials of the Optuna
    study ``study_name``; ``penalty_s`` is what an uncovered trial scored."""

    k: float
    theta_rad: float
    time_s: float
    n_trials: int
    study_name: str
    penalty_s: float


class SweepTimeObjective:
    """Optuna objective: the sweep time of ``problem`` at the trial's (k, θ).

    An uncovered trial scores ``t_max_s`` (the paper's "60 s" plateau) and gets the
    user attribute ``covered = False``, so the sampler keeps a finite landscape.
    """

    def __init__(
        self,
        problem: SweepProblem,
        *,
        k_range: tuple[float, float] = (0.5, 1.5),
        theta_range_rad: tuple[float, float] = (0.0, math.pi),
    ) -> None:
        k_lo = _v.positive("k_range[0]", k_range[0])
        k_hi = _v.positive("k_range[1]", k_range[1])
        t_lo = _v.finite("theta_range_rad[0]", theta_range_rad[0])
        t_hi = _v.finite("theta_range_rad[1]", theta_range_rad[1])
        if not (k_lo < k_hi and t_lo < t_hi):
            raise ParameterError("k_range and theta_range_rad must be (low, high) with low < high")
        self.problem = problem
        self.k_range = (k_lo, k_hi)
        self.theta_range_rad = (t_lo, t_hi)

    def __call__(self, trial) -> float:
        k = trial.suggest_float("k", *self.k_range)
        theta = trial.suggest_float("theta_rad", *self.theta_range_rad)
        t = self.problem.sweep_time(k, theta)
        covered = math.isfinite(t)
        trial.set_user_attr("covered", covered)
        return t if covered else self.problem.t_max_s


def _recover_interrupted(study) -> int:
    """Mark trials left RUNNING by an interrupted process as FAIL and re-enqueue their
    parameters, so they are evaluated once (never lost, never counted twice)."""
    from optuna.trial import TrialState

    stale = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    for tr in stale:
        study.tell(tr.number, state=TrialState.FAIL)
        if tr.params:
            study.enqueue_trial(tr.params, skip_if_exists=False)
    return len(stale)


def optimise_k_theta(
    problem: SweepProblem,
    *,
    n_trials: int = 300,
    seed: int = 0,
    storage: str | None = None,
    study_name: str = "k-theta",
    k_range: tuple[float, float] = (0.5, 1.5),
    theta_range_rad: tuple[float, float] = (0.0, math.pi),
    n_startup_trials: int = 30,
    progress: bool = False,
    callbacks: Sequence = (),
) -> KThetaOptimum:
    """Minimise the sweep time over (k, θ) with a seeded TPE sampler.

    ``storage`` is any Optuna storage URL (``sqlite:///file.db``,
    ``postgresql://…``): the study is created or loaded by ``study_name`` and run
    until it holds ``n_trials`` completed trials, so rerunning after an interruption
    resumes it (trials left running are re-evaluated, finished ones are kept).
    The sampler seed is ``seed`` plus the number of finished trials, so a resumed
    run is reproducible too. ``storage=None`` keeps the study in memory.
    """
    import optuna
    from optuna.trial import TrialState

    n = _v.positive_int("n_trials", n_trials)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise ParameterError(f"seed must be an integer (got {seed!r})")
    objective = SweepTimeObjective(problem, k_range=k_range, theta_range_rad=theta_range_rad)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # one storage object for both handles, so an in-memory study is shared too
    storage_obj = optuna.storages.get_storage(storage)
    probe = optuna.create_study(study_name=study_name, storage=storage_obj,
                                direction="minimize", load_if_exists=True)
    _recover_interrupted(probe)
    done = len(probe.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    sampler = optuna.samplers.TPESampler(seed=int(seed) + done, n_startup_trials=n_startup_trials,
                                         multivariate=True)
    study = optuna.load_study(study_name=study_name, storage=storage_obj, sampler=sampler)
    remaining = n - done
    if remaining > 0:
        study.optimize(objective, n_trials=remaining, show_progress_bar=progress,
                       callbacks=list(callbacks), gc_after_trial=False)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    best = min(complete, key=lambda t: (t.value, t.number))
    t_best = best.value if best.user_attrs.get("covered", True) else math.inf
    return KThetaOptimum(best.params["k"], best.params["theta_rad"], float(t_best),
                         len(complete), study_name, problem.t_max_s)
