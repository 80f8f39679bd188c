"""Parallel chunks through joblib, on local processes or an existing Dask cluster,
each chunk cached on disk under a key of its parameters and the package's code.

A chunk is a pure function of its explicit arguments returning arrays or records.
:func:`run_chunks` evaluates a list of them and returns the results in order;
with ``cache_dir`` each finished chunk is stored atomically, as data only (``.npz``
read with ``allow_pickle=False``; nothing from a cache folder is ever unpickled), under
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

__all__ = ["guard_workers", "run_chunks", "use_dask", "dask_scheduler", "check_scheduler", "chunk_key", "DataCache", "store_value",
           "load_value", "entry_path"]

_SCHEDULER: str | None = None
_CLIENT: Any = None


def dask_scheduler() -> str | None:
    """The Dask scheduler address chunks are sent to, or ``None`` (local processes)."""
    return _SCHEDULER


DASK_CONNECT_TIMEOUT_S = 10.0
"""A Dask scheduler that does not answer within this many seconds is an error (checked
before any work, by the run and by ``check-config`` alike)."""


def check_scheduler(address: Any, *, connect: bool = True) -> str:
    """``address`` when it is a ``tcp://host:port`` (or ``tls://``, ``ws://``...) Dask
    scheduler address, ``distributed`` is installed and (``connect``) a TCP connection to
    it opens within :data:`DASK_CONNECT_TIMEOUT_S`; else a one-line ParameterError."""
    from urllib.parse import urlsplit

    if not isinstance(address, str) or "://" not in address or len(address) > 300:
        raise ParameterError(f"dask_scheduler must be an address like 'tcp://host:8786' "
                             f"(got {str(address)[:80]!r})")
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if parts.scheme not in ("tcp", "tls", "ws", "wss") or not host or port is None \
            or parts.path not in ("", "/"):
        raise ParameterError(f"dask_scheduler must be an address like 'tcp://host:8786' "
                             f"(got {address[:80]!r})")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ParameterError("dask_scheduler needs the 'distributed' package: "
                             "pip install 'pegvib_opt[distributed]'") from None
    if connect:
        why = _probe_scheduler(address, DASK_CONNECT_TIMEOUT_S)
        if why:
            raise ParameterError(f"dask_scheduler {address!r} cannot be reached within "
                                 f"{DASK_CONNECT_TIMEOUT_S:g} s ({why})")
    return address


def _probe_scheduler(address: str, timeout: float) -> str:
    """Empty when a Dask scheduler answers at ``address`` within ``timeout`` s (its
    handshake and an ``identity`` request); else why not. Runs in a thread of its own with
    a hard deadline, so nothing the other end sends (or does not send) can hang or crash it."""
    import asyncio
    import threading

    result: list[str] = ["no answer"]

    async def probe() -> str:
        from distributed.comm import connect

        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            reply = await comm.read()
        finally:
            comm.abort()
        if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
            return "what answers there is not a Dask scheduler"
        return ""

    def target() -> None:
        try:
            result[0] = asyncio.run(asyncio.wait_for(probe(), timeout))
        except (TimeoutError, asyncio.TimeoutError):
            result[0] = "no answer"
        except OSError as exc:
            result[0] = exc.strerror or type(exc).__name__
        except Exception as exc:  # noqa: BLE001 - garbage from the other end
            result[0] = f"not a Dask scheduler ({type(exc).__name__})"

    t = threading.Thread(target=target, daemon=True, name="dask-probe")
    t.start()
    t.join(timeout + 2.0)
    return result[0] if not t.is_alive() else "no answer"


@contextlib.contextmanager
def use_dask(address: str | None) -> Iterator[None]:
    """Send every :func:`run_chunks` inside the block to the Dask scheduler at
    ``address`` (``None``: keep the current backend)."""
    global _SCHEDULER, _CLIENT
    if address is None:
        yield
        return
    check_scheduler(address)
    prev, prev_client = _SCHEDULER, _CLIENT
    _SCHEDULER, _CLIENT = address, None
    try:
        yield
    finally:
        if _CLIENT is not None:
            _CLIENT.close()
        _SCHEDULER, _CLIENT = prev, prev_client


WATCH_ENV = "PEGVIB_OPT_STUDY_PID"
"""Set by a study command to its own pid: every process it starts (loky workers, the
Optuna background process) that imports pegvib_opt then exits within a second of being
orphaned, so a study killed with SIGKILL (which it cannot catch) leaves no workers."""


def guard_workers() -> None:
    """Make the worker processes this process starts from now on exit when it dies."""
    import os

    os.environ[WATCH_ENV] = str(os.getpid())


def _watch_parent() -> None:
    """In a process started under :func:`guard_workers`: a daemon thread that ends the
    process (``os._exit``) as soon as its parent is gone (it is re-parented)."""
    import os
    import threading
    import time

    mark = os.environ.get(WATCH_ENV, "")
    if not mark.isdigit() or int(mark) == os.getpid():
        return
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(70)

    threading.Thread(target=watch, name="pegvib-opt-parent-watch", daemon=True).start()


MIN_PARALLEL_S = 0.5
"""Local work estimated below this (s of CPU in all) is not sent to worker processes."""


def chunk_key(fn: Callable, args: tuple) -> str:
    """Cache key of one chunk: the function's qualified name, its arguments, the code."""
    from .identity import key

    return key(getattr(fn, "__module__", ""), getattr(fn, "__qualname__", repr(fn)), args)


