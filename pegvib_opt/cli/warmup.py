"""``pegvib-opt warmup``: compile every numba kernel once, ahead of the first study.

A kernel compiles on its first use in a fresh clone, a new virtual environment or
after an edit of its module (seconds each), and is then cached beside its module
(:mod:`pegvib_opt._jit`). This command runs one small evaluation of each single-
evaluation subcommand (``sweep-time``, ``engage``, ``search-time`` per path family),
``--jobs`` at a time in their own processes, so every kernel they and the studies use
is compiled and cached; ``make`` runs it after installing. A second run only loads
the caches (well under a second per command).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

# the longest first (the contact kernels), so two processes finish about together
WARMUP_COMMANDS: tuple[tuple[str, ...], ...] = (
    ("engage",),
    ("sweep-time",),
    ("search-time", "--path", "spiral", "--pitch-mm", "2"),
    ("search-time", "--path", "raster", "--spacing-mm", "2"),
    ("search-time", "--path", "lissajous"),
    ("impact", "--impact-law", "stronge"),
)


def _cmd_warmup(args) -> int:
    from ..errors import ParameterError

    jobs = int(args.jobs)
    if jobs < 1:
        raise ParameterError(f"--jobs must be >= 1 (got {jobs})")
    pending = list(WARMUP_COMMANDS)
    running: list[tuple[tuple[str, ...], subprocess.Popen, float]] = []
    failed = 0
    t0 = time.perf_counter()
    while pending or running:
        while pending and len(running) < jobs:
            cmd = pending.pop(0)
            proc = subprocess.Popen([sys.executable, "-m", "pegvib_opt.cli", *cmd, "--json"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                    env={**os.environ, "PEGVIB_OPT_KERNELS": "numba"},
                                    text=True)
            running.append((cmd, proc, time.perf_counter()))
        cmd, proc, start = running.pop(0)
        err = proc.communicate()[1]
        took = time.perf_counter() - start
        compiled = sum("compiling the numba kernel" in line for line in err.splitlines())
        if proc.returncode != 0:
            failed += 1
            print(f"warmup: {' '.join(cmd)}: FAILED (exit {proc.returncode})\n{err.strip()}",
                  file=sys.stderr)
        elif not args.quiet:
            print(f"warmup: {' '.join(cmd):28s} {took:5.1f} s, "
                  f"{compiled} kernel{'s' if compiled != 1 else ''} compiled", flush=True)
    if not args.quiet:
        print(f"warmup: done in {time.perf_counter() - t0:.1f} s", flush=True)
    return 1 if failed else 0


def register(sub) -> None:
    """Add ``warmup`` to the ``pegvib-opt`` parser."""
    p = sub.add_parser(
        "warmup", help="compile and cache every numba kernel now (a fresh clone or venv "
        "otherwise compiles each on first use)",
        description="Run one small evaluation of each single-evaluation subcommand in its "
        "own process, so every compiled kernel is built and cached beside its module. "
        "Exit status 1 if one failed.")
    p.add_argument("--jobs", type=int, default=2, help="processes at a time (default: 2)")
    p.add_argument("--quiet", action="store_true", help="print nothing unless one fails")
    p.set_defaults(func=_cmd_warmup)
