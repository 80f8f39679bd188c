"""Reading a study file: TOML only (the defaults ship in ``pegvib_opt/configs/``).

A study file is a small TOML document a user can copy and edit. What it means — every
key, its default and range, ``--set`` overrides typed through it, and the parsed
settings a workflow uses — is its schema's job (:mod:`pegvib_opt.schemas`); this module
only turns a file into a dict, with one clear error for a missing or malformed file.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_toml"]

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


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    import warnings

    mod, attr = _MOVED[name]
    warnings.warn(f"pegvib_opt.config.{name} moved to {mod}.{attr}; the old name goes in the "
                  "next release", DeprecationWarning, stacklevel=2)
    return getattr(importlib.import_module(mod), attr)
