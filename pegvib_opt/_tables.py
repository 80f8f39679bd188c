"""Table output helpers (private): tidy CSV plus a Markdown copy, written atomically.

Floats are written rounded to :data:`SIGNIFICANT_DIGITS` significant digits and
then in their shortest round-trip form, so round-off (5.590000000000001,
2.2700000000000014) never reaches a CSV cell: a value given as 5.59 reads back as
5.59 and ``df.query("ux_half_mm == 5.59")`` matches. ``inf`` stays ``inf``.

A table whose content, code and pandas version are those that wrote the files
already in place (key and checksums kept in ``.tables/<stem>.json``) is not
rewritten: a warm rerun leaves identical files alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from .runs import _io

SIGNIFICANT_DIGITS = 10
"""Every float in a CSV carries at most this many significant digits."""


def _fmt(x: float) -> str:
    return repr(float(f"{x:.{SIGNIFICANT_DIGITS}g}"))


def _rounded(df: pd.DataFrame) -> pd.DataFrame:
    """The frame as written: float columns as their cells' text (each distinct value
    formatted once: map columns repeat a few values thousands of times; NaN is the
    empty cell, as pandas writes it), and object columns whose cells are Python/numpy
    floats (mixed with text or empty) with the same rounding."""
    import numbers

    import numpy as np

    out = df
    for c in df.columns:
        dt = df[c].dtype
        if isinstance(dt, np.dtype) and dt.kind == "f":
            # distinct bit patterns (-0.0 is not 0.0); NaN is the empty cell
            bits = np.ascontiguousarray(df[c].to_numpy(dtype=np.float64)).view(np.int64)
            codes, uniques = pd.factorize(bits)
            text = np.array(["" if u != u else _fmt(u) for u in uniques.view(np.float64)],
                            dtype=object)
            if out is df:
                out = df.copy()
            out[c] = text[codes]
        elif dt == np.dtype(object) and df[c].map(lambda v: isinstance(v, float)).any():
            if out is df:
                out = df.copy()
            out[c] = df[c].map(lambda v: _fmt(v) if isinstance(v, numbers.Real)
                               and not isinstance(v, (bool, int)) and v == v else v)
    return out


_QUOTE_CHARS = frozenset(',"\n')  # pandas' line end is \n: a lone \r is not quoted


def _csv_field(v: str) -> str:
    """A cell as the csv module writes it under QUOTE_MINIMAL (pandas' default)."""
    if _QUOTE_CHARS.isdisjoint(v):
        return v
    return '"' + v.replace('"', '""') + '"'


def _column_text(col: pd.Series) -> list[str] | None:
    """The cells of ``col`` as ``to_csv(index=False)`` writes them, or ``None`` when the
    column holds anything but text, missing values, booleans or integers (the caller
    then lets pandas write the frame). Each distinct cell is escaped once."""
    import numpy as np

    dt = col.dtype
    if isinstance(dt, np.dtype) and dt.kind in "biu":
        values = col.to_numpy()
    elif dt == np.dtype(object) or isinstance(dt, (pd.StringDtype, pd.BooleanDtype)):
        values = col.to_numpy(dtype=object)
    else:
        return None
    codes, uniques = pd.factorize(values)  # missing cells (None, NaN, NA): code -1
    text = []
    for u in (uniques.tolist() if isinstance(uniques, np.ndarray) else list(uniques)):
        if type(u) is str:
            text.append(_csv_field(u))
        elif type(u) is bool:
            text.append("True" if u else "False")
        elif type(u) is int and dt.kind in "iu":
            text.append(str(u))
        else:  # a float, a number in a text column, an object: pandas' own rules
            return None
    text.append("")  # code -1
    return np.array(text, dtype=object)[codes].tolist()


def _csv_text(df: pd.DataFrame) -> str | None:
    """``df.to_csv(index=False)`` of a frame already :func:`_rounded` (its floats are
    text), built by joining the cells' text: ~4x less CPU on the large map tables, the
    same bytes (tested against pandas); ``None`` when a column holds other cells or the
    frame is not a plain table of two or more columns (pandas writes it then)."""
    import os

    if os.linesep != "\n" or df.shape[1] < 2 or not df.columns.is_unique \
            or isinstance(df.columns, pd.MultiIndex):
        return None  # a lone empty cell is quoted by the csv module; keep pandas' rules
    cols = []
    for c in df.columns:
        text = _column_text(df[c])
        if text is None:
            return None
        cols.append(text)
    header = ",".join(_csv_field(str(c)) for c in df.columns)
    return "\n".join([header, *map(",".join, zip(*cols, strict=True))]) + "\n"


def _to_csv(df: pd.DataFrame, tmp: Path) -> None:
    rounded = _rounded(df)
    text = _csv_text(rounded)
    if text is None:
        rounded.to_csv(tmp, index=False, float_format=_fmt)
    else:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)


