"""Table output helpers (private): tidy CSV plus a Markdown copy."""

from __future__ import annotations

from pathlib import Path

import pandas as pd


def write_csv(df: pd.DataFrame, out_dir: str | Path, stem: str, *, markdown: bool = False) -> Path:
    """Write ``<stem>.csv`` (and ``<stem>.md`` when asked); return the CSV path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{stem}.csv"
    df.to_csv(path, index=False)
    if markdown:
        (out / f"{stem}.md").write_text(df.to_markdown(index=False, floatfmt=".6g") + "\n")
    return path
