"""Study configuration files (TOML) under ``studies/``.

A study file is a small TOML document a user can copy and edit. Loading checks
that every key is known, so a typo is an error naming the key rather than a
silently ignored setting.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_toml", "check_keys", "merge_defaults"]


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML study file; a missing or malformed file is a ParameterError."""
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"config file {str(p)!r} does not exist")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"config file {str(p)!r} is not valid TOML: {exc}") from None


def check_keys(section: str, table: Mapping[str, Any], allowed: Iterable[str]) -> None:
    """Reject keys of ``table`` not in ``allowed`` (message names section and key)."""
    allowed = set(allowed)
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(
            f"unknown key(s) {unknown} in [{section}]; allowed: {sorted(allowed)}"
        )


def merge_defaults(
    study: str,
    cfg: Mapping[str, Any],
    defaults: Mapping[str, Mapping[str, Any]],
    *,
    free_sections: Iterable[str] = (),
) -> dict[str, dict[str, Any]]:
    """Overlay a study file on its defaults, table by table.

    Every top-level key of ``cfg`` must be a section of ``defaults`` and a table;
    the keys of each section must be keys of its default table. Sections named in
    ``free_sections`` (whose keys the caller validates, e.g. robot parameters or
    named scenarios) replace their default table wholesale instead.
    """
    check_keys(study, cfg, defaults)
    free = set(free_sections)
    out = {sec: dict(table) for sec, table in defaults.items()}
    for sec, table in cfg.items():
        if not isinstance(table, Mapping):
            raise ParameterError(f"[{sec}] must be a table")
        if sec in free:
            out[sec] = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in table.items()}
        else:
            check_keys(sec, table, defaults[sec])
            out[sec].update(table)
    return out
