"""The faster output paths of issue 12 give what the plain ones gave: CSV cells
formatted once per distinct value equal pandas' own per-cell formatting, PDFs keep
TrueType fonts and the layout engine's positions when the layout is reused from the
PNG, and small chunked work runs in this process with the same results."""

from __future__ import annotations

import io
import shutil
import subprocess
import time

import numpy as np
import pandas as pd
import pytest

from pegvib_opt import _figures, _tables
from pegvib_opt.runs import parallel


def _plain_csv(df: pd.DataFrame) -> str:
    """The writer before: pandas formats every float cell itself through ``_fmt``."""
    import numbers

    out = df.copy()
    for c in df.columns:
        if df[c].dtype == object:
            out[c] = df[c].map(lambda v: _tables._fmt(v) if isinstance(v, numbers.Real)
                               and not isinstance(v, (bool, int)) and v == v else v)
    buf = io.StringIO()
    out.to_csv(buf, index=False, float_format=_tables._fmt)
    return buf.getvalue()


def _fast_csv(df: pd.DataFrame) -> str:
    buf = io.StringIO()
    _tables._rounded(df).to_csv(buf, index=False, float_format=_tables._fmt)
    return buf.getvalue()


@pytest.mark.parametrize("seed", range(5))
def test_csv_cells_equal_pandas_per_cell_formatting(seed):
    rng = np.random.default_rng(seed)
    n = 3000
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 5.590000000000001,
                        2.2700000000000014, 5e-324, 1e308, -1.5, 0.1 + 0.2])
    df = pd.DataFrame({
        "random": rng.normal(size=n) * 10.0 ** rng.integers(-20, 20, n),
        "repeats": rng.choice(special, n),
        "float32": rng.normal(size=n).astype(np.float32),
        "int": rng.integers(-5, 5, n),
        "nullable": pd.array(rng.integers(0, 3, n), dtype="Int64"),
        "text": rng.choice(["a", "b,c", "", 'q"t'], n),
        "mixed": [None if i % 5 == 0 else (1.25 + i if i % 3 else "s") for i in range(n)],
        "flag": rng.random(n) < 0.5,
    })
    assert _fast_csv(df) == _plain_csv(df)
    one = pd.DataFrame({"x": [np.nan, -0.0]})
    assert _fast_csv(one) == _plain_csv(one) == 'x\n""\n-0.0\n'


def _figure():
    with _figures.house_style():
        fig, ax = _figures.new_figure(width="one", aspect=0.9)
        im = ax.pcolormesh(np.arange(5), np.arange(4), np.arange(12).reshape(3, 4))
        fig.colorbar(im, ax=ax, label="sweep time (s)")
        ax.set_title("a title with ± and θ")
        ax.set_xlabel("frequency ratio k")
        ax.plot([0, 4], [0, 3], label="line")
        _figures.legend_outside(ax, where="below")
    return fig


def test_second_file_keeps_the_layout_engine_positions(tmp_path):
    fig = _figure()
    fig.savefig(io.BytesIO(), format="pdf")  # the engine's layout, PDF alone
    alone = [a.get_position().bounds for a in fig.axes]
    paths = _figures.save_figure(_figure(), tmp_path, "f")
    assert [p.name for p in paths] == ["f.png", "f.pdf"] and all(p.stat().st_size for p in paths)
    fig2 = _figure()
    fig2.savefig(io.BytesIO(), format="png", dpi=200)
    _figures._freeze_layout(fig2)
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    assert not isinstance(fig2.get_layout_engine(), ConstrainedLayoutEngine)
    fig2.savefig(io.BytesIO(), format="pdf")  # drawn again without the engine
    frozen = [a.get_position().bounds for a in fig2.axes]
    # the PNG's layout (200 dpi) is the PDF's to within pixel rounding
    assert np.allclose(frozen, alone, atol=2e-3)


