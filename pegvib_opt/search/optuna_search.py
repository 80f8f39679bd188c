"""Optuna search of the frequency ratio k and phase θ (paper 3.6): the objective as a
callable class, trial-seeded samplers and resumable studies shared by many workers.

Storage (:func:`make_storage`, in :mod:`.optuna_storage`): ``None`` in memory; a path ending in ``.journal`` is
Optuna's journal file (one machine, several processes); anything with ``://`` is an
RDB URL (``sqlite:///f.db``, ``postgresql://user@host/db``) for several machines.
Stale trials — their worker died — are found by heartbeat (every
``HEARTBEAT_INTERVAL_S``; stale after ``GRACE_PERIOD_S`` without one), failed and
retried once with the same parameters; running trials of live workers are never
touched. Each study runs until exactly ``n_trials`` trials are COMPLETE, whatever the
number of workers (a trial started beyond that by a race is marked FAIL with user
attribute ``surplus`` before it is evaluated).

Identity: the study name carries a hash of its definition (every SweepProblem field,
the k and θ ranges, seed, sampler settings and the package's code hash), which is
also stored in the study's user attributes; loading a study whose stored definition
differs is a ParameterError naming the differing fields.

Determinism: the sampler of each trial is seeded from (seed, slot, completed trials),
where slot is the trial's place among the study's non-failed trials. One worker
killed and resumed therefore ends with exactly the trials of an uninterrupted run
(the killed trial is retried first, with its parameters). With several workers the
set of trials depends on their timing; see the README.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..runs.optuna_background import Background, start_background
from ..runs.optuna_storage import check_storage, make_storage, redact
from .frequency_search import SweepProblem
from .optuna_trials import (  # noqa: F401  (the sampler and the run loop, re-exported)
    _derived_seed,
    _make_sampler,
    _run_until_complete,
    _SlotGuard,
    _Surplus,
)

__all__ = ["SweepTimeObjective", "KThetaOptimum", "optimise_k_theta", "optimise_k_theta_many",
           "finished_k_theta", "definition_conflict", "trial_values", "make_storage",
           "study_definition", "check_storage", "start_k_theta_studies", "Background"]

_DEF_ATTR = "definition"


@dataclass(frozen=True)
class KThetaOptimum:
    """Best (k, θ) found: ``time_s`` (s), ``n_trials`` completed trials of the Optuna
    study ``study_name``; ``penalty_s`` is what an uncovered trial scored. ``trials``
    is the study's history, one ``(number, k, theta_rad, value_s, state)`` per trial in
    trial order (value ``nan`` for a failed one)."""

    k: float
    theta_rad: float
    time_s: float
    n_trials: int
    study_name: str
    penalty_s: float
    trials: tuple[tuple[int, float, float, float, str], ...] = ()

    @property
    def trial_values(self) -> tuple[float, ...]:
        """Objective values (s) of the COMPLETE trials, in trial order."""
        return tuple(v for (_, _, _, v, state) in self.trials if state == "COMPLETE")

    def tied_trials(self, rel_tol: float = 1e-9) -> tuple[tuple, ...]:
        """The COMPLETE trials whose value ties the best within ``rel_tol`` (the paper
        criterion's times are quantised, so an Optuna best, like a grid's, is a set; the
        reported (k, θ) is the first of them in trial order)."""
        if not math.isfinite(self.time_s):
            return ()
        return tuple(t for t in self.trials if t[4] == "COMPLETE"
                     and t[3] <= self.time_s * (1 + rel_tol))


class SweepTimeObjective:
    """Optuna objective: the sweep time of ``problem`` at the trial's (k, θ).

    An uncovered trial scores ``t_max_s`` (the paper's "60 s" plateau) and gets the
    user attribute ``covered = False``, so the sampler keeps a finite landscape.

    ``local_patch = (dk, dθ_rad, n)``: the trial evaluates, in one vectorised call, the
    n × n points of the box (k ± dk, θ ± dθ) (clipped to the ranges) and scores the
    best of them; that point is the trial's result (user attributes ``k`` and
    ``theta_rad``; the value is the sweep time *at* that point). The paper criterion
    costs about a microsecond per point, a TPE trial milliseconds: a patch lets a few
    dozen trials do the work of hundreds (each sees a min-filtered landscape, whose
    narrow basins are n·dk wide). ``None`` (or n = 1): the trial's own point only.
    """

    def __init__(
        self,
        problem: SweepProblem,
        *,
        k_range: tuple[float, float] = (0.5, 1.5),
        theta_range_rad: tuple[float, float] = (0.0, math.pi),
        local_patch: tuple[float, float, int] | None = None,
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
        self.local_patch = _check_patch(local_patch)
        self._offsets = None
        if self.local_patch is not None:
            dk, dth, n = self.local_patch
            u = np.linspace(-1.0, 1.0, n)
            du, dv = np.meshgrid(u * dk, u * dth, indexing="ij")
            self._offsets = (du.ravel(), dv.ravel())

    def __call__(self, trial) -> float:
        # the study's parameters at the user's edge: θ in degrees (the objective is SI)
        k = trial.suggest_float("k", *self.k_range)
        theta_deg = trial.suggest_float("theta_deg", *(math.degrees(t) for t in self.theta_range_rad))
        theta = min(max(math.radians(theta_deg), self.theta_range_rad[0]), self.theta_range_rad[1])
        if self._offsets is None:
            t = self.problem.sweep_time(k, theta)
        else:
            kk = np.clip(k + self._offsets[0], *self.k_range)
            tt = np.clip(theta + self._offsets[1], *self.theta_range_rad)
            times = self.problem.sweep_times(kk, tt)
            i = int(np.argmin(times))  # the first best in patch order
            k, theta, t = float(kk[i]), float(tt[i]), float(times[i])
            trial.set_user_attr("k", k)
            trial.set_user_attr("theta_rad", theta)
        covered = math.isfinite(t)
        trial.set_user_attr("covered", covered)
        return t if covered else self.problem.t_max_s


def _check_patch(patch) -> tuple[float, float, int] | None:
    if patch is None:
        return None
    try:
        dk, dth, n = patch
    except (TypeError, ValueError):
        raise ParameterError(f"local_patch must be (dk, dtheta_rad, n) or None (got {patch!r})") \
            from None
    n = _v.positive_int("local_patch n", n)
    if n == 1:
        return None
    return (_v.positive("local_patch dk", dk), _v.positive("local_patch dtheta_rad", dth), n)


def _point(t) -> tuple[float, float]:
    """(k, θ) of a trial's result: the patch's best point, else the trial's own."""
    ua = t.user_attrs
    theta = ua.get("theta_rad")
    if theta is None:
        theta = math.radians(t.params["theta_deg"]) if "theta_deg" in t.params else math.nan
    return (float(ua.get("k", t.params.get("k", math.nan))), float(theta))


