"""The one argument parser of every command (private): errors are one line on stderr
with exit status 2, ``--help`` shows every default, a single-valued option given twice
is an error; and the options every study takes. Used by :mod:`pegvib_opt.cli` and by
the study entry points (:mod:`pegvib_opt.workflows._entry`) alike, so neither imports
the other for it."""

from __future__ import annotations

import argparse

__all__ = ["SEED_LIMIT", "DASK_COMMANDS", "PATH_FAMILIES", "STORAGE_COMMANDS", "Parser", "add_set_option",
           "add_study_options", "add_log_options"]

SEED_LIMIT = 2**32


class _StoreOnce(argparse._StoreAction):
    """``store`` that refuses a second occurrence of the same option."""

    def __call__(self, parser, namespace, values, option_string=None):
        seen = namespace.__dict__.setdefault("_given_once", set())
        if self.dest in seen:
            parser.error(f"argument {option_string}: given more than once")
        seen.add(self.dest)
        setattr(namespace, self.dest, values)


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows ``(default: …)`` for every option that has a default other than None/False."""

    def _get_help_string(self, action):
        h = action.help or ""
        b = getattr(action.type, "bounds", None)
        if b and b["lo"] is not None and "%(" not in h:
            lb, rb = "(" if b["lo_open"] else "[", ")" if b["hi_open"] else "]"
            hi = "2**32" if b["hi"] == SEED_LIMIT else f"{b['hi']:g}"
            h += f"; valid {lb}{b['lo']:g}, {hi}{rb}" + (f" {b['unit']}" if b.get("unit") else "")
        d = action.default
        if d is None or d is False or d is argparse.SUPPRESS or d == [] or "default" in h:
            return h
        return h + " (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line on stderr and exit status 2,
    whose ``--help`` shows every default, and where a single-valued option given
    twice is an error."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)
        self.register("action", "store", _StoreOnce)

    def error(self, message: str) -> None:  # one line, exit 2, no password of a URL
        from .runs.optuna_storage import redact

        self.exit(2, f"{self.prog}: error: {redact(' '.join(message.split()))}\n")


def add_set_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   dest="overrides",
                   help="override one key of the study file, e.g. --set sweep.t_max_s=30 "
                        "(value read as TOML, typed through the schema; repeatable, a key "
                        "at most once)")


PATH_FAMILIES = ("lissajous", "spiral", "raster", "waypoints")
"""The search-path families the command line offers (the keys of
:data:`pegvib_opt.paths.FAMILIES`, kept here so building the parser imports no numpy;
``tests/test_cli_edges.py`` checks the two agree)."""
STORAGE_COMMANDS = frozenset({"study-frequency-ratio", "study-strategies", "study-codesign"})
"""The study commands with an Optuna storage (``[optuna] storage``): only they offer
``--storage``."""
DASK_COMMANDS = frozenset({"study-frequency-ratio", "study-engagement", "study-codesign"})
"""The study commands whose grids or Monte Carlo chunks can run on a Dask cluster: only
they offer ``--dask-scheduler``."""


def add_study_options(p: argparse.ArgumentParser, *, default_out: str,
                      command: str | None = None) -> None:
    """The options every study command takes, the same on ``pegvib-opt study-*`` and on
    ``python studies/<name>.py``: ``--config``, ``--out``, ``--set``,
    ``--no-progress``, ``--quiet``/``--verbose``; ``--storage`` and
    ``--dask-scheduler`` only where the study ``command`` can use them
    (:data:`STORAGE_COMMANDS`, :data:`DASK_COMMANDS`; ``command=None``: both)."""
    p.add_argument("--config", default=None,
                   help="study TOML file (default: the packaged file; `pegvib-opt init-config` "
                        "writes an editable copy)")
    p.add_argument("--out", default=default_out, help="output folder")
    add_set_option(p)
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_log_options(p)
    if command is None or command in STORAGE_COMMANDS:
        p.add_argument("--storage", default=None,
                       help="Optuna storage shared with `pegvib-opt search-worker`: an RDB URL "
                            "(sqlite:///f.db, postgresql://...) or a path ending in .journal "
                            "(same as --set optuna.storage=...)")
    if command is None or command in DASK_COMMANDS:
        p.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                       help="run grid chunks on this existing Dask cluster, e.g. "
                            "tcp://host:8786 (overrides [run] dask_scheduler)")


def add_log_options(p: argparse.ArgumentParser) -> None:
    """``--quiet`` / ``--verbose`` (exclusive): how much of the ``pegvib_opt`` log reaches
    stderr (see :func:`pegvib_opt.runs.log.configure_logging`)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true",
                   help="warnings and errors only on stderr (no progress bar, no section lines)")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="also a line when each section starts and for each piece of work "
                        "inside it (grid chunks, Optuna studies) with its time")
