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
"""

from __future__ import annotations

import logging
import os
import threading

__all__ = ["njit", "compiled_here"]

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


def njit(*args, **kwargs):
    """``numba.njit`` (same arguments), with the compile notice installed."""
    import numba

    _install()
    return numba.njit(*args, **kwargs)


