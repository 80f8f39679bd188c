"""Optuna studies run in one background process while the caller does other work.

The frequency-ratio study spends most of a cold run in Optuna's TPE sampler (a few ms
per trial, one core), while its maps and figures keep the other core busy only part of
the time. :func:`start_background` runs the given study runners in one spawned process,
one after the other, and returns at once; :meth:`Background.wait` joins it. (The k-θ
studies use it through :func:`pegvib_opt.search.optuna_search.start_k_theta_studies`,
which starts the ones not finished yet; the caller then calls
:func:`~pegvib_opt.search.optuna_search.optimise_k_theta_many` as before, which finds
the studies finished and only reads them.)

Why the answers do not change: each study runs in that one process exactly as it would
in the caller (trial-seeded sampler, one worker per study, the same storage), and the
caller's own call is the one that returns the results. If the process fails, the
caller's call redoes what is missing and raises the real error, if any.

Interruptions: the process stops with its parent (``PR_SET_PDEATHSIG`` on Linux, and a
watchdog thread everywhere) and on SIGTERM or SIGINT: the trial in progress is finished
and recorded first, so no trial is left RUNNING and a rerun resumes the studies at once
with exactly the trials of an uninterrupted run. A study needs a storage shared
between processes: a journal file or an RDB URL (never ``None``, in memory).
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["Background", "start_background"]


class Background:
    """Handle of the background process (``None``: nothing was left to run). The process
    writes one byte to its stdout per finished trial, which is all the progress bar
    reads."""

    def __init__(self, process: subprocess.Popen | None, total: int) -> None:
        self._process, self.total, self.completed = process, total, 0

    def wait(self, *, progress: bool = False, desc: str = "optuna") -> int | None:
        """Block until the process has ended; its exit code (``None``: none was started)."""
        if self._process is None:
            return None
        from .log import task

        fd = self._process.stdout.fileno()
        with task(self.total, desc, show=progress) as bar:
            while chunk := os.read(fd, 4096):
                self.completed += len(chunk)
                bar.set_done(min(self.completed, self.total))
        self._process.stdout.close()
        return self._process.wait()

    def cancel(self) -> None:
        """Stop the process (after its running trial is recorded)."""
        p = self._process
        if p is None or p.poll() is not None:
            return
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def start_background(calls: Sequence[tuple[Callable[..., Any], tuple, dict]], *,
                     total_trials: int) -> Background:
    """Run ``fn(*args, callbacks=(tick, stop), **kwargs)`` for each ``(fn, args, kwargs)``
    of ``calls``, one after the other, in one background process, and return at once.
    Each ``fn`` is an Optuna study runner that passes ``callbacks`` to
    ``study.optimize`` (``fn`` and its arguments are pickled: a module-level function).
    ``total_trials`` is what the progress bar counts to. No calls: nothing starts."""
    if not calls:
        return Background(None, 0)
    # a fresh interpreter running this module (no fork of a process with threads, and
    # unlike multiprocessing's spawn it does not import the caller's main script again),
    # with this copy of the package first on its path (another copy would have another
    # code hash, hence other study names)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    proc = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    proc.stdin.write(pickle.dumps((list(calls), os.getpid())))
    proc.stdin.close()
    return Background(proc, int(total_trials))


# ---------------------------------------------------------------- in the child process
_STOP_GRACE_S = 10.0
"""After a stop request, the running trial may finish for this long before the process
exits anyway (a trial of the default study takes milliseconds)."""


class _Stop(Exception):
    """Raised after a trial has been recorded, once a stop was requested."""


class _StopRequest:
    """SIGTERM, SIGINT or the parent's death set it; the trial in progress is finished
    and recorded, then the process exits (a trial is never left RUNNING, so a rerun
    does not wait for it to go stale)."""

    def __init__(self) -> None:
        self.set = False

    def __call__(self, *_args) -> None:
        if not self.set:
            self.set = True
            timer = threading.Timer(_STOP_GRACE_S, os._exit, args=(1,))
            timer.daemon = True  # the process may end sooner
            timer.start()

    def after_trial(self, study, trial) -> None:
        if self.set:
            raise _Stop


def _die_with_parent(parent_pid: int, stop: _StopRequest) -> None:
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        stop()

    threading.Thread(target=watch, daemon=True).start()


def _child() -> int:
    stop = _StopRequest()
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)  # Ctrl-C reaches the whole process group
    calls, parent_pid = pickle.loads(sys.stdin.buffer.read())
    _die_with_parent(parent_pid, stop)
    if os.getppid() != parent_pid:  # the parent died before the watch began
        return 1
    out = sys.stdout.buffer

    def tick(study, trial) -> None:
        out.write(b".")
        out.flush()

    try:
        for fn, args, kwargs in calls:
            if stop.set:
                return 1
            fn(*args, callbacks=(tick, stop.after_trial), **kwargs)
    except BaseException:  # noqa: BLE001 - the caller's own call redoes it and raises
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(_child())
