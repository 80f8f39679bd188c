"""Shared pieces of the command line (private): the one-line-error parser (help shows
defaults; a single-valued option given twice is an error), option types that go
through :mod:`pegvib_opt._validate`, the strict-JSON printer of single evaluations
and the registration of a study command."""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Mapping
from typing import Any

from .._args import SEED_LIMIT, Parser, add_set_option, add_study_options
from ..errors import ParameterError

__all__ = ["Parser", "emit", "add_study_command", "real", "integer", "seed", "strict_json",
           "add_set_option"]

# ---------------------------------------------------------------------------- option types
def _argtype(fn: Callable[[str], Any], name: str, **bounds: Any) -> Callable[[str], Any]:
    """Wrap a ``_validate`` check as an argparse type; ``bounds`` (kind, lo, hi, lo_open,
    hi_open) are kept on the function so tests and the fuzzer can find every range."""

    def conv(text: str) -> Any:
        try:
            return fn(text)
        except ParameterError as exc:
            # "argument --x: must be ..." when the name is the option's; else keep the words
            msg = str(exc).removeprefix(f"{name} ") if name.isidentifier() or " " not in name \
                else str(exc)
            raise argparse.ArgumentTypeError(msg) from None

    conv.__name__ = name  # argparse names the type in "invalid <name> value"
    conv.bounds = bounds  # type: ignore[attr-defined]
    return conv


def _number(name: str, text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ParameterError(f"{name} must be a real number (got {text!r})") from None
    from .. import _validate as _v  # numpy: imported when an option is given, not for --help

    return _v.finite(name, x)


def real(name: str, lo: float | None = None, hi: float | None = None, *,
         lo_open: bool = False, hi_open: bool = False, unit: str = ""):
    """Option type: a finite float, optionally in a range (through ``_validate``)."""

    def fn(text: str) -> float:
        x = _number(name, text)
        if lo is None and hi is None:
            return x
        from .. import _validate as _v

        return _v.in_range(name, x, -math.inf if lo is None else lo,
                           math.inf if hi is None else hi, lo_open=lo_open, hi_open=hi_open,
                           unit=unit)

    return _argtype(fn, name, kind="real", lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                    unit=unit)


def integer(name: str, lo: int, hi: int, *, hi_open: bool = False):
    """Option type: an integer in [lo, hi] (or [lo, hi)); ``1.5`` and ``1e3`` are refused."""
    rb = ")" if hi_open else "]"
    hi_text = "2**32" if hi == SEED_LIMIT else f"{hi}"

    def fn(text: str) -> int:
        try:
            n = int(text.strip(), 10)
        except ValueError:
            raise ParameterError(f"{name} must be an integer in [{lo}, {hi_text}{rb} "
                                 f"(got {text!r})") from None
        if n < lo or (n >= hi if hi_open else n > hi):
            raise ParameterError(f"{name} must be an integer in [{lo}, {hi_text}{rb} (got {n})")
        return n

    return _argtype(fn, name, kind="int", lo=lo, hi=hi, lo_open=False, hi_open=hi_open)


def seed(name: str = "seed"):
    """Option type: a seed, an integer in [0, 2**32)."""
    return integer(name, 0, SEED_LIMIT, hi_open=True)


def refuse_budget(what: str, estimate: float, budget: float, hint: str) -> None:
    """Refuse a request whose work would exceed a stated budget (before any work)."""
    if estimate > budget:
        raise ParameterError(f"{what}: about {estimate:.3g}; the work budget is {budget:.3g} "
                             f"({hint})")


# ---------------------------------------------------------------------------- output
def strict_json(value: Any, reasons: Mapping[str, str] | None = None,
                _key: str | None = None) -> Any:
    """``value`` with numpy scalars made plain and every NaN/±inf replaced by ``None``;
    a dict gains ``<key>_reason`` next to each such key (from ``reasons``, else a
    generic reason), so the output is strict JSON that says why a value is missing."""
    reasons = reasons or {}
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            sv = strict_json(v, reasons, k)
            out[k] = sv
            if sv is None and _nonfinite(v):
                out[f"{k}_reason"] = reasons.get(k, _generic_reason(v))
        return out
    if isinstance(value, (list, tuple)):
        return [strict_json(v, reasons) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        try:
            value = value.item()
        except (ValueError, TypeError):
            return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _nonfinite(v: Any) -> bool:
    try:
        return isinstance(float(v), float) and not math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _generic_reason(v: Any) -> str:
    x = float(v)
    if math.isnan(x):
        return "undefined (no value: the event did not happen)"
    return "unbounded (+inf)" if x > 0 else "unbounded (-inf)"


def emit(result: dict[str, Any], as_json: bool, reasons: Mapping[str, str] | None = None
         ) -> None:
    """Print a single evaluation as strict JSON (``allow_nan=False``; missing values are
    ``null`` with a ``<key>_reason`` field) or as aligned ``key: value`` lines."""
    clean = strict_json(result, reasons)
    if as_json:
        print(json.dumps(clean, indent=2, allow_nan=False))
        return
    width = max((len(k) for k in clean), default=0)
    for k, v in clean.items():
        if isinstance(v, float):
            v = f"{v:.6g}"
        elif v is None:
            v = "null"
        print(f"{k:<{width}}  {v}")


# ---------------------------------------------------------------------------- study commands
def study_argv(args) -> list[str]:
    """The study entry point's argv from a study subcommand's parsed options (those of
    :func:`add_study_options`)."""
    argv = ["--out", args.out]
    if args.config is not None:
        argv += ["--config", args.config]
    for s in args.overrides:
        argv += ["--set", s]
    for opt in ("storage", "dask_scheduler"):
        if getattr(args, opt, None) is not None:
            argv += [f"--{opt.replace('_', '-')}", getattr(args, opt)]
    for flag in ("no_progress", "quiet", "verbose"):
        if getattr(args, flag, False):
            argv.append(f"--{flag.replace('_', '-')}")
    return argv


def add_study_command(sub, name: str, *, help: str, main: str, default_config: str | None = None,
                      default_out: str) -> None:
    """Register ``pegvib-opt <name>`` running a study's ``main(argv)`` (given as
    ``"module:function"``, imported only when the command runs) with
    ``--config``/``--out``/``--set``/``--no-progress``/``--quiet``/``--verbose``. The
    default ``--config`` is the study file shipped inside the package
    (``default_config`` is ignored and kept for compatibility), so the command works
    from any folder."""
    p = sub.add_parser(name, help=help, description=help)
    add_study_options(p, default_out=default_out, command=name)

    def _run(args) -> int:
        import importlib

        mod, func = main.split(":")
        return getattr(importlib.import_module(mod), func)(study_argv(args))

    p.set_defaults(func=_run)
