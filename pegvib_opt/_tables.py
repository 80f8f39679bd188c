"""Table output helpers (private): tidy CSV plus a Markdown copy, written atomically."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from . import _io


def write_csv(df: pd.DataFrame, out_dir: str | Path, stem: str, *, markdown: bool = False) -> Path:
    """Write ``<stem>.csv`` (and ``<stem>.md`` when asked); return the CSV path.

    Each file goes to a temporary file in ``out_dir`` first and is then moved into
    place, so a kill never leaves a truncated table under its name.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.csv"
    _io.atomic_write(path, lambda tmp: df.to_csv(tmp, index=False))
    if markdown:
        _io.write_text(out / f"{stem}.md", df.to_markdown(index=False, floatfmt=".6g") + "\n")
    return path
