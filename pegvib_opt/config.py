"""Reading a study file: TOML loading and ``--set`` (the defaults ship in
``pegvib_opt/configs/``).

A study file is a small TOML document a user can copy and edit. What it means — every
key, its default and range, and the typed settings object a workflow uses — is its
schema's job (:mod:`pegvib_opt.schemas`); this module only turns a file into a dict,
with one clear error for a missing or malformed file (:func:`load_toml`), and applies
``--set section.key=value`` overrides to such a dict (:func:`apply_sets`; each value
one TOML value, :func:`parse_value`). The schema then types the result
(:func:`pegvib_opt.schemas.apply_overrides` validates before and after).
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_toml", "parse_value", "apply_sets"]

#: names that lived here before issue 18 -> their new home (imported on first use, with
#: a DeprecationWarning, for one release)
_MOVED = {"axis": ("pegvib_opt.schemas._base", "grid_axis"),
          "check_output_dir": ("pegvib_opt.runs._io", "check_output_dir")}


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML study file; a missing or malformed file is a ParameterError."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"config file {str(p)!r} is a folder, not a file")
    if not p.is_file():
        raise ParameterError(f"config file {str(p)!r} does not exist")
    if p.stat().st_size > 16 << 20:
        raise ParameterError(f"config file {str(p)!r} is larger than 16 MiB; a study file "
                             f"must be at most that")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        msg = " ".join(str(exc).split()) if isinstance(exc, tomllib.TOMLDecodeError) \
            else f"not UTF-8 text at byte {exc.start}"
        raise ParameterError(f"config file {str(p)!r} is not valid TOML: {msg}") from None
    except (RecursionError, MemoryError):
        raise ParameterError(f"config file {str(p)!r} is nested too deeply (or too large) to "
                             f"be a study file") from None
    except OSError as exc:
        raise ParameterError(f"config file {str(p)!r} cannot be read: {exc.strerror}") from None


def parse_value(text: str, key: str = "value") -> Any:
    """Exactly one TOML value (``4``, ``4.0``, ``true``, ``[1, 2]``, ``"x"``); a bare word
    (letters, digits, ``_ - . / : @ +``) is a string. Anything else — a newline or other
    control character, a second key after the value, a value TOML cannot read — is refused
    (a value after a newline used to be dropped without a word)."""
    import re

    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise ParameterError(f"--set {key}: the value must be one TOML value on one line "
                             f"(it contains a newline or control character)")
    if len(text) > 10_000:
        raise ParameterError(f"--set {key}: the value is longer than 10000 characters")
    try:
        doc = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        if re.fullmatch(r"[A-Za-z0-9_./:@+\-]+", text):
            return text
        raise ParameterError(f"--set {key}: {text[:60]!r} is not one TOML value (quote a "
                             f"string: {key}=\"...\")") from None
    except RecursionError:
        raise ParameterError(f"--set {key}: the value is nested too deeply") from None
    if set(doc) != {"v"}:
        raise ParameterError(f"--set {key}: {text[:60]!r} is more than one TOML value")
    return doc["v"]


def apply_sets(config: Mapping[str, Any], sets: Sequence[str]) -> dict[str, Any]:
    """``config`` (a parsed study file, not changed) with ``--set section.key=value``
    overrides applied, in order; missing tables are created. A malformed item, a key
    given twice or a path through a value that is not a table is a ParameterError. The
    values are not typed here: the study's schema does that."""
    import copy

    cfg: dict[str, Any] = copy.deepcopy(dict(config))
    seen: set[str] = set()
    for item in sets:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ParameterError(f"--set expects section.key=value (got {item!r})")
        if key in seen:
            raise ParameterError(f"--set {key} given twice")
        seen.add(key)
        parts = key.split(".")
        if len(parts) < 2 or not all(parts):
            raise ParameterError(f"--set expects section.key=value (got {item!r})")
        node: Any = cfg
        for p in parts[:-1]:
            if not isinstance(node, dict):
                raise ParameterError(f"--set {key}: {p!r} is not a table")
            node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ParameterError(f"--set {key}: {parts[-2]!r} is not a table")
        node[parts[-1]] = parse_value(text.strip(), key)
    return cfg


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    import warnings

    mod, attr = _MOVED[name]
    warnings.warn(f"pegvib_opt.config.{name} moved to {mod}.{attr}; the old name goes in the "
                  "next release", DeprecationWarning, stacklevel=2)
    return getattr(importlib.import_module(mod), attr)
