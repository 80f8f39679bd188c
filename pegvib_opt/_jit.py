"""How the package's compiled kernels (numba) are made, and the one line a user sees
when one is compiled.

Every kernel module imports :func:`njit` from here instead of from numba. It is
``numba.njit`` itself; importing it also installs (once per process) a listener on
numba's compile event, which fires only on a real compilation (a cache miss), never
when a kernel is loaded from its cache. The first compilation of each kernel then
logs one INFO line on the logger ``"pegvib_opt"`` (stderr when run from
``pegvib-opt`` or a study, see :func:`pegvib_opt.runs.log.configure_logging`): compiling takes seconds, once;
later runs load the machine code from the cache (``cache=True``: the ``__pycache__``
folder beside each kernel module, or ``NUMBA_CACHE_DIR``). A fresh clone, a new
virtual environment or an edited kernel module has no valid cache:
``pegvib-opt warmup`` (run by ``make`` after installing) compiles every kernel ahead.

Plain-Python kernels for one short job (:func:`run_short`): importing numba and
loading its type system costs ~0.7 s of CPU before the first cached kernel runs, far
more than one short engagement trial needs. A command run in its own process (the
``pegvib-opt`` console script) may ask for the kernels as the plain Python functions
they are written as (same source, same arithmetic; tests compare both paths), numba
never imported. If the job is still running after a CPU budget, it is stopped,
every kernel is turned into its numba dispatcher in every module that holds it, and
the job runs again from the start, compiled: a long job costs at most the budget
more. ``PEGVIB_OPT_KERNELS=numba`` (or ``python``) forces one path.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["njit", "compiled_here", "run_short", "kernel_mode", "use_numba"]

R = TypeVar("R")

logger = logging.getLogger("pegvib_opt")

_lock = threading.Lock()
_installed = False
_reported: set[str] = set()
compiled_here: list[str] = []
"""Kernels (module.qualname) compiled, not loaded from a cache, in this process."""


def _kernel_name(dispatcher) -> str:
    fn = getattr(dispatcher, "py_func", None)
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', '?')}"


def _cache_dir(dispatcher) -> str:
    cache = getattr(dispatcher, "_cache", None)
    return str(getattr(cache, "_cache_path", "") or os.environ.get("NUMBA_CACHE_DIR", "?"))


def _install() -> None:
    global _installed
    with _lock:
        if _installed:
            return
        from numba.core import event

        class _OnCompile(event.Listener):
            """Logs the outermost compilation only (inlined helpers compile inside it)."""

            def __init__(self) -> None:
                self.depth = 0

            def on_start(self, ev) -> None:
                self.depth += 1
                if self.depth != 1:
                    return
                disp = (ev.data or {}).get("dispatcher")
                name = _kernel_name(disp)
                compiled_here.append(name)
                if name in _reported or not name.startswith("pegvib_opt."):
                    return
                _reported.add(name)
                logger.info("compiling the numba kernel %s once (a few seconds; it is cached "
                            "in %s for later runs; `pegvib-opt warmup` compiles every "
                            "kernel ahead)", name, _cache_dir(disp))

            def on_end(self, ev) -> None:
                self.depth -= 1

        event.register("numba:compile", _OnCompile())
        _installed = True


# "python": kernels are the plain functions (registered in _python_kernels, each with
# its njit options, so use_numba can compile them later); "numba": dispatchers.
# Undecided (None) until the first kernel is made: numba unless run_short asked first.
_mode: str | None = None
_python_kernels: dict[Any, dict[str, Any]] = {}
ENV = "PEGVIB_OPT_KERNELS"


def kernel_mode() -> str | None:
    """``"python"``, ``"numba"`` or ``None`` (no kernel made yet in this process)."""
    return _mode


def njit(*args, **kwargs):
    """``numba.njit`` (same arguments), with the compile notice installed; the plain
    function itself (numba not imported) while plain-Python kernels are in use."""
    global _mode
    if _mode is None:
        _mode = "numba"
    if _mode == "python":
        if len(args) == 1 and callable(args[0]) and not kwargs:
            _python_kernels[args[0]] = {}
            return args[0]

        def register(fn):
            _python_kernels[fn] = dict(kwargs)
            return fn

        return register
    import numba

    _install()
    return numba.njit(*args, **kwargs)


def use_numba() -> None:
    """From now on compiled kernels: each plain-Python kernel made so far becomes its
    numba dispatcher (loaded from the cache, or compiled) in every ``pegvib_opt``
    module that holds it, so kernels calling kernels resolve to dispatchers."""
    global _mode
    with _lock:
        if _mode == "numba":
            return
        _mode = "numba"
    import numba

    _install()
    disp = {fn: numba.njit(**kw)(fn) for fn, kw in _python_kernels.items()}
    for name, mod in list(sys.modules.items()):
        if mod is None or not (name == "pegvib_opt" or name.startswith("pegvib_opt.")):
            continue
        ns = vars(mod)
        for attr, value in list(ns.items()):
            try:
                new = disp.get(value)
            except TypeError:  # unhashable value
                continue
            if new is not None:
                ns[attr] = new
    _python_kernels.clear()


class _OverBudget(BaseException):
    """Raised in the job by the CPU timer (a BaseException: no ``except Exception``
    in the job can swallow it)."""


def run_short(job: Callable[[], R], *, budget_s: float = 0.25) -> R:
    """``job()``, with plain-Python kernels when they can still be chosen (no kernel
    made yet in this process, the main thread, ``PEGVIB_OPT_KERNELS`` not ``numba``):
    after ``budget_s`` of CPU in plain Python the job is stopped and run again from the
    start with compiled kernels. ``job`` must have no effect outside what it returns
    (it may run twice) and must not print: print what it returns."""
    global _mode
    forced = os.environ.get(ENV, "").strip().lower()
    if forced == "numba" or threading.current_thread() is not threading.main_thread() \
            or not hasattr(signal, "setitimer"):
        return job()
    with _lock:
        if _mode is None:
            _mode = "python"
    if _mode != "python":
        return job()
    if forced == "python":
        return job()
    try:
        budget = float(os.environ.get(ENV + "_BUDGET_S", budget_s))
    except ValueError:
        budget = budget_s

    armed = [True]

    def over(signum, frame):
        if armed[0]:  # once, and never after the job has returned
            armed[0] = False
            raise _OverBudget

    previous = signal.signal(signal.SIGVTALRM, over)
    start = time.process_time()
    try:
        signal.setitimer(signal.ITIMER_VIRTUAL, max(budget, 1e-6))
        result = job()
        armed[0] = False
        return result
    except _OverBudget:
        logger.debug("plain-Python kernels: over %.2f s of CPU after %.2f s; running the "
                     "job again compiled", budget, time.process_time() - start)
    except Exception as exc:  # noqa: BLE001 - decided below
        from .errors import ModelError, ParameterError

        if isinstance(exc, (ParameterError, ModelError)):
            raise  # the job's own answer (bad input, a model limit), not the kernels' form
        # plain Python checks what compiled code does not (an index past an array's
        # end raises): the compiled kernels are the reference, so they answer
        logger.debug("plain-Python kernels raised %r; running the job again compiled", exc)
    finally:
        armed[0] = False
        signal.setitimer(signal.ITIMER_VIRTUAL, 0.0)
        signal.signal(signal.SIGVTALRM, previous)
    use_numba()
    return job()


