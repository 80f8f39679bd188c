"""Table output helpers (private): tidy CSV plus a Markdown copy, written atomically.

A table whose content, code and pandas version are those that wrote the files
already in place (key and checksums kept in ``.tables/<stem>.json``) is not
rewritten: a warm rerun leaves identical files alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from . import _io


def _key(df: pd.DataFrame, stem: str, markdown: bool) -> str:
    from .identity import key

    try:  # vectorised row hashes: ~100x faster than pickling the frame
        rows = pd.util.hash_pandas_object(df, index=True).to_numpy()
        content = (list(map(str, df.columns)), list(map(str, df.dtypes)), rows)
    except TypeError:  # unhashable cells (lists, dicts): hash the pickled frame instead
        content = df
    return key("csv", stem, markdown, pd.__version__, content)


def _current(out: Path, stem: str, k: str, paths: list[Path]) -> bool:
    try:
        rec = json.loads((out / ".tables" / f"{stem}.json").read_text())
    except (OSError, ValueError):
        return False
    if rec.get("key") != k:
        return False
    return all(p.is_file() and _io.sha256(p) == rec.get("sha256", {}).get(p.name) for p in paths)


def write_csv(df: pd.DataFrame, out_dir: str | Path, stem: str, *, markdown: bool = False) -> Path:
    """Write ``<stem>.csv`` (and ``<stem>.md`` when asked); return the CSV path.

    Each file goes to a temporary file in ``out_dir`` first and is then moved into
    place, so a kill never leaves a truncated table under its name.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.csv"
    paths = [path] + ([out / f"{stem}.md"] if markdown else [])
    k = _key(df, stem, markdown)
    if _current(out, stem, k, paths):
        for p in paths:
            _io.record(p)
        return path
    _io.atomic_write(path, lambda tmp: df.to_csv(tmp, index=False))
    if markdown:
        _io.write_text(paths[1], df.to_markdown(index=False, floatfmt=".6g") + "\n")
    side = out / ".tables" / f"{stem}.json"
    side.parent.mkdir(exist_ok=True)
    rec = {"key": k, "sha256": {p.name: _io.sha256(p) for p in paths}}
    _io.atomic_write(side, lambda tmp: tmp.write_text(json.dumps(rec)))
    _io.unrecord(side)
    return path
