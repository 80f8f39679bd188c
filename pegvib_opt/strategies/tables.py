"""CSV form of the strategies study's tables (private to the workflow): one value per
cell and no sentinels. The Python API keeps ``inf`` ("not covered by t_max", "never
engaged", "no end"); in the CSVs such a cell is empty and a boolean column says why:

* ``<figure>_covered`` (figure = mean, median, p95, coverage, gauss_*): the estimate is
  finite (then ``<figure>_over_bound`` is too); ``<figure>_upper_covered``: the upper
  end of its bracket is finite (``<figure>_lower_s`` is finite whenever the estimate
  is);
* ``duration_finite``: the path ends (a Lissajous sweep repeats for ever);
* bench trials: ``success`` already says when ``search_time_s`` /
  ``engagement_time_s`` are empty; ``predicted_box_covered`` /
  ``predicted_circle_covered`` for the chapter-3 predictions;
* the JSON ``params`` of a study row becomes one ``param_<name>`` column per
  parameter (mm, mm/s, rad or plain numbers as named).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd

from .._tables import blank_non_finite

__all__ = ["csv_ready"]

_FIGURE = re.compile(r"^((?:gauss_)?(?:mean|median|p95|coverage))_s$")


def _explode_params(df: pd.DataFrame) -> pd.DataFrame:
    if "params" not in df:
        return df
    parsed = [json.loads(p) if isinstance(p, str) and p else {} for p in df["params"]]
    keys: list[str] = []
    for d in parsed:
        keys += [k for k in d if k not in keys]
    at = list(df.columns).index("params")
    out = df.drop(columns="params")
    for j, k in enumerate(keys):
        out.insert(at + j, f"param_{k}", [d.get(k) for d in parsed])
    return out


def _flagged(df: pd.DataFrame, col: str, flag: str) -> pd.DataFrame:
    # the flag right after its column, empty where the value itself is missing (a cell
    # that was not evaluated)
    return blank_non_finite(df, col, flag, beside=True, missing_flag=True)


def csv_ready(df: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``df`` for ``write_csv``: ``params`` exploded, every ``inf`` an empty
    cell with its flag column (see the module docstring)."""
    out = _explode_params(df.copy())
    for col in list(out.columns):
        m = _FIGURE.match(col)
        if m:
            fig = m.group(1)
            out = _flagged(out, col, f"{fig}_covered")
            for extra in (f"{fig}_over_bound", f"{fig}_lower_s"):
                if extra in out:
                    out = blank_non_finite(out, extra)
            if f"{fig}_upper_s" in out:
                out = _flagged(out, f"{fig}_upper_s", f"{fig}_upper_covered")
    if "duration_s" in out:
        out = _flagged(out, "duration_s", "duration_finite")
    for col in ("search_time_s", "engagement_time_s"):
        if col in out and "success" in out:
            out[col] = out[col].where(out["success"].astype(bool))
    for col in ("predicted_box_s", "predicted_circle_s"):
        if col in out:
            out = _flagged(out, col, col[:-2] + "_covered")
    for col in out.select_dtypes("number").columns:  # anything left: same rule
        v = out[col].to_numpy(float)
        if np.isinf(v).any():
            out = _flagged(out, col, f"{col}_finite")
    return out
