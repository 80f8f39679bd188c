"""Parallel chunks through joblib, on local processes or an existing Dask cluster,
each chunk cached on disk under a key of its parameters and the package's code.

A chunk is a pure function of its explicit arguments returning arrays or records.
:func:`run_chunks` evaluates a list of them and returns the results in order;
with ``cache_dir`` each finished chunk is stored atomically under
``identity.key(function, arguments)``, so a rerun after a kill loses at most the
chunks that were in flight, and a rerun after any code edit or parameter change
recomputes exactly the chunks whose key changed. How chunks are cut never depends
on the backend or the number of workers, so neither changes a result.

Backend: local processes (joblib's ``loky``) by default; inside
``use_dask("tcp://host:8786")`` (or with ``[run] dask_scheduler`` in a study
file, or ``--dask-scheduler`` on the command line) every chunk runs on that Dask
cluster through ``distributed``'s joblib backend (``pip install
'pegvib_opt[distributed]'``).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from ..errors import ParameterError

__all__ = ["run_chunks", "use_dask", "dask_scheduler", "chunk_key"]

_SCHEDULER: str | None = None
_CLIENT: Any = None


def dask_scheduler() -> str | None:
    """The Dask scheduler address chunks are sent to, or ``None`` (local processes)."""
    return _SCHEDULER


@contextlib.contextmanager
def use_dask(address: str | None) -> Iterator[None]:
    """Send every :func:`run_chunks` inside the block to the Dask scheduler at
    ``address`` (``None``: keep the current backend)."""
    global _SCHEDULER, _CLIENT
    if address is None:
        yield
        return
    if not isinstance(address, str) or "://" not in address:
        raise ParameterError(f"dask_scheduler must be an address like 'tcp://host:8786' "
                             f"(got {address!r})")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ParameterError("dask_scheduler needs the 'distributed' package: "
                             "pip install 'pegvib_opt[distributed]'") from None
    prev, prev_client = _SCHEDULER, _CLIENT
    _SCHEDULER, _CLIENT = address, None
    try:
        yield
    finally:
        if _CLIENT is not None:
            _CLIENT.close()
        _SCHEDULER, _CLIENT = prev, prev_client


MIN_PARALLEL_S = 0.5
"""Local work estimated below this (s of CPU in all) is not sent to worker processes."""


def chunk_key(fn: Callable, args: tuple) -> str:
    """Cache key of one chunk: the function's qualified name, its arguments, the code."""
    from .identity import key

    return key(getattr(fn, "__module__", ""), getattr(fn, "__qualname__", repr(fn)), args)


def _load(path: Path):
    import joblib

    try:
        return True, joblib.load(path)
    except Exception:  # unreadable entry (e.g. an older format): recompute it
        return False, None


def _store(path: Path, value) -> None:
    import joblib

    from ._io import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda tmp: joblib.dump(value, tmp))
    from ._io import unrecord

    unrecord(path)  # cache entries are state, not outputs of the run


@contextlib.contextmanager
def _backend(n_jobs: int):
    global _CLIENT
    from joblib import parallel_config

    if _SCHEDULER is None:
        yield n_jobs
        return
    if _CLIENT is None:
        from distributed import Client

        try:
            _CLIENT = Client(_SCHEDULER, set_as_default=False, timeout=30)
        except OSError as exc:
            raise ParameterError(f"dask_scheduler {_SCHEDULER!r} cannot be reached "
                                 f"({exc})") from None
    with parallel_config(backend="dask", client=_CLIENT):
        yield -1


def run_chunks(
    fn: Callable[..., Any],
    chunk_args: Sequence[tuple],
    *,
    cache_dir: str | Path | None = None,
    n_jobs: int = 1,
    progress: bool = False,
    desc: str = "chunks",
    chunk_cost_s: float | None = None,
) -> list[Any]:
    """``[fn(*args) for args in chunk_args]``, in parallel, each result cached.

    ``fn`` must be a module-level function (it is sent to worker processes) whose
    result depends only on its arguments and the package's code. ``n_jobs`` local
    processes (``-1``: all cores; ``1``: in this process) unless a Dask scheduler is
    active (:func:`use_dask`), where every chunk goes to the cluster.
    ``chunk_cost_s`` (an estimate of one chunk's CPU time, s): local work estimated
    below :data:`MIN_PARALLEL_S` in all runs in this process, since starting worker
    processes costs more than it saves (about 1-2 s for their imports). The results
    and the cache are the same either way.
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    if n_jobs != -1 and (not isinstance(n_jobs, int) or isinstance(n_jobs, bool) or n_jobs < 1):
        raise ParameterError(f"n_jobs must be a positive integer or -1 (got {n_jobs!r})")
    args_list = [tuple(a) for a in chunk_args]
    results: list[Any] = [None] * len(args_list)
    todo = list(range(len(args_list)))
    paths: list[Path | None] = [None] * len(args_list)
    if cache_dir is not None:
        root = Path(cache_dir) / "chunks"
        todo = []
        for i, a in enumerate(args_list):
            k = chunk_key(fn, a)
            paths[i] = root / k[:2] / f"{k}.pkl"
            ok, val = _load(paths[i]) if paths[i].is_file() else (False, None)
            if ok:
                results[i] = val
            else:
                todo.append(i)
    bar = tqdm(total=len(args_list), initial=len(args_list) - len(todo), desc=desc,
               disable=not progress, leave=False)
    try:
        small = chunk_cost_s is not None and len(todo) * chunk_cost_s < MIN_PARALLEL_S
        if todo and _SCHEDULER is None and (n_jobs == 1 or len(todo) == 1 or small):
            gen: Any = (fn(*args_list[i]) for i in todo)
            _collect(gen, todo, results, paths, bar)
        elif todo:
            with _backend(n_jobs) as jobs:
                gen = Parallel(n_jobs=jobs, return_as="generator")(
                    delayed(fn)(*args_list[i]) for i in todo)
                _collect(gen, todo, results, paths, bar)
    finally:
        bar.close()
    return results


def _collect(gen, todo, results, paths, bar) -> None:
    for i, res in zip(todo, gen, strict=True):
        results[i] = res
        if paths[i] is not None:
            _store(paths[i], res)
        bar.update(1)
