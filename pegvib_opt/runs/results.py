"""A results folder read back as one typed, immutable object: :func:`load_results`.

The folder is untrusted input: only its CSV tables, ``provenance.json``,
``effective_config.toml`` and ``manifest.json`` are read (as data: nothing in it is
executed or unpickled, so the resumable caches are never opened), and only files
inside the folder are read (a symbolic link that leads out of it is skipped).

Tables come back as pandas DataFrames read with the conventions the writers use
(:mod:`pegvib_opt._tables`): an empty cell is the only missing value (``NaN``; in a
time column written by ``blank_non_finite`` it means "not covered / never", and the
boolean flag column beside it says which cells were finite); ``inf`` reads back as
``inf``; text such as ``"NA"`` or ``"None"`` stays text. The manifest status is the
same check as ``pegvib-opt verify-results`` (:func:`pegvib_opt.runs._io.verify`).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from .provenance import Provenance

__all__ = ["StudyResults", "load_results"]


def _freeze(value: Any) -> Any:
    """Nested dicts as read-only mappings and lists as tuples."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


@dataclass(frozen=True)
class StudyResults:
    """One results folder as read by :func:`load_results`.

    ``tables``: every CSV of the folder (sub-folders included, hidden ones such as
    ``.cache`` not) by its path relative to the folder without ``.csv``
    (``"claims"``, ``"stronge/claims"``), as DataFrames (:meth:`table` gives a copy
    to modify). ``figures``: the PNG files. ``provenance``: ``provenance.json`` as a
    :class:`~pegvib_opt.runs.provenance.Provenance` (``None`` when absent or
    unreadable). ``effective_config``: ``effective_config.toml`` (every key of the run,
    overrides applied) as nested read-only mappings, or ``None``. ``status``:
    ``"complete"`` (``manifest.json`` present and every file it lists unchanged) or
    ``"incomplete"``, with ``problems`` saying why; ``extra_files``: files the manifest
    does not list (left by an earlier run?); ``notes``: files that could not be read
    (an unreadable table is left out of ``tables``)."""

    folder: Path
    study: str | None
    status: str
    problems: tuple[str, ...]
    extra_files: tuple[str, ...]
    tables: Mapping[str, Any]
    figures: tuple[Path, ...]
    provenance: Provenance | None
    effective_config: Mapping[str, Any] | None
    manifest: Mapping[str, Any] | None
    notes: tuple[str, ...] = ()

    @property
    def complete(self) -> bool:
        """Whether the run finished and nothing it wrote has changed since."""
        return self.status == "complete"

    def table(self, name: str):
        """A copy of the table ``name`` (a ParameterError naming the tables there when
        there is none of that name)."""
        try:
            return self.tables[name].copy()
        except KeyError:
            raise ParameterError(f"table must be one of {', '.join(sorted(self.tables))} "
                                 f"(got {name!r})") from None

    def __repr__(self) -> str:
        return (f"StudyResults({str(self.folder)!r}, study={self.study!r}, "
                f"status={self.status!r}, tables={len(self.tables)}, "
                f"figures={len(self.figures)})")


def _inside(root: Path, p: Path) -> bool:
    try:
        p.resolve().relative_to(root)
        return True
    except (OSError, ValueError):
        return False


def _files(root: Path, pattern: str) -> list[Path]:
    out = []
    for p in sorted(root.rglob(pattern)):
        rel = p.relative_to(root)
        if any(part.startswith(".") for part in rel.parts) or not p.is_file():
            continue
        if _inside(root, p):
            out.append(p)
    return out


def read_table(path: str | Path):
    """One CSV written by :func:`pegvib_opt._tables.write_csv`, read back with its
    conventions (only an empty cell is missing; ``inf`` is infinite)."""
    import pandas as pd

    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def _provenance(doc: Any) -> Provenance | None:
    if not isinstance(doc, Mapping) or not isinstance(doc.get("study"), str):
        return None
    names = {f.name for f in dataclasses.fields(Provenance)}
    kw = {k: _freeze(v) for k, v in doc.items() if k in names}
    kw.setdefault("parameters", MappingProxyType({}))
    try:
        return Provenance(**kw)
    except TypeError:
        return None


def load_results(folder: str | Path) -> StudyResults:
    """Read the results folder ``folder`` (written by a study command or
    :func:`pegvib_opt.run_study`) into a :class:`StudyResults`: its tables as
    DataFrames, figures, provenance, effective configuration and manifest status.
    A folder that does not exist is a ParameterError; an incomplete one (a killed
    run, a file changed since) loads with ``status == "incomplete"``."""
    from . import _io

    root = Path(folder)
    if not root.is_dir():
        what = "does not exist" if not root.exists() else "is not a folder"
        raise ParameterError(f"results folder {str(root)!r} {what}")
    root = root.resolve()
    problems = tuple(_io.verify(root))
    notes: list[str] = []
    tables: dict[str, Any] = {}
    for p in _files(root, "*.csv"):
        name = p.relative_to(root).with_suffix("").as_posix()
        try:
            tables[name] = read_table(p)
        except Exception as exc:  # an unreadable or empty table is reported, not raised
            notes.append(f"{p.relative_to(root).as_posix()}: unreadable table "
                            f"({type(exc).__name__})")

    def _json(name: str) -> Any:
        p = root / name
        if not p.is_file() or not _inside(root, p):
            return None
        try:
            return json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            notes.append(f"{name}: unreadable")
            return None

    prov = _provenance(_json("provenance.json"))
    man = _json(_io.MANIFEST)
    cfg = None
    cp = root / "effective_config.toml"
    if cp.is_file() and _inside(root, cp):
        from ..config import load_toml

        try:
            cfg = _freeze(load_toml(cp))
        except ParameterError as exc:
            notes.append(f"effective_config.toml: {exc}")
    study = prov.study if prov is not None else None
    if study is None and isinstance(man, Mapping) and isinstance(man.get("provenance"), Mapping):
        s = man["provenance"].get("study")
        study = s if isinstance(s, str) else None
    return StudyResults(
        folder=root, study=study, status="incomplete" if problems else "complete",
        problems=problems, extra_files=tuple(_io.extras(root)),
        tables=MappingProxyType(tables), figures=tuple(_files(root, "*.png")),
        provenance=prov, effective_config=cfg,
        manifest=_freeze(man) if isinstance(man, Mapping) else None, notes=tuple(notes))
