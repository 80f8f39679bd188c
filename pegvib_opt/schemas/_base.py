"""Building blocks of the study schemas (private): strict field factories whose
description states the valid range, the section base class, and the translation of
a pydantic ``ValidationError`` into a one-line :class:`ParameterError` naming the
file, the key path, the value and the valid range.

Strict means: a number is never read from a string (``"4"``), an integer never
from a float (``1.5`` or ``2.0``), a boolean never from anything but ``true`` /
``false``; NaN and ±inf are refused everywhere.
"""

from __future__ import annotations

import math
import typing
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictFloat, StrictInt, StrictStr
from pydantic import ValidationError as _VE

from ..errors import ParameterError

SEED_LIMIT = 2**32

__all__ = ["Name", "Section", "num", "integer", "flag", "choice", "Real", "Int", "nums", "pair",
           "PairOf", "IntChoice", "seed", "format_validation_error", "raise_parameter_error", "SEED_LIMIT",
           "grid_axis"]


def _check_name(v: str) -> str:
    from .._validate import NAME_RULE, check_name

    try:
        return check_name("a table name", v)
    except ValueError:
        raise ValueError(f"table name {_short(v)} must match {NAME_RULE} (it becomes part of "
                         f"file names)") from None


Name = Annotated[StrictStr, AfterValidator(_check_name)]
"""The key of a named table (``[maps.<name>]``, ``[scenarios.<name>]``, ``[limits.<name>]``):
it becomes part of output file names, so it must match :data:`pegvib_opt._validate.NAME_RULE`."""


class Section(BaseModel):
    """A table of a study file: unknown keys are errors; defaults are validated too."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True,
                              frozen=True)


def _fmt(x: float) -> str:
    if isinstance(x, int) and not isinstance(x, bool) and abs(x) >= 10**6:
        if x == SEED_LIMIT:
            return "2**32"
        return f"{x:.0e}" if x % 10 ** int(math.log10(x)) == 0 else str(x)
    return f"{x:g}"


def range_text(kind: str, gt=None, ge=None, lt=None, le=None, unit: str = "") -> str:
    """``a number in (0, 1000] rad/s``, ``an integer >= 1``, ..."""
    lo = (f"({_fmt(gt)}" if gt is not None else f"[{_fmt(ge)}" if ge is not None else None)
    hi = (f"{_fmt(lt)})" if lt is not None else f"{_fmt(le)}]" if le is not None else None)
    u = f" {unit}" if unit else ""
    if lo and hi:
        return f"{kind} in {lo}, {hi}{u}"
    if lo:
        return f"{kind} {'>' if gt is not None else '>='} {_fmt(gt if gt is not None else ge)}{u}"
    if hi:
        return f"{kind} {'<' if lt is not None else '<='} {_fmt(lt if lt is not None else le)}{u}"
    return f"a finite {kind.split(' ', 1)[1]}{u}" if kind.startswith("a ") else kind + u


def Real(gt=None, ge=None, lt=None, le=None):  # noqa: N802 - a type factory
    """A strict finite float type with bounds (ints are accepted as floats)."""
    return Annotated[StrictFloat, Field(gt=gt, ge=ge, lt=lt, le=le, allow_inf_nan=False)]


def Int(ge=None, le=None, lt=None):  # noqa: N802 - a type factory
    """A strict integer type with bounds (floats and booleans are refused)."""
    return Annotated[StrictInt, Field(ge=ge, le=le, lt=lt)]


def IntChoice(*options: int):  # noqa: N802 - a type factory
    """A strict integer that must be one of ``options`` (``Literal[1, -1]`` would also take
    ``1.0`` and ``true``)."""

    def check(v: int) -> int:
        if v not in options:
            raise ValueError(f"must be one of {', '.join(map(str, options))} (got {v})")
        return v

    return Annotated[StrictInt, AfterValidator(check)]


def num(default: float, *, gt=None, ge=None, lt=None, le=None, unit: str = "") -> Any:
    """Field of a strict finite float with bounds (use with ``StrictFloat`` annotation)."""
    return Field(default, gt=gt, ge=ge, lt=lt, le=le, allow_inf_nan=False,
                 description=range_text("a number", gt, ge, lt, le, unit))


def integer(default: int, *, ge=None, le=None, lt=None, unit: str = "") -> Any:
    return Field(default, ge=ge, le=le, lt=lt,
                 description=range_text("an integer", None, ge, lt, le, unit))


def seed(default: int) -> Any:
    return integer(default, ge=0, lt=SEED_LIMIT)


def flag(default: bool) -> Any:
    return Field(default, description="true or false")


def choice(default: str, options: tuple[str, ...]) -> Any:
    return Field(default, description="one of " + ", ".join(repr(o) for o in options))


def nums(default: list, *, gt=None, ge=None, lt=None, le=None, unit: str = "",
         min_length: int = 1, max_length: int | None = None, kind: str = "numbers") -> Any:
    """Field of a list; the annotation carries the item bounds, this the description."""
    bounded = any(b is not None for b in (gt, ge, lt, le))
    item = range_text("x", gt, ge, lt, le, unit)[2:] if bounded else ""
    n = (f"exactly {min_length}" if max_length == min_length else
         f"{min_length} to {max_length}" if max_length else f"at least {min_length}")
    desc = f"a list of {n} {kind}" + (f" {item}" if item else "")
    return Field(default_factory=lambda: list(default), min_length=min_length,
                 max_length=max_length, description=desc)


def _check_pair(v: list[float]) -> list[float]:
    if not v[0] < v[1]:
        raise ValueError(f"must be [lo, hi] with lo < hi (got {v})")
    return v


def pair(default: list[float], *, gt=None, ge=None, lt=None, le=None, unit: str = "") -> Any:
    """Field of ``[lo, hi]`` with lo < hi (annotate with :data:`Pair`)."""
    item = range_text("x", gt, ge, lt, le, unit)
    item = "each " + item[2:] if item.startswith("x ") else "finite"
    return Field(default_factory=lambda: list(default), min_length=2, max_length=2,
                 description=f"[lo, hi] with lo < hi, {item}")


def PairOf(gt=None, ge=None, lt=None, le=None):  # noqa: N802 - a type factory
    return Annotated[list[Real(gt, ge, lt, le)], AfterValidator(_check_pair)]


# ---------------------------------------------------------------------------- errors
def _inner_model(ann: Any) -> tuple[type[BaseModel] | None, bool]:
    """The model class inside an annotation, and whether it sits in a dict (named tables)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann, False
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin is dict and len(args) == 2:
        m, _ = _inner_model(args[1])
        return m, m is not None
    for a in args:
        m, in_dict = _inner_model(a)
        if m is not None:
            return m, in_dict
    return None, False