# ---------------------------------------------------------------- identity
def study_definition(problem: SweepProblem, *, k_range, theta_range_rad, seed: int,
                     n_startup_trials: int, local_patch=None) -> dict[str, Any]:
    """Everything that determines a study's trials (recorded in its user attributes)."""
    from ..runs.identity import canonical, code_hash

    patch = _check_patch(local_patch)
    extra = {} if patch is None else {"local_patch": list(patch)}
    return canonical({**extra,
        "problem_type": f"{type(problem).__module__}.{type(problem).__qualname__}",
        "problem": problem, "k_range": list(k_range), "theta_range_rad": list(theta_range_rad),
        "seed": int(seed),
        "sampler": {"name": "TPESampler", "multivariate": True,
                    "n_startup_trials": int(n_startup_trials), "seeding": "seed,slot,completed"},
        "objective": "SweepTimeObjective", "code_hash": code_hash(),
    })


def _open_study(storage_obj, name: str, definition: dict, where: str):
    import optuna

    from ..runs.identity import flat_diff

    study = optuna.create_study(study_name=name, storage=storage_obj, direction="minimize",
                                load_if_exists=True)
    stored = study.user_attrs.get(_DEF_ATTR)
    if stored is None:
        study.set_user_attr(_DEF_ATTR, definition)
    elif stored != definition:
        diffs = flat_diff(stored, definition)
        raise ParameterError(
            f"Optuna study {name!r} in {where} was made for a different problem: "
            f"{'; '.join(diffs)}. Use another storage or study name")
    return study