def test_pdf_fonts_stay_embedded_truetype_without_layout_tables(tmp_path):
    from fontTools.ttLib import TTFont

    _figures.save_figure(_figure(), tmp_path, "f")
    pdf = (tmp_path / "f.pdf").read_bytes()
    assert b"/FontFile2" in pdf  # embedded TrueType (Type 42 / CID TrueType)
    assert b"/Subtype /Type3" not in pdf
    exe = shutil.which("pdffonts")
    if exe is not None:
        out = subprocess.run([exe, str(tmp_path / "f.pdf")], capture_output=True, text=True,
                             check=True).stdout
        assert "CID TrueType" in out and "Type 3" not in out
    # the subset itself: glyph outlines kept, GSUB/GPOS gone (what _lean_font_subsets drops)
    from fontTools import subset
    from matplotlib.font_manager import findfont

    path = findfont("DejaVu Sans")
    original = subset.load_font
    with _figures._lean_font_subsets():
        opts = subset.Options(glyph_names=True)
        font = subset.load_font(path, opts)
        sub = subset.Subsetter(options=opts)
        sub.populate(gids={36, 37, 38})
        sub.subset(font)
    assert subset.load_font is original  # restored after saving
    assert "glyf" in font and "hmtx" in font and len(font.getGlyphOrder()) >= 4
    assert "GSUB" not in font and "GPOS" not in font
    assert "GSUB" in TTFont(path)  # the font file itself is untouched


def _square(x):
    return x * x


def test_small_work_runs_in_this_process_with_the_same_results(monkeypatch):
    args = [(float(i),) for i in range(6)]
    expected = [_square(*a) for a in args]
    import joblib

    calls = []
    real = joblib.Parallel

    def spy(*a, **k):
        calls.append(k)
        return real(*a, **k)

    monkeypatch.setattr(joblib, "Parallel", spy)
    assert parallel.run_chunks(_square, args, n_jobs=2, chunk_cost_s=0.01) == expected
    assert calls == []  # 0.06 s of work: no worker processes
    assert parallel.run_chunks(_square, args, n_jobs=2, chunk_cost_s=1.0) == expected
    assert len(calls) == 1


def test_an_edited_output_is_found_even_with_its_size_and_mtime_restored(tmp_path):
    """A warm rerun trusts a table's recorded fingerprint (size, mtime, ctime, inode)
    instead of hashing it; an edit that keeps size and mtime still changes the ctime,
    so the table is rewritten (and a copy elsewhere, another inode, is hashed)."""
    import os

    from pegvib_opt.runs import _io

    df = pd.DataFrame({"k": [1.0, 1.1], "t_s": [5.25, np.inf]})
    path = _tables.write_csv(df, tmp_path, "t")
    good = path.read_bytes()
    st = path.stat()
    time.sleep(0.01)
    path.write_bytes(good.replace(b"5.25", b"9.25"))  # same size
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))  # same mtime
    assert path.stat().st_size == st.st_size and path.stat().st_mtime_ns == st.st_mtime_ns
    _tables.write_csv(df, tmp_path, "t")
    assert path.read_bytes() == good  # the edit was found and the table rewritten
    # untouched: trusted without reading, and the manifest gets the same checksum
    sha = _io.sha256(path)
    _io._sha_cache.clear()
    assert _io.unchanged(path, sha, _io.fingerprint(path))
    assert not _io.unchanged(path, "0" * 64, None)  # no fingerprint: hashed
    assert _io.sha256(path) == sha


def test_an_edited_figure_is_redrawn(tmp_path):
    import os

    key = ("data", 1)
    calls = []

    def draw():
        calls.append(1)
        return _figure()

    _figures.draw_figure(tmp_path, "f", key, draw)
    _figures.draw_figure(tmp_path, "f", key, draw)
    assert len(calls) == 1  # current: not drawn again
    png = tmp_path / "f.png"
    data, st = png.read_bytes(), png.stat()
    time.sleep(0.01)
    png.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    os.utime(png, ns=(st.st_atime_ns, st.st_mtime_ns))
    _figures.draw_figure(tmp_path, "f", key, draw)
    assert len(calls) == 2 and png.read_bytes() == data


def test_blank_non_finite_empties_inf_and_flags_it():
    df = pd.DataFrame({"t_s": [1.5, np.inf, np.nan], "x": [1, 2, 3]})
    end = _tables.blank_non_finite(df, "t_s", "covered")
    assert list(end.columns) == ["t_s", "x", "covered"]
    assert end["covered"].tolist() == [True, False, False]
    assert end["t_s"].iloc[0] == 1.5 and end["t_s"].iloc[1:].isna().all()
    beside = _tables.blank_non_finite(df, "t_s", "covered", beside=True, missing_flag=True)
    assert list(beside.columns) == ["t_s", "covered", "x"]
    assert beside["covered"].tolist()[:2] == [True, False] and beside["covered"].isna()[2]
    assert np.isinf(df["t_s"].iloc[1])  # the input frame keeps inf
    assert _tables._rounded(end).to_csv(index=False) == "t_s,x,covered\n1.5,1,True\n,2,False\n,3,False\n"
