"""Speed benchmark of the chapter-3 engine (``make bench``). Every figure is measured in
this run, on this machine; targets from the issue are printed beside them."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import numpy as np

from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath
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
        res = optimise_k_theta(p, n_trials=budget, seed=0, study_name=f"bench-{ratio}")
        vals = np.minimum.accumulate(res.trial_values)  # the completed trials, in order
        hit = np.nonzero(vals <= best * 1.01)[0]
        n_hit = int(hit[0]) + 1 if hit.size else None
        msg = (f"{n_hit} trials = {100 * n_hit / grid.size:.2f} % of the grid" if n_hit
               else f"not within 1 % after {budget} trials (best {res.time_s:.3f} s)")
        n_near = int(np.count_nonzero(grid <= best * 1.01))
        print(f"[4] ratio {ratio:5.3f}: grid best {best:.3f} s over {grid.size} points "
              f"({n_near} within 1 %); Optuna within 1 %: {msg} (target <= 5 %)")

    paper_on_demand_bench(T)
    sampled_path_bench()


_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _child(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints ``key=value`` lines (peak RSS from
    ``resource``, so each figure is the high-water mark of that process alone)."""
    pre = ("import resource, time, numpy as np\n"
           "def peak_mb(): return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n")
    r = subprocess.run([sys.executable, "-c", pre + code], capture_output=True, text=True,
                       check=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    return {k: float(v) for k, v in (ln.split("=") for ln in r.stdout.split() if "=" in ln)}


_PAPER_CODE = """
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.search.frequency_search import SweepProblem
T = PegHole().tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
rng = np.random.default_rng(0)
k, th = rng.uniform(0.5, 1.5, {n}), rng.uniform(0, np.pi, {n})
if {covered_only}:  # keep the cases covered by 60 s (cost must not grow with t_max)
    ok = np.isfinite(SweepProblem(T, U, t_max_s=60.0).sweep_times(k, th))
    k, th = k[ok], th[ok]
prob = SweepProblem(T, U, t_max_s={t_max})
prob.sweep_times(k[:10], th[:10])  # compile / load the numba cache
base = peak_mb()
c0, t0 = time.process_time(), time.perf_counter()
out = prob.sweep_times(k, th)
cpu, wall = time.process_time() - c0, time.perf_counter() - t0
extra = peak_mb() - base
# the earlier implementations, kept as the tests' oracles, on the same cases in this process:
# the first on-demand kernel (a libm sine and a union update per crossing) on all of them,
# the full-matrix one (every crossing up to t_max, y as one matrix) on a slice
import sys
sys.path.insert(0, {root!r})
from tests.search._reference_kernels import paper_batch, paper_on_demand_sines
from pegvib_opt.search import sweep
path = prob.path(1.0, 0.0)
tau, off, nl = sweep._crossings(path, T, sweep.PaperReading(), path.omega_rad_s * {t_max})
lo_b, hi_b = sweep._boundaries(path, T, sweep.PaperReading())
def sines(kk, tt):
    return paper_on_demand_sines(tau, off, nl, kk, tt, path.b_m, T.ty_m / 2, lo_b, hi_b) / 4.0
sines(k[:10], th[:10])
c0 = time.process_time()
ref_s = sines(k, th)
sines_cpu = time.process_time() - c0
m = min(k.size, 20000 if {t_max} <= 240 else 5000)  # the matrix is m x crossings
def old(kk, tt):
    y = path.b_m * np.sin(np.outer(kk, tau) + tt[:, None])
    return paper_batch(tau, np.ascontiguousarray(y), off, nl, T.ty_m / 2, lo_b, hi_b) / 4.0
old(k[:10], th[:10])
c0 = time.process_time()
ref = old(k[:m], th[:m])
old_rate = m / (time.process_time() - c0)
same = bool(np.array_equal(ref, out[:m]) and np.array_equal(ref_s, out))
print(f"rate={{k.size / cpu}} wall_rate={{k.size / wall}} extra_mb={{extra}} n={{k.size}} "
      f"covered={{np.isfinite(out).mean()}} sines_rate={{k.size / sines_cpu}} "
      f"old_rate={{old_rate}} same={{int(same)}}")
"""


def paper_on_demand_bench(T) -> None:
    """Issue 12 item 2: the paper criterion batched, y on demand, one core. Rates are CPU
    time (``time.process_time``) of the one-thread child, so a loaded machine slows them
    less than wall time; the ratios to the earlier kernels are measured in the same run."""
    n = 1_000_000
    load0 = os.getloadavg()[0]
    r60 = _child(_PAPER_CODE.format(t_max=60.0, n=n, covered_only=False, root=_ROOT))
    r240 = _child(_PAPER_CODE.format(t_max=240.0, n=n, covered_only=False, root=_ROOT))
    c60 = _child(_PAPER_CODE.format(t_max=60.0, n=n // 4, covered_only=True, root=_ROOT))
    c960 = _child(_PAPER_CODE.format(t_max=960.0, n=n // 4, covered_only=True, root=_ROOT))
    load = max(load0, os.getloadavg()[0])
    print(f"[5] paper criterion batched on 1 core, {n:.0e} random (k, θ), t_max = 60 s: "
          f"{r60['rate']:9.0f} evals/s of CPU time = {r60['rate'] / 1e6:.2f}x the target "
          f"(>= 1e6/s); {r60['wall_rate']:9.0f}/s wall; load average up to {load:.1f} on "
          f"{os.cpu_count()} cores")
    print(f"    same run, same cases: first on-demand kernel (a sine and a union update per "
          f"crossing) {r60['sines_rate']:8.0f}/s: now {r60['rate'] / r60['sines_rate']:.2f}x; "
          f"full-matrix implementation {r60['old_rate']:8.0f}/s at 60 s, "
          f"{c960['old_rate']:8.0f} at 960 s: now {r60['rate'] / r60['old_rate']:.1f}x and "
          f"{c960['rate'] / c960['old_rate']:.1f}x; bit-identical answers: "
          f"{bool(r60['same'] and c960['same'] and r240['same'] and c60['same'])}")
    print(f"    cost t_max 960 s / 60 s on the cases covered by 60 s: "
          f"{c60['rate'] / c960['rate']:.2f}x (target 1x; full-matrix implementation "
          f"{c60['old_rate'] / c960['old_rate']:.1f}x)")
    print(f"    extra peak memory: {1e6 * r60['extra_mb'] / n:.0f} B/evaluation at 60 s, "
          f"{1e6 * r240['extra_mb'] / n:.0f} B at 240 s (inputs and result included; "
          f"target O(1), was 4.9 kB at 60 s)")


_SAMPLED_CODE = """
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.paths.trajectories import LissajousPath, SampledPath
from pegvib_opt.search.coverage import coverage_time
T = PegHole().tolerance_box()
U = Uncertainty.symmetric_mm(5.59)
lis = LissajousPath(4.2e-3, 4.2e-3, 4.0, 1.1, 0.0)
small = SampledPath.from_function(lis.position, 1.0, 1e-3)
coverage_time(small, T, U, t_max_s=1.0, target_fraction=0.999)  # compile
n = {n}
path = SampledPath.from_function(lis.position, 60.0, 60.0 / (n - 1))
base = peak_mb()
t0 = time.perf_counter()
r = coverage_time(path, T, U, t_max_s=60.0, target_fraction=0.999)
wall = time.perf_counter() - t0
print(f"wall={{wall}} extra_mb={{peak_mb() - base}} total_mb={{peak_mb()}} t={{r.time_s}}")
"""


def sampled_path_bench() -> None:
    """Issue 12 item 3: coverage_time on a SampledPath, events streamed per column."""
    r5 = _child(_SAMPLED_CODE.format(n=100_000))
    r6 = _child(_SAMPLED_CODE.format(n=1_000_000))
    print(f"[6] coverage_time (q = 0.999, bracket) on a SampledPath of 1e6 samples: "
          f"{r6['wall']:.2f} s, peak memory {r6['total_mb']:.0f} MB for the whole process "
          f"({r6['extra_mb']:.0f} MB above the path itself) = "
          f"{r6['total_mb'] / 300:.2f}x the 300 MB budget")
    print(f"    time 1e6 / 1e5 samples: {r6['wall'] / r5['wall']:.1f}x (linear = 10x; "
          f"N^1.28 would be {10 ** 1.28:.0f}x); same answer as 1e5 to "
          f"{abs(r6['t'] - r5['t']):.1e} s")


if __name__ == "__main__":
    if "--only-new" in sys.argv:
        from pegvib_opt.geometry import PegHole

        paper_on_demand_bench(PegHole().tolerance_box())
        sampled_path_bench()
    else:
        main()
