"""The ``pegvib-opt`` console script: one subcommand per job.

Each area of the library registers its subcommands in a private module
(``_cli_vibration``, ``_cli_impact``, ``_cli_engagement``). Every subcommand has
``--help``; single evaluations take ``--json``. Bad input is one line on stderr
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from .errors import ModelError, ParameterError

__all__ = ["main", "build_parser", "emit", "add_study_command"]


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

    def _run(args) -> int:
        import importlib

        mod, func = main.split(":")
        argv = ["--config", args.config, "--out", args.out]
        return getattr(importlib.import_module(mod), func)(
            argv + (["--no-progress"] if args.no_progress else []))

    p.set_defaults(func=_run)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__, _cli_engagement, _cli_impact, _cli_vibration

    parser = _Parser(
        prog="pegvib-opt",
        description="Vibration-assisted peg-in-hole assembly: impact model, sweep search, "
        "force-based engagement (after Liao, NJIT 1995).",
    )
    parser.add_argument("--version", action="version", version=f"pegvib-opt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for mod in (_cli_vibration, _cli_impact, _cli_engagement):
        mod.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (ParameterError, ModelError) as exc:
        print(f"pegvib-opt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pegvib-opt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
