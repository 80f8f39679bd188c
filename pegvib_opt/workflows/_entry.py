"""The one command-line entry shared by every study (private).

``studies/<name>.py`` and ``pegvib-opt study-<name>`` both end here: parse
``--config``/``--out``/``--no-progress`` (and ``--storage``/``--dask-scheduler``),
load the TOML, lock the output folder, run, write ``manifest.json`` last, print a
summary. Bad input is one line on stderr and exit status 2, a second run into a
folder in use too; Ctrl-C exit status 130.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import load_toml
from ..errors import ModelError, ParameterError

RunFn = Callable[..., Mapping[str, Any]]
LOCK_NAME = ".lock"


def _apply_overrides(cfg: dict[str, Any], storage: str | None, dask: str | None) -> str | None:
    """Put ``--storage`` into ``[optuna]``; take ``dask_scheduler`` out of ``[run]`` (the
    backend never changes a result, so the workflow does not see it)."""
    if storage is not None:
        opt = cfg.get("optuna")
        cfg["optuna"] = {**(opt if isinstance(opt, Mapping) else {}), "storage": storage}
    opt = cfg.get("optuna")
    if isinstance(opt, Mapping) and opt.get("storage"):
        from ..search.optuna_search import check_storage

        check_storage(opt["storage"])
    run_sec = cfg.get("run")
    if isinstance(run_sec, Mapping) and "dask_scheduler" in run_sec:
        run_sec = dict(run_sec)
        from_file = run_sec.pop("dask_scheduler") or None
        cfg["run"] = run_sec
        dask = dask or from_file
    return dask


def locked_run(out: Path, body: Callable[[], Mapping[str, Any]]) -> Mapping[str, Any]:
    """Run ``body()`` holding the lock of ``out``: temporaries of a killed run are
    removed and the old manifest deleted first (until the new one is written the
    folder is an incomplete run); ``manifest.json`` is written last. A folder locked by
    another run is a ParameterError, and that run is left untouched."""
    from filelock import FileLock, Timeout

    from .. import _io

    out.mkdir(parents=True, exist_ok=True)
    lock = FileLock(str(out / LOCK_NAME), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ParameterError(f"output folder {str(out)!r} is in use by another run "
                             f"(lock {out / LOCK_NAME}); wait for it or choose another --out"
                             ) from None
    try:
        _io.remove_temporaries(out)
        (out / _io.MANIFEST).unlink(missing_ok=True)
        _io.start_recording()
        res = body()
        _io.write_manifest(out)
        return res
    finally:
        lock.release()


def study_main(
    argv: Sequence[str] | None,
    *,
    name: str,
    description: str,
    default_config: str,
    default_out: str,
    run: RunFn,
    summary: Callable[[Mapping[str, Any]], str] | None = None,
) -> int:
    from ..parallel import use_dask

    p = argparse.ArgumentParser(prog=name, description=description)
    p.add_argument("--config", default=default_config, help="study TOML file")
    p.add_argument("--out", default=default_out, help="output folder")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    p.add_argument("--storage", default=None,
                   help="Optuna storage shared with `pegvib-opt search-worker`: an RDB URL "
                        "(sqlite:///f.db, postgresql://...) or a path ending in .journal "
                        "(overrides [optuna] storage)")
    p.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                   help="run grid chunks on this existing Dask cluster, e.g. "
                        "tcp://host:8786 (overrides [run] dask_scheduler)")
    args = p.parse_args(argv)
    out = Path(args.out)
    try:
        cfg = dict(load_toml(args.config))
        dask = _apply_overrides(cfg, args.storage, args.dask_scheduler)
        with use_dask(dask):
            res = locked_run(out, lambda: run(cfg, out, progress=not args.no_progress))
    except (ParameterError, ModelError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted; finished parts are kept, rerun to resume", file=sys.stderr)
        return 130
    if summary is not None:
        print(summary(res))
    wall = res.get("wall_time_s")
    print(f"wrote {args.out}" + (f" in {wall:.1f} s" if wall is not None else ""))
    return 0