# ------------------------------------------------------------------ data-only cache
# A cache entry is one ``.npz`` file (NumPy's zip of ``.npy`` arrays, read with
# ``allow_pickle=False``) holding the value's arrays and a JSON description of the
# rest (numbers, strings, lists, tuples, dicts, pandas frames, dataclasses of this
# package). Nothing in it is ever executed: a planted file can at worst be refused.
# Its name is the key (:func:`chunk_key`: function, arguments, code hash); the key and
# a SHA-256 of the content (an HMAC when ``PEGVIB_OPT_MANIFEST_KEY`` is set) are stored
# inside and checked on every read, so a renamed, altered or truncated entry is
# recomputed rather than used.

CACHE_SUFFIX = ".npz"
_SCALARS = (type(None), bool, int, str)
_PD_DTYPES = ("boolean", "Int64", "Float64", "string", "str")


class _NotStorable(TypeError):
    """A value the data-only format cannot hold (then it is not cached, just computed)."""


def _enc(v: Any, arrays: list) -> Any:
    import dataclasses

    import numpy as np

    if isinstance(v, _SCALARS):
        return v
    if isinstance(v, float):
        return {"f": repr(v)} if v != v or v in (float("inf"), float("-inf")) else v
    if isinstance(v, (np.ndarray, np.generic)):
        a = np.asarray(v)
        if a.dtype.kind not in "biufcUS" or a.dtype.hasobject:
            raise _NotStorable(f"array of dtype {a.dtype}")
        arrays.append(np.ascontiguousarray(a))
        return {"a": len(arrays) - 1, "scalar": isinstance(v, np.generic)}
    if type(v) is list:
        return {"l": [_enc(x, arrays) for x in v]}
    if type(v) is tuple:
        return {"t": [_enc(x, arrays) for x in v]}
    if type(v) is dict:
        return {"d": [[_enc(k, arrays), _enc(x, arrays)] for k, x in v.items()]}
    import pandas as pd

    if isinstance(v, pd.DataFrame):
        if not isinstance(v.index, pd.RangeIndex) or v.index.start != 0 or v.index.step != 1:
            raise _NotStorable("a frame with an index other than 0..n-1")
        cols = []
        for c in v.columns:
            col = v[c]
            dt = str(col.dtype)
            if isinstance(col.dtype, np.dtype) and col.dtype.kind in "biufcM":
                cols.append({"dtype": dt, "v": _enc(col.to_numpy(), arrays)})
            elif dt in _PD_DTYPES or dt == "object":
                cols.append({"dtype": dt, "v": _enc(col.astype(object).where(col.notna(), None)
                                                    .tolist() if dt != "object" else
                                                    col.tolist(), arrays)})
            else:
                raise _NotStorable(f"a frame column of dtype {dt}")
        return {"df": {"columns": _enc(list(v.columns), arrays), "cols": cols, "n": len(v)}}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        cls = type(v)
        if not cls.__module__.startswith("pegvib_opt."):
            raise _NotStorable(f"dataclass {cls.__qualname__} outside pegvib_opt")
        return {"dc": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _enc(getattr(v, f.name), arrays)
                           for f in dataclasses.fields(v)}}
    raise _NotStorable(f"a value of type {type(v).__name__}")


