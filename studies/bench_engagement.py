"""Speed of the engagement bench (``make bench``): prints measured times, one run.

Figures printed: the real-time ratio (table time simulated per second of compute)
of 60 s trials of the default strategy that time out (the U corner, which the
sweep never brings within the capture circle, and point 2), measured as wall time
and as process CPU time (the machine may be shared; CPU time is the bench's own
cost), plus single trials at point 5 and point 3 and one contact-force sweep.
Target (issue 14): ≥ 1000× real time for a 60 s trial, at the default physics step
(20 ms). The converged contact model's rate (issue 19: contact events located in
time, analytic surfaces, iterated solve, stick-slip friction) is printed beside it
for the same 60 s trial and for point 2 (a 4 s search near the mouth, where its
solve costs most), with its solves and geometry iterations per physics step; issue
19 asks ≥ 1000× for it too, which it does not reach yet (see the README).
The MuJoCo engine's rate (issue 19.4: the same bench on MuJoCo,
:mod:`pegvib_opt.engagement.mujoco_engine`) is printed after them.
"""

from __future__ import annotations

import time

import numpy as np

from pegvib_opt.engagement.bench import BenchParams, SimulatedBench
from pegvib_opt.engagement.strategy import ForceStrategy
from pegvib_opt.geometry import Chamfer
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search.vibration import frequency_limits


def _time(fn, repeat: int) -> tuple[float, float]:
    """(wall, cpu) seconds per call, after one warm-up call (compilation)."""
    fn()
    w, c = time.perf_counter(), time.process_time()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - w) / repeat, (time.process_time() - c) / repeat


def main() -> int:
    a = 3.999e-3
    lim = frequency_limits(a_m=a, b_m=a, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer=Chamfer.from_angle(np.pi / 4))
    path = LissajousPath(a, a, lim.omega_rad_s, 1.1, 0.0)
    bench = SimulatedBench()
    for label, pt, rep in (("point 5 (A, B)", (a, a), 20), ("point 3 (A, -B)", (a, -a), 10),
                           ("U corner (5.59, 5.59) mm", (5.59e-3, 5.59e-3), 3),
                           ("point 2 (0, -B)", (0.0, -a), 3)):
        res = bench.run_trial(ForceStrategy(), path, pt, rng=np.random.default_rng(0),
                              keep_trace=False)
        wall, cpu = _time(lambda pt=pt: bench.run_trial(
            ForceStrategy(), path, pt, rng=np.random.default_rng(0), keep_trace=False), rep)
        print(f"one trial, {label}: {wall * 1e3:.1f} ms wall, {cpu * 1e3:.1f} ms CPU "
              f"({res.outcome}, table time {res.table_time_s:.2f} s, "
              f"{res.n_search_movements} search movements); real-time ratio "
              f"{res.table_time_s / wall:.0f}x wall, {res.table_time_s / cpu:.0f}x CPU")
    conv = SimulatedBench(BenchParams(contact_model="converged"))
    for label, pt in (("U corner (5.59, 5.59) mm", (5.59e-3, 5.59e-3)),
                      ("point 2 (0, -B)", (0.0, -a))):
        res = conv.run_trial(ForceStrategy(), path, pt, rng=np.random.default_rng(0),
                             keep_trace=False)
        conv.stats = [0, 0]
        wall, cpu = _time(lambda pt=pt: conv.run_trial(
            ForceStrategy(), path, pt, rng=np.random.default_rng(0), keep_trace=False), 1)
        solves, iters = conv.stats[0] / 2, conv.stats[1] / 2  # the warm-up call counted too
        print(f"converged contact model, one trial, {label}: {wall * 1e3:.0f} ms wall, "
              f"{cpu * 1e3:.0f} ms CPU ({res.outcome}, table time {res.table_time_s:.2f} s, "
              f"{res.n_physics_steps} physics steps, {solves / res.n_physics_steps:.2f} "
              f"solves and {iters / res.n_physics_steps:.1f} geometry iterations per step, "
              f"{res.n_unconverged_steps} unconverged); real-time ratio "
              f"{res.table_time_s / wall:.0f}x wall, {res.table_time_s / cpu:.0f}x CPU")
    # the MuJoCo engine (issue 19.4), the same controller and trial rules: a 10 s trial
    # at the U corner (a timeout, table moving throughout)
    from pegvib_opt.engagement.mujoco_engine import MujocoBench

    mj = MujocoBench()
    pt = (5.59e-3, 5.59e-3)
    w0, c0 = time.perf_counter(), time.process_time()
    res = mj.run_trial(ForceStrategy(), path, pt, rng=np.random.default_rng(0),
                       keep_trace=False, t_max_s=10.0)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    print(f"MuJoCo engine, one trial, U corner (5.59, 5.59) mm, t_max 10 s: "
          f"{wall * 1e3:.0f} ms wall, {cpu * 1e3:.0f} ms CPU ({res.outcome}, table time "
          f"{res.table_time_s:.2f} s, {res.n_physics_steps} MuJoCo steps of "
          f"{mj.dt * 1e3:.3f} ms); real-time ratio {res.table_time_s / wall:.1f}x wall, "
          f"{res.table_time_s / cpu:.1f}x CPU")
    wall, cpu = _time(lambda: bench.contact_force_sweep(LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0)),
                      5)
    print(f"contact-force sweep (10 s, 251 samples): {wall * 1e3:.1f} ms wall, "
          f"{cpu * 1e3:.1f} ms CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
