"""Shared pieces of the command line (private): the one-line-error parser, the
printer of single evaluations and the registration of a study command."""

from __future__ import annotations

import argparse
import json
from typing import Any

__all__ = ["Parser", "emit", "add_study_command"]


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def emit(result: dict[str, Any], as_json: bool) -> None:
    """Print a single evaluation as JSON or as aligned ``key: value`` lines."""
    if as_json:
        print(json.dumps(result, indent=2, default=float))
        return
    width = max((len(k) for k in result), default=0)
    for k, v in result.items():
        if isinstance(v, float):
            v = f"{v:.6g}"
        print(f"{k:<{width}}  {v}")


def add_study_command(sub, name: str, *, help: str, main: str, default_config: str,
                      default_out: str) -> None:
    """Register ``pegvib-opt <name>`` running a study's ``main(argv)`` (given as
    ``"module:function"``, imported only when the command runs) with
    ``--config``/``--out``/``--no-progress``."""
    p = sub.add_parser(name, help=help, description=help)
    p.add_argument("--config", default=default_config, help="study TOML file")
    p.add_argument("--out", default=default_out, help="output folder")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    p.add_argument("--storage", default=None,
                   help="Optuna storage (RDB URL or a path ending in .journal), for studies "
                        "with Optuna searches")
    p.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                   help="run grid chunks on this existing Dask cluster (tcp://host:8786)")

    def _run(args) -> int:
        import importlib

        mod, func = main.split(":")
        argv = ["--config", args.config, "--out", args.out]
        for opt in ("storage", "dask_scheduler"):
            if getattr(args, opt, None) is not None:
                argv += [f"--{opt.replace('_', '-')}", getattr(args, opt)]
        return getattr(importlib.import_module(mod), func)(
            argv + (["--no-progress"] if args.no_progress else []))

    p.set_defaults(func=_run)
