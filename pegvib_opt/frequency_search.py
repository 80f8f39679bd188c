"""Searching the frequency ratio k and phase θ (paper 3.6): problem object, dense grids
(joblib), Optuna objective and resumable studies, and the robust-k criterion.

Style follows Optuna (objective as a callable class, seeded samplers, keyword-only
options) and pymoo/python-control (a problem object and a result object).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from . import _validate as _v
from .coverage import coverage_time
from .errors import ParameterError
from .geometry import ToleranceBox, Uncertainty
from .path import LissajousPath
from .sweep import PaperReading, paper_sweep_time_map
from .vibration import amplitudes

__all__ = [
    "SweepProblem",
    "SweepTimeObjective",
    "KThetaOptimum",
    "RobustK",
    "grid_sweep_times",
    "optimise_k_theta",
    "robust_k",
    "uncertainty_for_ratio",
]

Criterion = Literal["paper", "coverage"]


def uncertainty_for_ratio(ratio: float, tolerance: ToleranceBox) -> Uncertainty:
    """U as a box of the same shape as T, ``ratio`` times larger (paper 3.6, Fig 3.12)."""
    r = _v.positive("ratio", ratio)
    return Uncertainty.symmetric(r * tolerance.tx_m / 2.0, r * tolerance.ty_m / 2.0)


@dataclass(frozen=True)
class SweepProblem:
    """Sweep time as a function of (k, θ) for fixed T, U, ω.

    ``criterion="paper"``: the Section 3.5 algorithm (reading ``reading``);
    ``criterion="coverage"``: time for the swept box to cover ``target_fraction`` of U
    (midpoint estimate at ``resolution_m``, see :mod:`pegvib_opt.coverage`).
    Amplitudes come from Eq 3.3 with ``safety_factor``. Uncovered within ``t_max_s``
    is ``inf``.
    """

    tolerance: ToleranceBox
    uncertainty: Uncertainty
    omega_rad_s: float = 4.0
    t_max_s: float = 60.0
    criterion: Criterion = "paper"
    target_fraction: float = 0.999
    resolution_m: float | None = None
    safety_factor: float = 1.0
    reading: PaperReading = field(default_factory=PaperReading)

    def __post_init__(self) -> None:
        _v.positive("omega_rad_s", self.omega_rad_s)
        _v.positive("t_max_s", self.t_max_s)
        _v.in_range("target_fraction", self.target_fraction, 0.0, 1.0, lo_open=True)
        if self.criterion not in ("paper", "coverage"):
            raise ParameterError(
                f"criterion must be 'paper' or 'coverage' (got {self.criterion!r})"
            )
        if self.resolution_m is not None:
            _v.positive("resolution_m", self.resolution_m)

    @property
    def amplitudes_m(self) -> tuple[float, float]:
        amp = amplitudes(self.uncertainty, self.tolerance, safety_factor=self.safety_factor)
        return amp.a_m, amp.b_m

    def path(self, k: float, theta_rad: float) -> LissajousPath:
        a, b = self.amplitudes_m
        return LissajousPath(a, b, self.omega_rad_s, k, theta_rad)

    def sweep_time(self, k: float, theta_rad: float) -> float:
        """Sweep time (s) at one (k, θ); ``inf`` when not covered by ``t_max_s``."""
        return float(self.sweep_times(np.array([k]), np.array([theta_rad]))[0])

    def sweep_times(self, k: np.ndarray, theta_rad: np.ndarray) -> np.ndarray:
        """Sweep times (s) for broadcast arrays of k and θ."""
        kk = _v.positive_array("k", k)
        th = _v.finite_array("theta_rad", theta_rad)
        kk, th = np.broadcast_arrays(kk, th)
        if self.criterion == "paper":
            return paper_sweep_time_map(self.path(1.0, 0.0), self.tolerance, kk, th,
                                        t_max_s=self.t_max_s, reading=self.reading)
        out = np.empty(kk.shape)
        for idx in np.ndindex(kk.shape):
            r = coverage_time(self.path(float(kk[idx]), float(th[idx])), self.tolerance,
                              self.uncertainty, t_max_s=self.t_max_s,
                              target_fraction=self.target_fraction,
                              resolution_m=self.resolution_m, bracket=False)
            out[idx] = r.estimate_s
        return out

    def with_ratio(self, ratio: float) -> SweepProblem:
        """The same problem with U = ``ratio`` × T (same shape)."""
        return replace(self, uncertainty=uncertainty_for_ratio(ratio, self.tolerance))


def _chunk_times(problem: SweepProblem, k: np.ndarray, theta: np.ndarray) -> np.ndarray:
    return problem.sweep_times(k, theta)


def grid_sweep_times(
    problem: SweepProblem,
    k_values: Sequence[float] | np.ndarray,
    theta_values_rad: Sequence[float] | np.ndarray,
    *,
    n_jobs: int = 1,
    progress: bool = False,
    memory=None,
    chunk_rows: int | None = None,
    desc: str = "grid",
) -> np.ndarray:
    """Sweep times on the grid k × θ, shape ``(len(k_values), len(theta_values_rad))``.

    Rows of k are evaluated in chunks on ``n_jobs`` processes (joblib). With a
    ``joblib.Memory`` as ``memory`` each finished chunk is cached on disk, so an
    interrupted study loses nothing when rerun.
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    ks = _v.positive_array("k_values", k_values).ravel()
    ths = _v.finite_array("theta_values_rad", theta_values_rad).ravel()
    if ks.size == 0 or ths.size == 0:
        raise ParameterError("k_values and theta_values_rad must not be empty")
    jobs = _v.positive_int("n_jobs", n_jobs) if n_jobs != -1 else -1
    per_eval_cost = 1 if problem.criterion == "paper" else 40
    if chunk_rows is None:
        target = 4000 // per_eval_cost  # evaluations per chunk
        chunk_rows = max(1, min(ks.size, target // max(1, ths.size)))
    fn = memory.cache(_chunk_times) if memory is not None else _chunk_times
    chunks = [ks[i : i + chunk_rows] for i in range(0, ks.size, chunk_rows)]
    tasks = (delayed(fn)(problem, c[:, None] * np.ones((1, ths.size)),
                         np.broadcast_to(ths, (c.size, ths.size)).copy()) for c in chunks)
    par = Parallel(n_jobs=jobs, return_as="generator")
    rows = []
    for res in tqdm(par(tasks), total=len(chunks), desc=desc, disable=not progress,
                    leave=False):
        rows.append(res)
    return np.vstack(rows)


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


@dataclass(frozen=True)
class RobustK:
    """Robust frequency ratio when the uncertainty/tolerance ratio is unknown.

    Criterion (stated): over the ratios considered, at θ = ``theta_rad``, choose the k
    minimising the worst *relative regret* max_ρ t(k, ρ) / min_k' t(k', ρ)
    (``k_minimax``); ``k_mean`` minimises the mean of the same ratio instead. An
    uncovered case counts as regret ``inf``. ``regret`` holds the worst regret of
    every k (same order as ``k_values``).
    """

    k_minimax: float
    worst_regret_minimax: float
    k_mean: float
    mean_regret_at_k_mean: float
    theta_rad: float
    k_values: np.ndarray = field(repr=False)
    regret: np.ndarray = field(repr=False)


def robust_k(
    times: np.ndarray, k_values: np.ndarray, *, theta_rad: float = 0.0
) -> RobustK:
    """Apply the robust-k criterion to ``times[i_k, i_ratio]`` (s, ``inf`` = uncovered)."""
    t = np.asarray(times, dtype=float)
    ks = _v.positive_array("k_values", k_values).ravel()
    if t.ndim != 2 or t.shape[0] != ks.size:
        raise ParameterError("times must have shape (len(k_values), n_ratios)")
    best = np.min(t, axis=0)
    if not np.all(np.isfinite(best)):
        raise ParameterError("some ratio is not covered for any k: widen k_values or t_max_s")
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(best[None, :] > 0, t / np.where(best > 0, best, 1.0)[None, :],
                       np.where(t == 0, 1.0, np.inf))
    worst = rel.max(axis=1)
    mean = rel.mean(axis=1)
    i = int(np.argmin(worst))
    j = int(np.argmin(mean))
    return RobustK(float(ks[i]), float(worst[i]), float(ks[j]), float(mean[j]),
                   float(theta_rad), ks, worst)