def _dec(t: Any, arrays) -> Any:
    import dataclasses
    import sys

    if t is None or isinstance(t, (bool, int, float, str)):
        return t
    if not isinstance(t, dict) or len(t) < 1:
        raise ValueError("malformed cache entry")
    if "f" in t:
        return float(t["f"])
    if "a" in t:
        a = arrays[f"a{int(t['a'])}"]
        return a[()] if t.get("scalar") else a
    if "l" in t:
        return [_dec(x, arrays) for x in t["l"]]
    if "t" in t:
        return tuple(_dec(x, arrays) for x in t["t"])
    if "d" in t:
        return {_dec(k, arrays): _dec(x, arrays) for k, x in t["d"]}
    if "df" in t:
        import pandas as pd

        d = t["df"]
        cols = _dec(d["columns"], arrays)
        data = {}
        for name, c in zip(cols, d["cols"], strict=True):
            v = _dec(c["v"], arrays)
            dt = c["dtype"]
            if dt == "object":
                data[name] = pd.Series(v, dtype=object)
            elif dt in _PD_DTYPES:
                data[name] = pd.Series(v, dtype=object).astype(dt)
            else:
                data[name] = pd.Series(v, dtype=dt)
        if len(set(cols)) != len(cols):
            raise ValueError("malformed cache entry (repeated column)")
        df = pd.DataFrame(data, columns=cols) if cols else pd.DataFrame(index=range(d["n"]))
        return df.reset_index(drop=True)
    if "dc" in t:
        mod, _, qual = str(t["dc"]).partition(":")
        m = sys.modules.get(mod) if mod.startswith("pegvib_opt.") else None
        cls = getattr(m, qual, None) if m is not None and "." not in qual else None
        if cls is None or not dataclasses.is_dataclass(cls) or not isinstance(cls, type):
            raise ValueError(f"cache entry names an unknown dataclass {t['dc']!r}")
        names = {f.name for f in dataclasses.fields(cls)}
        fields = t["fields"]
        if set(fields) != names:
            raise ValueError("cache entry fields differ from the dataclass")
        obj = cls.__new__(cls)
        for k, x in fields.items():
            object.__setattr__(obj, k, _dec(x, arrays))
        return obj
    raise ValueError("malformed cache entry")


def _content_digest(key: str, tree: str, arrays: Sequence[Any]) -> str:
    import hashlib
    import hmac
    import os

    from ._io import HMAC_ENV

    secret = os.environ.get(HMAC_ENV)
    h = hmac.new(secret.encode(), digestmod=hashlib.sha256) if secret else hashlib.sha256()
    h.update(key.encode() + b"\0" + tree.encode() + b"\0")
    for a in arrays:
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(memoryview(a).cast("B") if a.size else b"")
    return h.hexdigest()


def store_value(path: str | Path, key: str, value: Any) -> bool:
    """Write ``value`` as a data-only cache entry at ``path`` (atomically); False (and
    nothing written) when the format cannot hold it."""
    import json

    import numpy as np

    from ._io import atomic_write, unrecord

    arrays: list = []
    try:
        tree = json.dumps(_enc(value, arrays), separators=(",", ":"))
    except (_NotStorable, ValueError, RecursionError):
        return False
    meta = {"format": 1, "key": key, "tree": tree,
            "sha256": _content_digest(key, tree, arrays)}
    blob = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=blob, **{f"a{i}": a for i, a in enumerate(arrays)})

    atomic_write(path, write)
    unrecord(path)  # cache entries are state, not outputs of the run
    return True


