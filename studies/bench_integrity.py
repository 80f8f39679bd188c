"""Benchmark of results integrity and study speed (``make bench``).

Measured in this run, on this machine, targets from issues 8 and 12 beside them:
the default frequency-ratio study cold (fresh output folder, warm numba cache) and
warm (rerun with nothing changed), the share of the warm rerun spent on hashing,
locking and atomic writes, and the import time of the package and of the CLI.
``--quick`` uses the reduced study of the integrity tests instead of the default one.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _wall(cmd: list[str], env=None) -> float:
    return _timed(cmd, env)[0]


def _timed(cmd: list[str], env=None) -> tuple[float, float]:
    """Wall time and CPU time (user + system, the child's) of one command."""
    import resource

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _import_time(code: str, n: int = 5) -> float:
    return statistics.median(_wall([sys.executable, "-c", code]) for _ in range(n))


class _Timer:
    """Accumulates the time of the instrumented integrity functions (outermost call only;
    inside an atomic write the caller's own writing is not counted)."""

    def __init__(self) -> None:
        self.total = 0.0
        self.depth = 0
        self.by_name: dict[str, float] = {}

    def wrap(self, name, fn, *, exclude_callback: bool = False):
        timer = self

        def wrapped(*args, **kw):
            if timer.depth:
                return fn(*args, **kw)
            timer.depth += 1
            inner = [0.0]
            if exclude_callback:
                path, write = args

                def write_timed(tmp):
                    t = time.perf_counter()
                    try:
                        return write(tmp)
                    finally:
                        inner[0] += time.perf_counter() - t

                args = (path, write_timed)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                dt = time.perf_counter() - t0 - inner[0]
                timer.total += dt
                timer.by_name[name] = timer.by_name.get(name, 0.0) + dt
                timer.depth -= 1

        return wrapped


def _instrumented_warm_run(config: Path, out: Path) -> tuple[float, _Timer]:
    import filelock

    from pegvib_opt.runs import _io, identity
    from pegvib_opt.workflows.frequency_ratio import main

    timer = _Timer()
    identity.key = timer.wrap("hash keys", identity.key)
    identity.digest = timer.wrap("hash keys", identity.digest)
    _io.sha256 = timer.wrap("sha256 of files", _io.sha256)
    _io.unchanged = timer.wrap("checks of unchanged files", _io.unchanged)
    _io.fingerprint = timer.wrap("checks of unchanged files", _io.fingerprint)
    _io.atomic_write = timer.wrap("atomic writes", _io.atomic_write, exclude_callback=True)
    _io.write_manifest = timer.wrap("manifest", _io.write_manifest)
    _io.remove_temporaries = timer.wrap("locking", _io.remove_temporaries)
    filelock.FileLock.acquire = timer.wrap("locking", filelock.FileLock.acquire)
    filelock.FileLock.release = timer.wrap("locking", filelock.FileLock.release)
    import contextlib
    import io

    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(["--config", str(config), "--out", str(out), "--no-progress"])
    wall = time.perf_counter() - t0
    assert rc == 0
    return wall, timer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="reduced study (as in the tests)")
    args = ap.parse_args()
    config = ROOT / "studies" / "frequency_ratio.toml"
    label = "default"
    tmp = Path(tempfile.mkdtemp(prefix="bench_integrity_"))
    if args.quick:
        sys.path.insert(0, str(ROOT / "tests"))
        from integrity_study import tiny_config, write_config

        config = write_config(tmp / "tiny.toml", tiny_config())
        label = "reduced"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    study = [sys.executable, str(ROOT / "studies" / "frequency_ratio.py"), "--config", str(config),
             "--no-progress"]
    print(f"pegvib_opt integrity benchmark  (cores: {os.cpu_count()}, {label} frequency-ratio study)")
    # warm the numba cache (and every other import) once, outside the measurements
    _wall(study + ["--out", str(tmp / "warmup")], env)
    cold, cold_cpu = _timed(study + ["--out", str(tmp / "cold")], env)
    warms = [_timed(study + ["--out", str(tmp / "cold")], env) for _ in range(3)]
    warm = statistics.median(w for w, _ in warms)
    warm_cpu = statistics.median(c for _, c in warms)
    wall_in, timer = _instrumented_warm_run(config, tmp / "cold")
    share = timer.total / wall_in
    imp = _import_time("import pegvib_opt")
    cli = _import_time("from pegvib_opt.cli import build_parser; build_parser().format_help()")

    def row(name, value, unit, target, ok):
        print(f"  {name:<58} {value:8.3f} {unit:<3} target {target:<10} "
              f"{'holds' if ok else 'DOES NOT HOLD'}")

    load = os.getloadavg()[0]
    print(f"  (load average {load:.1f} on {os.cpu_count()} cores: wall times grow with other "
          "work on the machine; CPU times much less)")
    row("study cold: fresh output folder, warm numba cache", cold, "s", "<= 15 s", cold <= 15)
    print(f"      CPU time (user + system, all processes of the run)     {cold_cpu:8.3f} s")
    row("study warm: rerun, nothing changed (median of 3)", warm, "s", "<= 3 s", warm <= 3)
    print(f"      CPU time (user + system)                               {warm_cpu:8.3f} s")
    row("integrity overhead on the warm rerun (share of its time)", 100 * share, "%", "<= 5 %",
        share <= 0.05)
    for name, dt in sorted(timer.by_name.items()):
        print(f"      {name:<54} {dt * 1e3:8.1f} ms")
    print(f"      {'warm rerun in-process (denominator)':<54} {wall_in * 1e3:8.1f} ms")
    row("import pegvib_opt (median of 5, incl. interpreter start)", imp, "s", "<= 0.2 s",
        imp <= 0.2)
    row("pegvib-opt --help (median of 5, incl. interpreter start)", cli, "s", "<= 0.5 s",
        cli <= 0.5)


if __name__ == "__main__":
    main()
