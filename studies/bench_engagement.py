"""Speed of the engagement bench (``make bench``): prints measured times, one run.

Figures printed: wall time of one simulated trial of the default strategy at the
paper's point 5 and at a point needing several search movements, the mean over a
few repetitions, and one contact-force sweep (10 s of table motion).
"""

from __future__ import annotations

import time

import numpy as np

from pegvib_opt.engagement.bench import SimulatedBench
from pegvib_opt.engagement.strategy import ForceStrategy
from pegvib_opt.path import LissajousPath
from pegvib_opt.search.vibration import frequency_limits


def _time(fn, repeat: int) -> float:
    fn()  # warm-up
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t0) / repeat


def main() -> int:
    a = 3.999e-3
    lim = frequency_limits(a_m=a, b_m=a, k=1.1, delay_s=0.19, insertion_speed_m_s=0.05,
                           chamfer_angle_rad=np.pi / 4)
    path = LissajousPath(a, a, lim.omega_rad_s, 1.1, 0.0)
    bench = SimulatedBench()
    for label, pt in (("point 5 (A, B)", (a, a)), ("point 3 (A, -B)", (a, -a)),
                      ("U corner (5.59, 5.59) mm, times out at 60 s", (5.59e-3, 5.59e-3))):
        res = bench.run_trial(ForceStrategy(), path, pt, rng=np.random.default_rng(0))
        rep = 1 if "corner" in label else 10
        dt = _time(lambda pt=pt: bench.run_trial(ForceStrategy(), path, pt,
                                                 rng=np.random.default_rng(0),
                                                 keep_trace=False), rep)
        print(f"one trial, {label}: {dt * 1e3:.1f} ms wall "
              f"({res.outcome}, table time {res.table_time_s:.2f} s, "
              f"{res.n_search_movements} search movements)")
    dt = _time(lambda: bench.contact_force_sweep(LissajousPath(4e-3, 4e-3, 4.0, 1.1, 0.0)), 5)
    print(f"contact-force sweep (10 s, 251 samples): {dt * 1e3:.1f} ms wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