def _walk(model: type[BaseModel], loc: tuple) -> tuple[str, str | None, list[str] | None]:
    """Clean key path (``maps.fig3_8.k[1]``), the description of the field reached
    and the allowed keys at the last model level."""
    parts: list[str] = []
    cls: type[BaseModel] | None = model
    want_key = False
    desc = None
    allowed = sorted(model.model_fields)
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
        elif want_key:  # a table name from the file: quoted unless it is a plain name
            plain = isinstance(p, str) and p.replace("_", "a").replace("-", "a").isalnum() \
                and p.isascii()
            parts.append(f".{p}" if plain else f"[{_short(p)}]")
            want_key = False
        elif cls is not None and p in cls.model_fields:
            allowed = sorted(cls.model_fields)
            f = cls.model_fields[p]
            desc = f.description
            parts.append(f".{p}")
            cls, want_key = _inner_model(f.annotation)
        elif cls is not None and not any(c in p for c in "[]-'") and p.isidentifier():
            allowed = sorted(cls.model_fields)
            parts.append(f".{p}")  # an unknown key
            cls = None
        # else: a union member tag such as "constrained-float": not part of the path
    return "".join(parts).lstrip("."), desc, allowed


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def format_validation_error(exc: _VE, model: type[BaseModel], source: str) -> str:
    """One line: ``<source>: <key path> = <value>: must be <range> [(+n more)]``."""
    errs = exc.errors(include_url=False)
    groups: dict[str, list] = {}
    for e in errs:
        path, desc, allowed = _walk(model, tuple(e["loc"]))
        groups.setdefault(path, []).append((e, desc, allowed))
    seen: dict[str, str] = {}
    for path, group in groups.items():
        # a check of our own (value_error) says more than "not a number" from a union member
        e, desc, allowed = next((g for g in group if g[0]["type"] == "value_error"), group[0])
        if e["type"] == "extra_forbidden":
            seen[path] = f"unknown key {path!r}; allowed: {', '.join(allowed or [])}"
        elif e["type"] in ("model_type", "dict_type") and path:
            seen[path] = f"{path} must be a table (got {_short(e['input'])})"
        elif e["type"] == "value_error":
            msg = e["msg"].removeprefix("Value error, ")
            if isinstance(e["input"], (dict, BaseModel)) or not path:
                seen[path] = f"[{path}]: {msg}" if path else msg
            else:
                seen[path] = f"{path} = {_short(e['input'])}: {msg}"
        elif desc is None:
            seen[path] = f"{path} = {_short(e['input'])}: {e['msg']}"
        else:
            seen[path] = f"{path} = {_short(e['input'])}: must be {desc}"
    msgs = list(seen.values())
    more = f" (and {len(msgs) - 1} more error(s))" if len(msgs) > 1 else ""
    return f"{source}: {msgs[0]}{more}"


def raise_parameter_error(exc: _VE, model: type[BaseModel], source: str) -> typing.NoReturn:
    raise ParameterError(format_validation_error(exc, model, source)) from None


def grid_axis(name: str, spec: Any, *, max_points: int = 100_000, allow_scalar: bool = True,
         decimals: int = 10):
    """A study file's grid axis: ``[start, stop, step]`` → inclusive grid rounded to
    ``decimals`` (no round-off drift); a scalar → one value when ``allow_scalar``.
    More than ``max_points`` points is a ParameterError naming ``name``."""
    import numpy as np

    from .. import _validate as _v

    if allow_scalar and isinstance(spec, (int, float)):
        return np.array([_v.finite(name, spec)])
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        what = "a number or [start, stop, step]" if allow_scalar else "[start, stop, step]"
        raise ParameterError(f"{name} must be {what} (got {spec!r})")
    start, stop, step = (_v.finite(f"{name}[{i}]", s) for i, s in enumerate(spec))
    _v.positive(f"{name} step", step)
    if stop < start:
        raise ParameterError(f"{name}: stop must be >= start (got {spec!r})")
    n = _v.grid_points(start, stop, step)
    if n > max_points:
        raise ParameterError(f"{name} has {n} points; must have <= {max_points}")
    return np.round(start + step * np.arange(n), decimals)
