"""Running one k-θ Optuna study (:mod:`.optuna_search`): the trial-seeded TPE sampler
(each trial's randomness from (seed, slot, completed), so a resumed worker draws what an
uninterrupted one would) and the loop that runs trials until exactly ``n`` are COMPLETE,
however many workers share the study (a surplus trial from a race is failed unevaluated).
"""

from __future__ import annotations

import hashlib
import time
import warnings

from ..runs import optuna_storage as _storage

__all__: list[str] = []

def _derived_seed(seed: int, *parts: int) -> int:
    text = ":".join(str(int(p)) for p in (seed, *parts))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")


def _make_sampler(seed: int, n_startup_trials: int):
    import optuna
    from optuna.trial import TrialState

    class _SlotSeededTPE(optuna.samplers.BaseSampler):
        """TPE whose randomness for each trial comes from (seed, slot, completed), slot
        being the trial's place among the study's non-failed trials: a resumed worker
        draws exactly what an uninterrupted one would."""

        def __init__(self) -> None:
            self._per_trial: dict[int, optuna.samplers.BaseSampler] = {}
            # the search space does not depend on the seed: one sampler keeps its
            # incremental cache (a fresh one per trial would rescan every trial)
            self._space = self._tpe(0)

        @staticmethod
        def _tpe(trial_seed: int):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return optuna.samplers.TPESampler(seed=trial_seed,
                                                  n_startup_trials=n_startup_trials,
                                                  multivariate=True)

        def _for(self, study, trial):
            s = self._per_trial.get(trial._trial_id)
            if s is None:
                live = study.get_trials(deepcopy=False, states=(
                    TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING))
                slot = sum(1 for t in live if t.number < trial.number)
                done = sum(1 for t in live if t.state == TrialState.COMPLETE)
                s = self._per_trial[trial._trial_id] = self._tpe(_derived_seed(seed, slot, done))
            return s

        def infer_relative_search_space(self, study, trial):
            self._for(study, trial)
            return self._space.infer_relative_search_space(study, trial)

        def sample_relative(self, study, trial, search_space):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return self._for(study, trial).sample_relative(study, trial, search_space)

        def sample_independent(self, study, trial, param_name, param_distribution):
            return self._for(study, trial).sample_independent(study, trial, param_name,
                                                              param_distribution)

        def before_trial(self, study, trial) -> None:
            self._for(study, trial).before_trial(study, trial)

        def after_trial(self, study, trial, state, values) -> None:
            s = self._per_trial.pop(trial._trial_id, None)
            if s is not None:
                s.after_trial(study, trial, state, values)

        def reseed_rng(self) -> None:  # randomness is per trial, nothing to reseed
            pass

    return _SlotSeededTPE()


class _Surplus(Exception):
    """A trial started after the study already had its n_trials (a race between workers)."""


class _SlotGuard:
    def __init__(self, objective, n: int) -> None:
        self.objective, self.n = objective, n

    def __call__(self, trial) -> float:
        from optuna.trial import TrialState

        live = trial.study.get_trials(deepcopy=False, states=(
            TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING))
        if sum(1 for t in live if t.number < trial.number) >= self.n:
            trial.set_user_attr("surplus", True)
            raise _Surplus(f"trial {trial.number}: the study already has its trials")
        return self.objective(trial)


def _run_until_complete(study, objective, n: int, callbacks, progress: bool,
                        label: str | None = None) -> None:
    """Run trials until exactly ``n`` are COMPLETE (other workers may help). Trials that
    were running when this worker started are waited for (finished by their worker or
    failed as stale by heartbeat and retried), never failed here."""
    import optuna
    from optuna.exceptions import UpdateFinishedTrialError
    from optuna.trial import TrialState

    from ..runs.log import task

    guard = _SlotGuard(objective, n)
    initial = {t.number for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))}
    poll = min(1.0, _storage.HEARTBEAT_INTERVAL_S / 2)
    # the readable name given by the caller, not the 47-character stored one (with hash)
    bar = task(n, f"optuna {label or study.study_name}", show=progress)
    try:
        while True:
            trials = study.get_trials(deepcopy=False)
            states = [t.state for t in trials]
            done = states.count(TrialState.COMPLETE)
            bar.set_done(min(done, n))
            if done >= n:
                return
            running = [t for t in trials if t.state == TrialState.RUNNING]
            waiting = states.count(TrialState.WAITING)
            if any(t.number in initial for t in running) or \
                    (done + len(running) >= n and waiting == 0):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    optuna.storages.fail_stale_trials(study)
                time.sleep(poll)
                continue
            try:
                study.optimize(guard, n_trials=1, catch=(_Surplus,), callbacks=list(callbacks),
                               gc_after_trial=False)
            except UpdateFinishedTrialError:  # failed as stale by another worker meanwhile
                continue
    finally:
        bar.close()
