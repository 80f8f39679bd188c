"""Identity of computed results: the code that computes them plus their parameters.

Every cached or stored result (grid chunks, Monte Carlo chunks, Optuna studies,
figures) is keyed by :func:`key`, a hash of its full parameters *and* of
:func:`code_hash` — the package version plus a SHA-256 of every source file of the
package (``*.py`` and shipped ``*.toml``), computed once per process. Editing any
source file, or upgrading the package, therefore changes every key: a rerun
recomputes instead of silently returning results of older code.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import math
import pickle
from pathlib import Path
from typing import Any

__all__ = ["code_hash", "code_version", "source_hash", "key", "canonical", "digest", "flat_diff"]

_ROOT = Path(__file__).resolve().parents[1]  # the package, pegvib_opt/
_SUFFIXES = (".py", ".toml", ".mplstyle")


def source_hash(root: str | Path = _ROOT) -> str:
    """SHA-256 over the relative path and bytes of every source file under ``root``."""
    root = Path(root)
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.suffix not in _SUFFIXES or "__pycache__" in p.parts or not p.is_file():
            continue
        h.update(p.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def code_hash() -> str:
    """Hash of the package version and its source files (computed once per process)."""
    from .. import __version__

    return hashlib.sha256(f"{__version__}\0{source_hash()}".encode()).hexdigest()


def code_version() -> str:
    """``<version>+<first 12 hex digits of code_hash()>``, for provenance and manifests."""
    from .. import __version__

    return f"{__version__}+{code_hash()[:12]}"


def _sets_sorted(obj: Any) -> Any:
    """Sets (whose iteration order changes with each process's string-hash seed) as
    sorted tuples, through lists, tuples and dicts; other objects as they are."""
    if isinstance(obj, (set, frozenset)):
        return ("<set>", tuple(sorted((_sets_sorted(v) for v in obj), key=repr)))
    if type(obj) in (list, tuple):
        return type(obj)(_sets_sorted(v) for v in obj)
    if type(obj) is dict:
        return {k: _sets_sorted(v) for k, v in obj.items()}
    return obj


def key(*parts: Any) -> str:
    """A stable hex key of ``parts`` (numbers, strings, arrays, dataclasses, mappings…)
    together with :func:`code_hash`; equal inputs give equal keys in every process.

    It is the SHA-1 of their pickle (~7x faster than ``joblib.hash`` on dataclasses),
    written without the memo so that equal values give equal bytes however their
    objects are shared; sets are sorted first where they sit in lists, tuples or dicts.
    """
    buf = io.BytesIO()
    pk = pickle.Pickler(buf, protocol=4)
    pk.fast = True  # no memo: a repeated object is written out again, not referenced
    pk.dump((code_hash(), _sets_sorted(parts)))
    return hashlib.sha1(buf.getbuffer()).hexdigest()


def canonical(obj: Any) -> Any:
    """A JSON-able form of ``obj`` (dataclasses and mappings become dicts, tuples lists,
    non-finite floats strings), used to record and compare problem definitions."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [canonical(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):  # numpy scalars/arrays
        return canonical(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else repr(obj)
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    return repr(obj)


def digest(obj: Any) -> str:
    """SHA-256 of the canonical JSON of ``obj`` (no code hash added)."""
    text = json.dumps(canonical(obj), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def flat_diff(stored: Any, wanted: Any, prefix: str = "") -> list[str]:
    """Dotted names of the fields where two canonical definitions differ, with both values."""
    if isinstance(stored, dict) and isinstance(wanted, dict):
        out: list[str] = []
        for k in sorted(set(stored) | set(wanted)):
            name = f"{prefix}.{k}" if prefix else str(k)
            if k not in stored or k not in wanted:
                out.append(f"{name} ({stored.get(k, 'missing')!r} vs {wanted.get(k, 'missing')!r})")
            else:
                out.extend(flat_diff(stored[k], wanted[k], name))
        return out
    if stored != wanted:
        return [f"{prefix or 'value'} ({stored!r} stored vs {wanted!r} requested)"]
    return []