def blank_non_finite(df: pd.DataFrame, column: str, flag: str | None = None, *,
                     beside: bool = False, missing_flag: bool = False) -> pd.DataFrame:
    """A copy of ``df`` in CSV form: non-finite cells of ``column`` (``inf``: not
    covered, never) become empty cells (no sentinel number); with ``flag``, a boolean
    column saying which cells were finite, appended or put right after ``column``
    (``beside``). With ``missing_flag`` a cell that was already missing (NaN: not
    evaluated) gets an empty flag instead of False. The Python results keep ``inf``."""
    import numpy as np

    out = df.copy()
    v = pd.to_numeric(out[column], errors="coerce")
    vals = v.to_numpy(float)
    fin = np.isfinite(vals)
    if flag is not None:
        f = fin
        if missing_flag:
            f = pd.array(fin, dtype="boolean")
            f[np.isnan(vals)] = pd.NA
        if beside:
            out.insert(out.columns.get_loc(column) + 1, flag, f)
        else:
            out[flag] = f
    out[column] = v.where(fin)
    return out


def _key(df: pd.DataFrame, stem: str, markdown: bool) -> str:
    from .runs.identity import key

    try:  # vectorised row hashes: ~100x faster than pickling the frame
        rows = pd.util.hash_pandas_object(df, index=True).to_numpy()
        content = (list(map(str, df.columns)), list(map(str, df.dtypes)), rows)
    except TypeError:  # unhashable cells (lists, dicts): hash the pickled frame instead
        content = df
    return key("csv", stem, markdown, pd.__version__, content)


def _current(out: Path, stem: str, k: str, paths: list[Path]) -> bool:
    try:
        rec = json.loads(_io.output_path(out / ".tables", stem, ".json").read_text())
    except (OSError, ValueError):
        return False
    if rec.get("key") != k:
        return False
    sha, fps = rec.get("sha256", {}), rec.get("stat", {})
    return all(_io.unchanged(p, sha.get(p.name), fps.get(p.name)) for p in paths)


def write_csv(df: pd.DataFrame, out_dir: str | Path, stem: str, *, markdown: bool = False) -> Path:
    """Write ``<stem>.csv`` (and ``<stem>.md`` when asked); return the CSV path.

    Each file goes to a temporary file in ``out_dir`` first and is then moved into
    place, so a kill never leaves a truncated table under its name.
    """
    out = Path(out_dir)
    path = _io.output_path(out, stem, ".csv")
    paths = [path] + ([_io.output_path(out, stem, ".md")] if markdown else [])
    out.mkdir(parents=True, exist_ok=True)
    k = _key(df, stem, markdown)
    if _current(out, stem, k, paths):
        for p in paths:
            _io.record(p)
        return path
    _io.atomic_write(path, lambda tmp: _to_csv(df, tmp))
    if markdown:
        _io.write_text(paths[1], df.to_markdown(index=False, floatfmt=".6g") + "\n")
    side = _io.output_path(out / ".tables", stem, ".json")
    side.parent.mkdir(exist_ok=True)
    rec = {"key": k, "sha256": {p.name: _io.sha256(p) for p in paths},
           "stat": {p.name: _io.fingerprint(p) for p in paths}}
    _io.atomic_write(side, lambda tmp: tmp.write_text(json.dumps(rec)))
    _io.unrecord(side)
    return path
