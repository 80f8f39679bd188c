"""CLI subcommands for study files: ``check-config`` (validate without running) and
``init-config`` (write an editable copy of a packaged default file)."""

from __future__ import annotations

import shutil
from pathlib import Path

from ..errors import ParameterError

#: every study with a schema, as command-line names: one default file per study in
#: pegvib_opt/configs/ (read from the folder, so the help needs no schema library;
#: tests/test_cli_imports.py checks that these are pegvib_opt.schemas.STUDIES)
_STUDIES = tuple(sorted(p.stem.replace("_", "-")
                        for p in (Path(__file__).resolve().parents[1] / "configs").glob("*.toml")))


def _cmd_check(args) -> int:
    from ..config import load_toml
    from ..schemas import apply_overrides, infer_study, study_name

    table = load_toml(args.file)
    study = study_name(args.study) if args.study else infer_study(args.file, table)
    cfg = apply_overrides(study, table, args.overrides, source=args.file)
    import importlib

    from ..workflows._entry import preflight, study_check

    module = importlib.import_module(f"pegvib_opt.workflows.{study}")
    preflight(study, cfg, check=study_check(module))  # every check the run makes first
    print(f"{args.file}: valid {study.replace('_', '-')} study file")
    return 0


def _cmd_init(args) -> int:
    from ..schemas import packaged_config, study_name

    study = study_name(args.study)
    dest = Path(args.path if args.path is not None else f"{study}.toml")
    if dest.is_dir():
        dest = dest / f"{study}.toml"
    if dest.exists() and not args.force:
        raise ParameterError(f"{str(dest)!r} exists; use --force to overwrite it")
    if not dest.parent.is_dir():
        raise ParameterError(f"folder {str(dest.parent)!r} of {str(dest)!r} does not exist")
    try:
        shutil.copyfile(packaged_config(study), dest)
    except OSError as exc:
        raise ParameterError(f"cannot write {str(dest)!r}: {exc.strerror}") from None
    print(f"wrote {dest} (the {study.replace('_', '-')} defaults; edit it and run "
          f"with --config {dest})")
    return 0


def register(sub) -> None:
    from ._common import add_set_option

    p = sub.add_parser("check-config", help="validate a study file without running it",
                       description="Validate a study TOML file (every section, every key, "
                                   "types, ranges, work budgets, the storage, the Dask "
                                   "scheduler's address and reachability, files it names) "
                                   "without running the study: the checks the run makes "
                                   "before its work.")
    p.add_argument("file", metavar="FILE", help="study TOML file")
    p.add_argument("--study", choices=_STUDIES + ("frequency_ratio",), default=None,
                   help="which study the file is for (default: from the file name, else "
                        "from its sections)")
    add_set_option(p)
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser("init-config", help="write an editable copy of a default study file",
                       description="Write the packaged default study file to PATH.")
    p.add_argument("study", metavar="STUDY", choices=_STUDIES + ("frequency_ratio",),
                   help=f"one of {', '.join(_STUDIES)}")
    p.add_argument("path", metavar="PATH", nargs="?", default=None,
                   help="file or folder to write (default: ./<study>.toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=_cmd_init)