def _prepare(problem: SweepProblem, *, n_trials, seed, study_name, k_range, theta_range_rad,
             n_startup_trials, local_patch=None):
    """Checked inputs of one study: (objective, definition, full name, n_trials,
    n_startup_trials)."""
    from ..runs.identity import digest

    n = _v.positive_int("n_trials", n_trials)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise ParameterError(f"seed must be an integer (got {seed!r})")
    n_start = _v.positive_int("n_startup_trials", n_startup_trials)
    objective = SweepTimeObjective(problem, k_range=k_range, theta_range_rad=theta_range_rad,
                                   local_patch=local_patch)
    definition = study_definition(problem, k_range=objective.k_range,
                                  theta_range_rad=objective.theta_range_rad, seed=int(seed),
                                  n_startup_trials=n_start, local_patch=objective.local_patch)
    return objective, definition, f"{study_name}-{digest(definition)[:12]}", n, n_start


def finished_k_theta(problem: SweepProblem, *, n_trials: int = 300, seed: int = 0,
                     storage: Any = None, study_name: str = "k-theta",
                     k_range: tuple[float, float] = (0.5, 1.5),
                     theta_range_rad: tuple[float, float] = (0.0, math.pi),
                     n_startup_trials: int = 30,
                     local_patch: tuple[float, float, int] | None = None) -> KThetaOptimum | None:
    """The result of :func:`optimise_k_theta` with these arguments when the study is
    already finished in a journal file (read from its record, no storage opened), else
    ``None``."""
    *_, name, n, _ = _prepare(problem, n_trials=n_trials, seed=seed, study_name=study_name,
                              k_range=k_range, theta_range_rad=theta_range_rad,
                              n_startup_trials=n_startup_trials, local_patch=local_patch)
    return _read_done(_done_path(storage, name, n))


def definition_conflict(problem: SweepProblem, *, n_trials: int = 300, seed: int = 0,
                        storage: Any = None, study_name: str = "k-theta",
                        k_range: tuple[float, float] = (0.5, 1.5),
                        theta_range_rad: tuple[float, float] = (0.0, math.pi),
                        n_startup_trials: int = 30,
                        local_patch: tuple[float, float, int] | None = None) -> str | None:
    """What differs when ``storage`` holds studies of ``study_name`` but none with this
    definition (another problem, budget-independent settings or code): the dotted fields
    with stored and requested values; ``None`` when the storage holds this very study or
    no study of that name at all. A worker uses it to refuse joining the wrong search."""
    import optuna

    from ..runs.identity import flat_diff

    _, definition, name, _, _ = _prepare(
        problem, n_trials=n_trials, seed=seed, study_name=study_name, k_range=k_range,
        theta_range_rad=theta_range_rad, n_startup_trials=n_startup_trials,
        local_patch=local_patch)
    st = make_storage(storage)
    names = optuna.get_all_study_names(storage=st)
    if name in names:
        return None
    others = [n for n in names if n.startswith(f"{study_name}-")
              and re.fullmatch(r"[0-9a-f]{12}", n[len(study_name) + 1:])]
    if not others:
        return None
    diffs: list[str] = []
    for other in others:
        stored = optuna.load_study(study_name=other, storage=st).user_attrs.get(_DEF_ATTR)
        d = flat_diff(stored, definition) if isinstance(stored, dict) else ["definition missing"]
        if not diffs or len(d) < len(diffs):
            diffs = d
    return "; ".join(diffs[:8]) + (f" (and {len(diffs) - 8} more)" if len(diffs) > 8 else "")


