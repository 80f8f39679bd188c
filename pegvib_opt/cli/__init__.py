"""The ``pegvib-opt`` console script: one subcommand per job.

Each chapter registers its subcommands in a module of this package
(:mod:`.search`, :mod:`.impact`, :mod:`.engagement`); the shared parser helpers
are in :mod:`._common`, which imports none of them, so there is no import loop.
Every subcommand has ``--help`` (with every default); single evaluations take
``--json`` (strict JSON). Bad input, a repeated option or a request over a stated
work budget is one line on stderr and exit status 2, never a traceback.
``check-config`` / ``init-config`` (:mod:`.configs`) handle study files.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..errors import ModelError, ParameterError
from ._common import Parser, add_study_command, emit

__all__ = ["main", "build_parser", "emit", "add_study_command"]


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__
    from . import (
        codesign,
        configs,
        engagement,
        export,
        impact,
        report,
        search,
        strategies,
        warmup,
        worker,
    )

    parser = Parser(
        prog="pegvib-opt",
        description="Vibration-assisted peg-in-hole assembly: impact model, sweep search, "
        "force-based engagement (after Liao, NJIT 1995).",
    )
    parser.add_argument("--version", action="version", version=f"pegvib-opt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for mod in (search, impact, engagement, report, configs, codesign, strategies, export,
                worker, warmup):
        mod.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a one-line usage error returns 2; --help/--version exit
        if exc.code in (0, None):
            raise
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    # the process's own command line (the console script, python -m pegvib_opt.cli), not
    # a call from other code: a one-shot command may then pick its kernels' form
    args.own_process = argv is None
    from ..runs.log import configure_logging

    # the "pegvib_opt" log on stderr for every command (e.g. a kernel compiled once);
    # a study command sets it again from its --quiet/--verbose
    configure_logging(quiet=getattr(args, "quiet", False), verbose=getattr(args, "verbose", False))
    try:
        return int(args.func(args) or 0)
    except (ParameterError, ModelError) as exc:
        from ..runs.optuna_storage import redact

        print(f"pegvib-opt {args.command}: error: {redact(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path given on the command line cannot be read or written
        if isinstance(exc, BrokenPipeError):  # output piped into e.g. `head`
            sys.stderr.close()
            return 0
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"pegvib-opt {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pegvib-opt {args.command}: interrupted", file=sys.stderr)
        return 130
