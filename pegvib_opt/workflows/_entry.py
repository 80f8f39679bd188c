"""The one command-line entry shared by every study (private).

``studies/<name>.py`` and ``pegvib-opt study-<name>`` both end here: parse
``--config``/``--out``/``--set``/``--no-progress``; validate the whole study file
through its schema (with the overrides) and check that the output folder can be
written, both before any work; write ``effective_config.toml`` beside the results;
run; print a summary. Bad input is one line on stderr and exit status 2, Ctrl-C
exit status 130.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import check_output_dir, load_toml
from ..errors import ModelError, ParameterError

RunFn = Callable[..., Mapping[str, Any]]


def _write_text(path: Path, text: str) -> None:
    """Atomic when the integrity helper's writer exists, else a plain write."""
    try:
        from .. import _io  # type: ignore[attr-defined]
    except ImportError:
        _io = None
    writer = None
    if _io is not None:
        writer = getattr(_io, "write_text", None) or getattr(_io, "atomic_write_text", None)
    if writer is None:
        path.write_text(text, encoding="utf-8")
        return
    writer(path, text)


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
    _write_text(out_dir / "effective_config.toml", effective_config_toml(study, cfg,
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
    from ..cli._common import Parser, add_set_option

    p = Parser(prog=name, description=description)
    p.add_argument("--config", default=None,
                   help="study TOML file (default: the packaged file; `pegvib-opt init-config` "
                        "writes an editable copy)")
    p.add_argument("--out", default=default_out, help="output folder")
    add_set_option(p)
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:  # a one-line usage error returns 2; --help/--version exit
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    try:
        cfg, out = prepare(name, args.config, args.overrides, args.out)
        res = run(cfg, out, progress=not args.no_progress)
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
