"""Speed benchmark of the chapter-3 engine (``make bench``). Every figure is measured in
this run, on this machine; targets from the issue are printed beside them."""

from __future__ import annotations

import math
import os
import time

import numpy as np

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.path import LissajousPath
from pegvib_opt.search.coverage import coverage_time
from pegvib_opt.search.frequency_search import SweepProblem, grid_sweep_times
from pegvib_opt.search.optuna_search import optimise_k_theta
from pegvib_opt.search.sweep import paper_sweep_time, paper_sweep_time_stepping


def _rate(fn, n):
    t0 = time.perf_counter()
    for i in range(n):
        fn(i)
    return n / (time.perf_counter() - t0)


def main() -> None:
    T = PegHole().tolerance_box()
    U = Uncertainty.symmetric_mm(5.59)
    rng = np.random.default_rng(0)
    ks = rng.uniform(0.5, 1.5, 200)
    ths = rng.uniform(0, math.pi, 200)
    paths = [LissajousPath(4e-3, 4e-3, 4.0, k, th) for k, th in zip(ks, ths, strict=True)]
    paper_sweep_time(paths[0], T)  # compile the kernels
    coverage_time(paths[0], T, U, target_fraction=0.999, bracket=False)
    print(f"pegvib_opt chapter-3 benchmark  (cores: {os.cpu_count()})")

    # 1. analytic crossings vs the Δt = 1 ms stepping implementation of the same algorithm
    n_cmp = 8
    t0 = time.perf_counter()
    step = [paper_sweep_time_stepping(p, T, t_max_s=60.0, dt_s=1e-3) for p in paths[:n_cmp]]
    t_step = (time.perf_counter() - t0) / n_cmp
    t0 = time.perf_counter()
    exact = [paper_sweep_time(p, T, t_max_s=60.0) for p in paths[:n_cmp]]
    t_exact = (time.perf_counter() - t0) / n_cmp
    agree = all((math.isinf(a.time_s) and math.isinf(b.time_s))
                or abs(a.time_s - b.time_s) <= 1e-3 + 1e-9 for a, b in zip(exact, step, strict=True))
    print(f"[1] paper criterion, analytic vs Δt=1 ms stepping: {t_step / t_exact:8.0f}x faster "
          f"per evaluation (target >= 100x); same answers within Δt: {agree}")

    # 2. evaluations per second at t_max = 60 s
    r_single = _rate(lambda i: paper_sweep_time(paths[i % 200], T, t_max_s=60.0), 400)
    prob = SweepProblem(T, U, omega_rad_s=4.0, t_max_s=60.0)
    K, TH = np.meshgrid(np.linspace(0.5, 1.5, 100), np.radians(np.linspace(0, 180, 100)),
                        indexing="ij")
    t0 = time.perf_counter()
    prob.sweep_times(K, TH)
    r_batch1 = K.size / (time.perf_counter() - t0)
    r_cov = _rate(lambda i: coverage_time(paths[i % 200], T, U, t_max_s=60.0,
                                          target_fraction=0.999, bracket=False), 100)
    r_cov_b = _rate(lambda i: coverage_time(paths[i % 200], T, U, t_max_s=60.0,
                                            target_fraction=0.999), 50)
    print(f"[2] paper criterion: {r_single:8.0f} evals/s one at a time, {r_batch1:8.0f} evals/s "
          f"batched on 1 core (target >= 5000/s on 2 cores)")
    print(f"    exact criterion (q = 0.999, cells min(T)/40): {r_cov:6.0f} evals/s estimate only, "
          f"{r_cov_b:6.0f} evals/s with the guaranteed bracket (target >= 200/s)")

    # 3. a >= 10,000-point k-theta map on 2 cores
    kk = np.linspace(0.5, 1.5, 101)
    tt = np.radians(np.linspace(0, 180, 100))
    grid_sweep_times(prob, kk[:4], tt[:4], n_jobs=2)  # start the worker pool
    t0 = time.perf_counter()
    g = grid_sweep_times(prob, kk, tt, n_jobs=2)
    wall = time.perf_counter() - t0
    print(f"[3] {g.size}-point k-θ map, paper criterion, n_jobs=2: {wall:6.2f} s wall "
          f"({g.size / wall:8.0f} evals/s; target <= 2 s)")

    # 4. Optuna trials needed to come within 1 % of the dense-grid best
    kd = np.round(np.arange(0.5, 1.5 + 1e-9, 0.005), 6)
    td = np.radians(np.arange(0, 180 + 1e-9, 2.0))
    for ratio in (3.0, 3.516, 4.0, 5.0):
        p = prob.with_ratio(ratio)
        grid = grid_sweep_times(p, kd, td, n_jobs=2)
        best = float(np.min(grid))
        budget = int(0.05 * grid.size)
        import optuna
        from optuna.trial import TrialState

        name = f"bench-{ratio}"
        storage = optuna.storages.InMemoryStorage()
        res = optimise_k_theta(p, n_trials=budget, seed=0, storage=storage, study_name=name)
        st = optuna.load_study(study_name=name, storage=storage)
        vals = np.minimum.accumulate([t.value for t in st.get_trials(
            deepcopy=False, states=(TrialState.COMPLETE,))])
        hit = np.nonzero(vals <= best * 1.01)[0]
        n_hit = int(hit[0]) + 1 if hit.size else None
        msg = (f"{n_hit} trials = {100 * n_hit / grid.size:.2f} % of the grid" if n_hit
               else f"not within 1 % after {budget} trials (best {res.time_s:.3f} s)")
        n_near = int(np.count_nonzero(grid <= best * 1.01))
        print(f"[4] ratio {ratio:5.3f}: grid best {best:.3f} s over {grid.size} points "
              f"({n_near} within 1 %); Optuna within 1 %: {msg} (target <= 5 %)")


if __name__ == "__main__":
    main()