def optimise_k_theta(
    problem: SweepProblem,
    *,
    n_trials: int = 300,
    seed: int = 0,
    storage: Any = None,
    study_name: str = "k-theta",
    k_range: tuple[float, float] = (0.5, 1.5),
    theta_range_rad: tuple[float, float] = (0.0, math.pi),
    n_startup_trials: int = 30,
    local_patch: tuple[float, float, int] | None = None,
    progress: bool = False,
    callbacks: Sequence = (),
) -> KThetaOptimum:
    """Minimise the sweep time over (k, θ) with a trial-seeded TPE sampler.

    ``storage``: ``None`` (in memory), a journal file path ending in ``.journal``, an
    RDB URL, or an Optuna storage object (see :func:`make_storage`). The study
    ``<study_name>-<definition hash>`` is created or loaded and run until it holds
    exactly ``n_trials`` COMPLETE trials, with any number of workers calling this
    function (or ``pegvib-opt search-worker``) on the same storage; rerunning after a
    kill resumes it, and a finished study is only read. ``local_patch``: see
    :class:`SweepTimeObjective` (the result's k, θ are then the best patch point's).
    """
    import optuna
    from optuna.trial import TrialState

    objective, definition, name, n, n_start = _prepare(
        problem, n_trials=n_trials, seed=seed, study_name=study_name, k_range=k_range,
        theta_range_rad=theta_range_rad, n_startup_trials=n_startup_trials,
        local_patch=local_patch)
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    done_path = _done_path(storage, name, n)
    cached = _read_done(done_path)
    if cached is not None:
        return cached
    storage_obj = make_storage(storage)
    where = "memory" if storage is None else repr(redact(os.fspath(storage))) \
        if isinstance(storage, (str, os.PathLike)) else type(storage).__name__
    study = _open_study(storage_obj, name, definition, where)
    study.sampler = _make_sampler(int(seed), n_start)
    _run_until_complete(study, objective, n, callbacks, progress, label=study_name)
    trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    best = min(complete, key=lambda t: (t.value, t.number))
    t_best = best.value if best.user_attrs.get("covered", True) else math.inf
    history = tuple((t.number, *_point(t),
                     float(t.value) if t.value is not None else math.nan, t.state.name)
                    for t in trials)
    res = KThetaOptimum(*_point(best), float(t_best),
                        len(complete), name, problem.t_max_s, history)
    _write_done(done_path, res)
    return res


def optimise_k_theta_many(problems: Sequence[SweepProblem], study_names: Sequence[str], *,
                          n_trials: int, seed: int, storage: Any, k_range,
                          theta_range_rad, n_jobs: int = 1, n_startup_trials: int = 30,
                          local_patch: tuple[float, float, int] | None = None,
                          progress: bool = False) -> list[KThetaOptimum]:
    """One :func:`optimise_k_theta` study per problem (``study_names[i]`` for
    ``problems[i]``), ``n_jobs`` at a time in local processes. The studies are
    independent (own names, trial-seeded samplers), so each gives the same trials in a
    worker process as in this one; progress bars only when run in this process."""
    from joblib import Parallel, delayed

    kw = dict(n_trials=n_trials, seed=seed, storage=storage, k_range=k_range,
              theta_range_rad=theta_range_rad, n_startup_trials=n_startup_trials,
              local_patch=local_patch)
    pairs = list(zip(problems, study_names, strict=True))
    # finished studies are only read, here (no worker process started for them)
    out = [finished_k_theta(p, study_name=n, **kw) for p, n in pairs]
    todo = [i for i, r in enumerate(out) if r is None]
    if n_jobs == 1 or len(todo) <= 1:
        done = [optimise_k_theta(pairs[i][0], study_name=pairs[i][1], progress=progress, **kw)
                for i in todo]
    else:
        done = Parallel(n_jobs=min(n_jobs, len(todo)))(
            delayed(optimise_k_theta)(pairs[i][0], study_name=pairs[i][1], progress=False, **kw)
            for i in todo)
    for i, r in zip(todo, done, strict=True):
        out[i] = r
    return out