def load_value(path: str | Path, key: str) -> tuple[bool, Any]:
    """``(True, value)`` from the entry at ``path`` when it is a regular file holding
    ``key`` and its content digest matches; ``(False, None)`` otherwise (never raises,
    never unpickles: ``allow_pickle=False``)."""
    import json
    import os
    import stat

    import numpy as np

    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            return False, None
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            meta = json.loads(bytes(z["meta"]).decode())
            if not isinstance(meta, dict) or meta.get("format") != 1 or meta.get("key") != key:
                return False, None
            arrays = {n: z[n] for n in names if n != "meta"}
        order = sorted(arrays, key=lambda n: int(n[1:]))
        if order != [f"a{i}" for i in range(len(order))]:
            return False, None
        tree = meta["tree"]
        if meta.get("sha256") != _content_digest(key, tree, [arrays[n] for n in order]):
            return False, None
        return True, _dec(json.loads(tree), arrays)
    except Exception:  # unreadable, altered or foreign entry: recompute it
        return False, None


def entry_path(cache_dir: str | Path, k: str) -> Path:
    """Where the entry of key ``k`` lives under ``cache_dir``."""
    from ._io import output_path

    return output_path(Path(cache_dir) / "chunks" / k[:2], k, CACHE_SUFFIX)


class DataCache:
    """A drop-in for the ``joblib.Memory`` uses of the studies, storing data only:
    ``DataCache(folder).cache(fn)`` is ``fn`` whose results are kept in ``folder`` under
    :func:`chunk_key` of the function, every argument and the package's code hash (so
    any code edit recomputes). ``location`` is the folder (what ``run_chunks`` takes)."""

    def __init__(self, location: str | Path) -> None:
        self.location = str(location)

    def cache(self, fn: Callable) -> _Cached:
        return _Cached(self.location, fn)


class _Cached:
    """A cached function (picklable, so it can be sent to worker processes)."""

    def __init__(self, location: str, fn: Callable) -> None:
        self.location, self.fn = location, fn

    def __call__(self, *args, **kwargs):
        k = chunk_key(self.fn, (args, tuple(sorted(kwargs.items()))))
        path = entry_path(self.location, k)
        ok, val = load_value(path, k)
        if ok:
            return val
        val = self.fn(*args, **kwargs)
        store_value(path, k, val)
        return val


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
            _CLIENT = Client(_SCHEDULER, set_as_default=False, timeout=DASK_CONNECT_TIMEOUT_S)
        except Exception as exc:  # noqa: BLE001 - unreachable, or not a scheduler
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

    from .log import task

    if n_jobs != -1 and (not isinstance(n_jobs, int) or isinstance(n_jobs, bool) or n_jobs < 1):
        raise ParameterError(f"n_jobs must be a positive integer or -1 (got {n_jobs!r})")
    args_list = [tuple(a) for a in chunk_args]
    results: list[Any] = [None] * len(args_list)
    todo = list(range(len(args_list)))
    paths: list[Path | None] = [None] * len(args_list)
    keys: list[str] = [""] * len(args_list)
    if cache_dir is not None:
        todo = []
        for i, a in enumerate(args_list):
            k = chunk_key(fn, a)
            paths[i] = entry_path(cache_dir, k)
            keys[i] = k
            ok, val = load_value(paths[i], k)
            if ok:
                results[i] = val
            else:
                todo.append(i)
    # inside a study: counts in the study's one display; else a bar when `progress`
    bar = task(len(args_list), desc, show=progress, initial=len(args_list) - len(todo))
    try:
        small = chunk_cost_s is not None and len(todo) * chunk_cost_s < MIN_PARALLEL_S
        if todo and _SCHEDULER is None and (n_jobs == 1 or len(todo) == 1 or small):
            gen: Any = (fn(*args_list[i]) for i in todo)
            _collect(gen, todo, results, paths, keys, bar)
        elif todo:
            with _backend(n_jobs) as jobs:
                gen = Parallel(n_jobs=jobs, return_as="generator")(
                    delayed(fn)(*args_list[i]) for i in todo)
                _collect(gen, todo, results, paths, keys, bar)
    finally:
        bar.close()
    return results


def _collect(gen, todo, results, paths, keys, bar) -> None:
    for i, res in zip(todo, gen, strict=True):
        results[i] = res
        if paths[i] is not None:
            store_value(paths[i], keys[i], res)
        bar.update(1)
