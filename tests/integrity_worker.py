"""Worker process used by the integrity tests (not a test module).

``python tests/integrity_worker.py STORAGE LOG N_TRIALS SEED [SLEEP_S]`` runs
``optimise_k_theta`` on a small problem whose every evaluation appends
``start pid k theta`` and ``end pid k theta`` lines to LOG around a short sleep, so
the tests can see what was evaluated, by whom, and kill a worker mid-trial.
Heartbeats are shortened (1 s, stale after 2 s) so a lapse is seen quickly.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.runs import optuna_storage
from pegvib_opt.search import optuna_search
from pegvib_opt.search.frequency_search import SweepProblem

optuna_storage.HEARTBEAT_INTERVAL_S = 1
optuna_storage.GRACE_PERIOD_S = 2


@dataclass(frozen=True)
class LoggedProblem(SweepProblem):
    log_path: str = ""
    sleep_s: float = 0.05

    def sweep_time(self, k: float, theta_rad: float) -> float:
        line = f"{os.getpid()} {k!r} {theta_rad!r}\n"
        fd = os.open(self.log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        os.write(fd, ("start " + line).encode())
        time.sleep(self.sleep_s)
        t = super().sweep_time(k, theta_rad)
        os.write(fd, ("end " + line).encode())
        os.close(fd)
        return t


def problem(log_path: str, sleep_s: float) -> LoggedProblem:
    tol = PegHole().tolerance_box()
    return LoggedProblem(tol, Uncertainty.symmetric_mm(5.59), log_path=log_path, sleep_s=sleep_s)


if __name__ == "__main__":
    storage, log, n, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    sleep_s = float(sys.argv[5]) if len(sys.argv) > 5 else 0.05
    res = optuna_search.optimise_k_theta(problem(log, sleep_s), n_trials=n, seed=seed,
                                         storage=storage, study_name="worker-test",
                                         n_startup_trials=5)
    print(res.study_name, res.n_trials, flush=True)