def trial_values(opt: KThetaOptimum, storage: str, study_name: str) -> list[float]:
    """Objective values of the completed trials in order: the optimum's own history when
    it carries one, else read back from the study ``study_name`` in ``storage``."""
    hist = getattr(opt, "trial_values", None)
    if hist is not None:
        return list(hist)
    import optuna
    from optuna.trial import TrialState

    study = optuna.load_study(study_name=study_name, storage=storage)
    return [t.value for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]


def _done_path(storage: Any, name: str, n: int) -> tuple[str, str] | None:
    """(journal, record) where a finished study's result is kept beside its journal file:
    a rerun reads it instead of replaying the journal while the journal is the same file
    (device and inode) at least as long as then — a journal is only ever appended to, and
    finished trials never change, so this only saves time."""
    if not isinstance(storage, (str, os.PathLike)) or not os.fspath(storage).endswith(".journal"):
        return None
    j = os.path.abspath(os.fspath(storage))
    return j, os.path.join(os.path.dirname(j), f".{os.path.basename(j)}.done", f"{name}-n{n}.json")


def _read_done(paths: tuple[str, str] | None) -> KThetaOptimum | None:
    import json

    if paths is None or not os.path.isfile(paths[1]):
        return None
    try:
        with open(paths[1]) as fh:
            rec = json.load(fh)
        st = os.stat(paths[0])
        dev, ino, size = rec["journal"]
        if (st.st_dev, st.st_ino) != (dev, ino) or st.st_size < size:
            return None
        r = rec["result"]
        return KThetaOptimum(r["k"], r["theta_rad"], float(r["time_s"]), r["n_trials"],
                             r["study_name"], r["penalty_s"], tuple(tuple(t) for t in r["trials"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write_done(paths: tuple[str, str] | None, res: KThetaOptimum) -> None:
    import dataclasses
    import json

    from ..runs._io import atomic_write, check_writable_target, unrecord

    if paths is None:
        return
    st = os.stat(paths[0])
    rec = {"journal": [st.st_dev, st.st_ino, st.st_size], "result": dataclasses.asdict(res)}
    try:  # only a shortcut: skipped where a run may not write (a journal outside --out)
        check_writable_target(paths[1])
    except ParameterError:
        return
    os.makedirs(os.path.dirname(paths[1]), exist_ok=True)
    atomic_write(paths[1], lambda tmp: tmp.write_text(json.dumps(rec)))
    unrecord(paths[1])


def start_k_theta_studies(problems: Sequence[SweepProblem], study_names: Sequence[str], *,
                          n_trials: int, seed: int, storage: Any, k_range,
                          theta_range_rad, n_startup_trials: int = 30,
                          local_patch: tuple[float, float, int] | None = None) -> Background:
    """Start the unfinished studies of :func:`optimise_k_theta_many` (same arguments) in
    one background process (:func:`pegvib_opt.runs.optuna_background.start_background`)
    and return at once. ``storage`` must be a journal file path or an RDB URL (a string
    or path)."""
    if not isinstance(storage, (str, os.PathLike)):
        raise ParameterError("storage must be a journal file path or an RDB URL shared by "
                             f"processes (got {storage!r})")
    kw = dict(n_trials=n_trials, seed=seed, storage=os.fspath(storage), k_range=tuple(k_range),
              theta_range_rad=tuple(theta_range_rad), n_startup_trials=n_startup_trials,
              local_patch=local_patch)
    todo = [(p, n) for p, n in zip(problems, study_names, strict=True)
            if finished_k_theta(p, study_name=n, **kw) is None]
    calls = [(optimise_k_theta, (p,), dict(study_name=n, **kw)) for p, n in todo]
    if todo:  # compile (or load) the criterion's kernel here first: the background process
        # then loads it from the cache instead of compiling it too, beside this one
        todo[0][0].sweep_time(sum(kw["k_range"]) / 2, sum(kw["theta_range_rad"]) / 2)
    return start_background(calls, total_trials=len(todo) * int(n_trials))
