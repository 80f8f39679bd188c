"""The one command-line entry shared by every study (private).

``studies/<name>.py`` and ``pegvib-opt study-<name>`` both end here: parse
``--config``/``--out``/``--set``/``--no-progress`` (and ``--storage``,
``--dask-scheduler``); validate the whole study file through its schema (with the
overrides) and check that the output folder can be written, both before any work;
lock the folder (one run at a time: a second one is a one-line error, exit status 2,
and the first is untouched); write ``effective_config.toml`` beside the results;
run; write ``manifest.json`` last; print a summary. Bad input is one line on stderr
and exit status 2, Ctrl-C exit status 130.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import load_toml
from ..errors import ModelError, ParameterError
from ..runs import _io
from ..runs._io import check_output_dir

RunFn = Callable[..., Mapping[str, Any]]
LOCK_NAME = ".lock"


def _take_dask(cfg: dict[str, Any]) -> str | None:
    """Take ``[run] dask_scheduler`` out of the configuration (the backend never changes
    a result, so the workflow does not see it); check ``[optuna] storage``."""
    opt = cfg.get("optuna")
    if isinstance(opt, Mapping) and opt.get("storage"):
        from ..search.optuna_search import check_storage

        check_storage(opt["storage"])
    run_sec = cfg.get("run")
    if isinstance(run_sec, Mapping) and "dask_scheduler" in run_sec:
        run_sec = dict(run_sec)
        address = run_sec.pop("dask_scheduler") or None
        cfg["run"] = run_sec
        return address
    return None


def locked_run(out: Path, body: Callable[[], Mapping[str, Any]]) -> Mapping[str, Any]:
    """Run ``body()`` holding the lock of ``out``: temporaries of a killed run are
    removed and the old manifest deleted first (until the new one is written the
    folder is an incomplete run); ``manifest.json`` is written last. A folder locked by
    another run is a ParameterError, and that run is left untouched."""
    from filelock import FileLock, Timeout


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


def prepare(name: str, config: str | None, overrides: Sequence[str], out: str | Path
            ) -> tuple[dict[str, Any], Path]:
    """Validate the study file with its overrides and the output folder (no work yet);
    write ``effective_config.toml``; return the complete configuration and the folder."""
    from ..schemas import apply_overrides, effective_config_toml, packaged_config, study_name

    study = study_name(name)
    path = Path(config) if config is not None else packaged_config(study)
    cfg = apply_overrides(study, load_toml(path), overrides, source=str(path))
    out_dir = check_output_dir(out)
    header = (f"Effective configuration of {name}: {path}"
              + "".join(f"\n  --set {s}" for s in overrides)
              + "\nEvery key, defaults filled in; rerun with --config on this file.")
    _io.write_text(out_dir / "effective_config.toml", effective_config_toml(study, cfg,
                                                                          header=header))
    return cfg, out_dir


def study_main(
    argv: Sequence[str] | None,
    *,
    name: str,
    description: str,
    default_config: str | None = None,
    default_out: str,
    run: RunFn,
    summary: Callable[[Mapping[str, Any]], str] | None = None,
) -> int:
    """``default_config`` is ignored (kept for compatibility): the default is the study
    file shipped inside the package, so the command works from any folder."""
    from .._args import Parser, add_study_options

    p = Parser(prog=name, description=description)
    add_study_options(p, default_out=default_out)
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:  # a one-line usage error returns 2; --help/--version exit
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    from ..runs.parallel import use_dask

    sets = list(args.overrides)
    if args.storage is not None:
        sets.append(f"optuna.storage={json.dumps(args.storage)}")
    try:
        from ..schemas import apply_overrides, packaged_config, study_name

        study = study_name(name)  # validate everything before taking the folder
        path = Path(args.config) if args.config is not None else packaged_config(study)
        _take_dask(apply_overrides(study, load_toml(path), sets, source=str(path)))
        out = check_output_dir(args.out)

        def body():
            cfg, _ = prepare(name, args.config, sets, out)
            dask = args.dask_scheduler or _take_dask(cfg)
            with use_dask(dask):
                return run(cfg, out, progress=not args.no_progress)

        with use_dask(args.dask_scheduler):  # checks the address before any work
            pass
        res = locked_run(out, body)
    except (ParameterError, ModelError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. the disk filled up or the folder vanished mid-run
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{name}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted; finished parts are kept, rerun to resume", file=sys.stderr)
        return 130
    if summary is not None:
        print(summary(res))
    wall = res.get("wall_time_s")
    print(f"wrote {args.out}" + (f" in {wall:.1f} s" if wall is not None else ""))
    return 0
