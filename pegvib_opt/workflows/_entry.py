"""The one command-line entry shared by every study (private).

``studies/<name>.py`` and ``pegvib-opt study-<name>`` both end here (and
:func:`pegvib_opt.run_study`, through :func:`execute`): parse
``--config``/``--out``/``--set``/``--no-progress``/``--quiet``/``--verbose`` (and
``--storage``, ``--dask-scheduler``); validate the whole study file through its schema (with the
overrides) and check that the output folder can be written, both before any work;
lock the folder (one run at a time: a second one is a one-line error, exit status 2,
and the first is untouched); write ``effective_config.toml`` beside the results;
run; write ``manifest.json`` last; print a summary. Bad input is one line on stderr
and exit status 2, Ctrl-C exit status 130.
"""

from __future__ import annotations

import json
import os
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


def preflight(study: str, cfg: Mapping[str, Any], *, dask: str | None = None,
              check: Callable[[Mapping[str, Any]], Any] | None = None) -> None:
    """Every check the run makes before its work, without doing any: the schema (already
    applied to ``cfg``), the storage URL or journal path, the Dask scheduler (address and
    reachability, :data:`pegvib_opt.runs.parallel.DASK_CONNECT_TIMEOUT_S`), and the study's own
    settings builders (cross-key ranges, robot parameters, waypoint files): those of the
    schema module, or ``check`` — the workflow module's ``check_config`` (see
    :func:`study_check`). ``check-config`` and the study commands both call it, so they
    never disagree."""
    from ..runs.parallel import check_scheduler
    from ..schemas import study_name, study_settings

    study = study_name(study)
    cfg = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in cfg.items()}
    address = dask or _take_dask(cfg)
    if address:
        check_scheduler(address)
    s = study_settings(study, cfg)  # the typed settings its workflow reads (no work, no files)
    if study == "frequency_ratio":
        s.optuna_plan()
    elif study == "strategies" and "waypoints" in s.families:
        s.waypoints(s.main_ratio)
    if check is not None:
        check(cfg)


def study_check(module: Any) -> Callable[[Mapping[str, Any]], Any] | None:
    """The ``check_config(cfg)`` a workflow module offers (builds its settings, no work)."""
    return getattr(module, "check_config", None)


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
        _io.start_recording(out)
        res = body()
        _io.write_manifest(out)
        return res
    finally:
        _io.stop_recording()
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
    from ..runs.optuna_storage import redact, redact_tree

    _io.write_text(_io.output_path(out_dir, "effective_config", ".toml"),  # passwords: ***
                   effective_config_toml(study, redact_tree(cfg), header=redact(header)))
    return cfg, out_dir


def execute(name: str, run: RunFn, *, config: str | Path | None = None,
            overrides: Sequence[str] = (), out: str | Path, progress: bool = True,
            dask_scheduler: str | None = None) -> Mapping[str, Any]:
    """One study run as the command line makes it, raising instead of exiting: validate
    the study file with its overrides, the Dask address and the output folder (before
    any work); take the folder's lock; write ``effective_config.toml``; run inside the
    study's one progress display (:func:`pegvib_opt.runs.log.study_progress`); write
    ``manifest.json`` last. Bad input is a ParameterError (or ModelError)."""
    from ..runs.log import study_progress
    from ..runs.parallel import use_dask
    from ..schemas import apply_overrides, packaged_config, study_name

    sets = list(overrides)
    config = None if config is None else str(config)
    study = study_name(name)  # validate everything before taking the folder
    path = Path(config) if config is not None else packaged_config(study)
    cfg0 = apply_overrides(study, load_toml(path), sets, source=str(path))
    preflight(study, cfg0, dask=dask_scheduler,  # what check-config checks too
              check=study_check(sys.modules.get(getattr(run, "__module__", ""))))
    out = check_output_dir(out)

    def body():
        cfg, _ = prepare(name, config, sets, out)
        dask = dask_scheduler or _take_dask(cfg)
        with use_dask(dask), study_progress(name, show=progress):
            return run(cfg, out, progress=progress)

    with use_dask(dask_scheduler):  # checks the address before any work
        pass
    return locked_run(out, body)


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
    from ..runs.log import configure_logging

    p = Parser(prog=name, description=description)
    add_study_options(p, default_out=default_out, command=name)
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:  # a one-line usage error returns 2; --help/--version exit
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    from ..runs.parallel import guard_workers

    guard_workers()  # a SIGKILL of this process takes its worker processes with it
    configure_logging(quiet=args.quiet, verbose=args.verbose)
    sets = list(args.overrides)
    if getattr(args, "storage", None) is not None:
        sets.append(f"optuna.storage={json.dumps(args.storage)}")
    try:
        res = execute(name, run, config=args.config, overrides=sets, out=args.out,
                      progress=not (args.no_progress or args.quiet),
                      dask_scheduler=getattr(args, "dask_scheduler", None))
    except (ParameterError, ModelError) as exc:
        from ..runs.optuna_storage import redact

        print(f"{name}: error: {redact(str(exc))}", file=sys.stderr)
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


