"""The CSV writer of :mod:`pegvib_opt._tables` joins the cells' text itself for plain
tables: the same bytes as ``DataFrame.to_csv(index=False)`` for every kind of cell it
takes (text needing quotes, missing values, booleans, integers, pandas' string and
boolean types), and pandas writes whatever else."""

import numpy as np
import pandas as pd

from pegvib_opt import _tables as tb

POOL = ["a", "", "b,c", 'q"uote', "line\nbreak", "cr\rx", " lead", "trail ", "ü∞±", "#x",
        "'s", "tab\tx", "None", "nan", "NA", "\\back", "1.5"]


def _frame(rng, n):
    cols = {}
    for j in range(int(rng.integers(2, 7))):
        kind = int(rng.integers(0, 7))
        if kind == 0:
            cols[f"s{j}"] = pd.Series(rng.choice(POOL, n), dtype=object)
        elif kind == 1:
            cols[f"b{j}"] = rng.random(n) < 0.5
        elif kind == 2:
            cols[f"i{j}"] = rng.integers(-5, 5, n)
        elif kind == 3:
            v = pd.Series(rng.choice(POOL, n), dtype=object)
            v[rng.random(n) < 0.3] = None
            v[rng.random(n) < 0.2] = np.nan
            cols[f"n,{j}"] = v  # a name that needs quotes
        elif kind == 4:
            cols[f"S{j}"] = pd.array(rng.choice(POOL + [None], n).tolist(), dtype="string")
        elif kind == 5:
            b = pd.array((rng.random(n) < 0.5).tolist(), dtype="boolean")
            b[rng.random(n) < 0.3] = pd.NA
            cols[f"B{j}"] = b
        else:
            cols[f"f{j}"] = rng.choice([0.1, -0.0, np.inf, np.nan, 5.590000000000001], n)
    return pd.DataFrame(cols)


def test_joined_csv_equals_pandas_for_every_cell_kind():
    rng = np.random.default_rng(0)
    joined = 0
    for _ in range(300):
        df = tb._rounded(_frame(rng, int(rng.integers(0, 40))))
        text = tb._csv_text(df)
        if text is not None:
            joined += 1
            assert text == df.to_csv(index=False, float_format=tb._fmt)
    assert joined >= 200  # the fast path is taken, not only the fallback


def test_other_cells_go_to_pandas(tmp_path):
    df = pd.DataFrame({"a": [1, "x"], "b": [2.5, None]}, dtype=object)  # numbers in text
    assert tb._csv_text(df) is None
    assert tb._csv_text(pd.DataFrame({"only": ["", "x"]})) is None  # one column
    path = tb.write_csv(df, tmp_path, "mixed")
    assert path.read_text() == tb._rounded(df).to_csv(index=False, float_format=tb._fmt)
