"""Study configuration files (TOML; the defaults ship in ``pegvib_opt/configs/``).

A study file is a small TOML document a user can copy and edit. Loading checks
that every key is known, so a typo is an error naming the key rather than a
silently ignored setting.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from . import _validate as _v
from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_toml", "check_keys", "merge_defaults", "check_output_dir"]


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


def check_output_dir(path: str | Path) -> Path:
    """Make sure ``path`` is (or can become) a writable folder, before any work.

    Creates it (with parents) and writes and removes a probe file, so a parent that
    is a file, a read-only file system or a folder without write permission is one
    :class:`ParameterError` line naming the folder and the cause.
    """
    import errno
    import os
    import tempfile

    if str(path).strip() == "":
        raise ParameterError("output folder must not be empty (got ''); give a folder, "
                             "e.g. --out results/run1")
    p = Path(path)
    for anc in (p, *p.parents):
        if anc.exists():
            if not anc.is_dir():
                what = "is" if anc == p else f"is inside {str(anc)!r}, which is"
                raise ParameterError(f"output folder {str(p)!r} {what} a file, not a folder")
            break
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        cause = {errno.EROFS: "is on a read-only file system",
                 errno.EACCES: "is not writable (permission denied)",
                 errno.EPERM: "is not writable (operation not permitted)",
                 errno.ENOSPC: "is on a full file system",
                 errno.ENOTDIR: "has a file where a folder should be"}.get(
                     exc.errno, f"cannot be written ({exc.strerror})")
        raise ParameterError(f"output folder {str(p)!r} {cause}") from None
    return p


def axis(name: str, spec: Any, *, max_points: int = 100_000, allow_scalar: bool = True,
         decimals: int = 10):
    """A study file's grid axis: ``[start, stop, step]`` → inclusive grid rounded to
    ``decimals`` (no round-off drift); a scalar → one value when ``allow_scalar``.
    More than ``max_points`` points is a ParameterError naming ``name``."""
    import numpy as np

    if allow_scalar and isinstance(spec, (int, float)):
        return np.array([_v.finite(name, spec)])
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        what = "a number or [start, stop, step]" if allow_scalar else "[start, stop, step]"
        raise ParameterError(f"{name} must be {what} (got {spec!r})")
    start, stop, step = (_v.finite(f"{name}[{i}]", s) for i, s in enumerate(spec))
    _v.positive(f"{name} step", step)
    if stop < start:
        raise ParameterError(f"{name}: stop must be >= start (got {spec!r})")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > max_points:
        raise ParameterError(f"{name} has {n} points; must have <= {max_points}")
    return np.round(start + step * np.arange(n), decimals)