#: study -> (command name, workflow module, default output folder)
COMMANDS = {
    "impact": ("study-impact", "impact", "results/impact"),
    "placement": ("optimise-placement", "placement", "results/placement"),
    "frequency_ratio": ("study-frequency-ratio", "frequency_ratio", "results/frequency_ratio"),
    "engagement": ("study-engagement", "engagement", "results/engagement"),
    "strategies": ("study-strategies", "strategies", "results/strategies"),
    "codesign": ("study-codesign", "codesign", "results/codesign"),
}


def _toml_inline(key: Any, value: Any) -> str:
    """``value`` as one inline TOML value (lists on one line; tomli_w writes arrays over
    several lines, which ``--set`` refuses)."""
    import tomli_w

    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_inline(key, v) for v in value) + "]"
    if isinstance(value, dict):
        raise ParameterError(f"override {key} must be one value, not a table (got {value!r})")
    try:
        text = tomli_w.dumps({"v": value}).strip()
    except (TypeError, ValueError):
        raise ParameterError(f"override {key} must be a TOML value: a number, string, "
                             f"boolean or list of them (got {value!r})") from None
    return text[4:]


def _override_text(key: Any, value: Any) -> str:
    """``section.key=value`` with ``value`` written as TOML (a string too: ``"name"``)."""
    return f"{key}={_toml_inline(key, value)}"


def run_study(name: str, config: str | Path | None = None,
              overrides: Mapping[str, Any] | Sequence[str] = (), out: str | Path | None = None,
              *, progress: bool = False, dask_scheduler: str | None = None):
    """Run the study ``name`` as ``pegvib-opt <its command>`` would and return its
    folder read back (:func:`pegvib_opt.load_results`).

    ``name``: ``"impact"``, ``"placement"``, ``"frequency-ratio"``, ``"engagement"``,
    ``"strategies"`` or ``"codesign"`` (the command names are accepted too).
    ``config``: a study TOML file (default: the packaged one). ``overrides``: like
    ``--set``, either strings ``"section.key=value"`` or a mapping ``{"section.key":
    value}`` with Python values (written as TOML). ``out``: the output folder
    (default: ``results/<study>`` below the current folder, as on the command line).
    The same checks before any work, the same lock, ``effective_config.toml`` and
    ``manifest.json`` as the command line; bad input is a ParameterError (a model
    that cannot be evaluated a ModelError), never an exit. ``progress``: the one
    progress display when stderr is a terminal; the section lines go to the
    ``"pegvib_opt"`` logger (shown once :func:`pegvib_opt.configure_logging` is
    called)."""
    import importlib

    from ..runs.results import load_results
    from ..schemas import study_name

    if not isinstance(name, str):
        raise ParameterError(f"study must be a study name such as 'impact' (got {name!r})")
    study = study_name(name)
    command, module, default_out = COMMANDS[study]
    if config is not None and not isinstance(config, (str, os.PathLike)):
        raise ParameterError(f"config must be the path of a study TOML file, or None for the "
                             f"packaged one (got {type(config).__name__}); give single keys "
                             f"as overrides")
    if isinstance(overrides, Mapping):
        sets = [_override_text(k, v) for k, v in overrides.items()]
    elif isinstance(overrides, str):
        raise ParameterError(f"overrides must be a list of 'section.key=value' strings or a "
                             f"mapping (got the string {overrides!r})")
    else:
        sets = list(overrides)
        for v in sets:
            if not isinstance(v, str):
                raise ParameterError(f"each override must be a 'section.key=value' string "
                                     f"(got {v!r})")
    target = Path(default_out if out is None else out)
    run = importlib.import_module(f"{__package__}.{module}").run
    execute(command, run, config=config, overrides=sets, out=target, progress=bool(progress),
            dask_scheduler=dask_scheduler)
    return load_results(target)
